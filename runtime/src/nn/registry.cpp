// The layer ops by name. Adding an op: its file in ops/ (defining `op_<name>()`),
// one line in this list, and the file in runtime/CMakeLists.txt.
#include <map>

#include "op.hpp"

#define UMWELT_NN_OPS(X) \
  X(conv)                \
  X(conv_transpose)      \
  X(gemm)                \
  X(unary)               \
  X(binary)              \
  X(batch_norm)          \
  X(concat)              \
  X(maxpool)             \
  X(avgpool)             \
  X(maxpool_indices)     \
  X(max_unpool)          \
  X(argmax)              \
  X(global_avgpool)      \
  X(softmax)             \
  X(slice)               \
  X(transpose)           \
  X(resize)              \
  X(lrn)                 \
  X(pad)                 \
  X(reduce)

namespace umwelt::nn {
namespace detail {

#define UMWELT_NN_DECLARE(name) const Op& op_##name();
UMWELT_NN_OPS(UMWELT_NN_DECLARE)
#undef UMWELT_NN_DECLARE

namespace {
const std::map<std::string, const Op*>& ops_by_name() {
#define UMWELT_NN_ENTRY(name) {#name, &op_##name()},
  static const std::map<std::string, const Op*> table = {UMWELT_NN_OPS(UMWELT_NN_ENTRY)};
#undef UMWELT_NN_ENTRY
  return table;
}
}  // namespace

DType Op::dtype(const Layer& layer, const std::vector<DType>& in) const {
  for (std::size_t i = 0; i < in.size(); ++i) need_dtype(layer, in, i, DType::f32);
  return DType::f32;
}

void need_dtype(const Layer& l, const std::vector<DType>& in, std::size_t i, DType want) {
  if (in.at(i) != want)
    fail(l.name, "operand " + std::to_string(i) + " is " + std::string(to_string(in[i])) + "; `" + l.op +
                     "` takes " + std::string(to_string(want)) + " there");
}

const Op& find_op(const std::string& name, const std::string& layer) {
  const auto& table = ops_by_name();
  const auto it = table.find(name);
  if (it == table.end()) {
    std::string known;
    for (const auto& [n, op] : table) known += (known.empty() ? "" : ", ") + n;
    fail(layer, "unknown op `" + name + "` (registered: " + known + ")");
  }
  return *it->second;
}

}  // namespace detail

std::vector<std::string> registered_ops() {
  std::vector<std::string> names;
  for (const auto& [n, op] : detail::ops_by_name()) names.push_back(n);
  return names;
}

}  // namespace umwelt::nn
