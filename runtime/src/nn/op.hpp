#pragma once
// A network layer op: shape inference, its batch rule and how it is encoded as
// kernel calls. One file per op in ops/, listed once in registry.cpp; Graph and
// Network look ops up by `Layer::op` and know nothing else about them.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "umwelt/error.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::nn::detail {

// What an op sees of one operand while the graph is built.
struct Operand {
  const Shape* shape;
  bool batched;  // dim 0 is the batch dimension
};

class Op {
 public:
  virtual ~Op() = default;
  // The output shape for operands of `in` shapes (their count is not checked
  // before); throws through fail() when the layer cannot take them.
  virtual Shape infer(const Layer& layer, const std::vector<Shape>& in) const = 0;
  // Asked when some operand carries the batch, after the shared rules hold (the
  // output keeps dim 0, batched operands have the output's rank): false when the
  // layer mixes samples along dim 0, or a per-sample operand could not follow a
  // different batch.
  virtual bool separable(const Layer&, const std::vector<Operand>&, const Shape&) const { return true; }
  // The output's element type for operands of `in` types. The default takes f32
  // operands only and gives f32; an op that reads or writes integers (indices,
  // labels) says so here.
  virtual DType dtype(const Layer& layer, const std::vector<DType>& in) const;
  // Queues the layer on views of its operands and output (of the types above, in
  // the arena or constants); returns the kernels' event.
  virtual Event encode(Context& ctx, const Layer& layer, const std::vector<Tensor>& in, const Tensor& out) const = 0;
};

// The op named `name`; throws Error(invalid_argument) naming `layer` if none is.
const Op& find_op(const std::string& name, const std::string& layer);

// ---- helpers for ops --------------------------------------------------------
// Fails naming the layer unless operand `i` has type `want`.
void need_dtype(const Layer& l, const std::vector<DType>& in, std::size_t i, DType want);

[[noreturn]] inline void fail(const std::string& layer, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, "layer `" + layer + "`: " + why);
}

inline void need_inputs(const Layer& l, const std::vector<Shape>& in, std::size_t lo, std::size_t hi) {
  if (in.size() < lo || in.size() > hi)
    fail(l.name,
         "takes " + std::to_string(lo) + " to " + std::to_string(hi) + " inputs, got " + std::to_string(in.size()));
}

// Layer::attributes[name]: its values, or `def` when the layer has none.
inline std::vector<double> attribute_list(const Layer& l, const std::string& name, std::vector<double> def = {}) {
  const auto it = l.attributes.find(name);
  return it == l.attributes.end() ? def : it->second;
}
// A one-value attribute, or `def` when absent.
inline double attribute(const Layer& l, const std::string& name, double def) {
  const auto it = l.attributes.find(name);
  if (it == l.attributes.end()) return def;
  if (it->second.size() != 1)
    fail(l.name, "attribute `" + name + "` takes one value, got " + std::to_string(it->second.size()));
  return it->second[0];
}
// A one-value integer attribute in [lo, hi], or `def` when absent.
inline std::int64_t int_attribute(const Layer& l, const std::string& name, std::int64_t def, std::int64_t lo,
                                  std::int64_t hi) {
  const double v = attribute(l, name, double(def));
  if (!(v >= double(lo) && v <= double(hi)) || v != std::floor(v))
    fail(l.name, "attribute `" + name + "` = " + std::to_string(v) + " is not an integer in " + std::to_string(lo) +
                     ".." + std::to_string(hi));
  return static_cast<std::int64_t>(v);
}

// An operand without the batch whose dim 0 would have to grow with it.
inline bool reaches_dim0(const Operand& o, const Shape& out) {
  return !o.batched && o.shape->size() == out.size() && (*o.shape)[0] != 1;
}

// [N, C, spatial...] padded with leading spatial 1s to [N, C, D, H, W].
inline Shape to_5d(const Shape& s) {
  Shape out(s.begin(), s.begin() + 2);
  out.insert(out.end(), 5 - s.size(), 1);
  out.insert(out.end(), s.begin() + 2, s.end());
  return out;
}

// A 5-D [N, C, D, H, W] result back to the rank of `like` ([N, C, spatial...]).
inline Shape from_5d(const Shape& out5, const Shape& like) {
  Shape out(out5.begin(), out5.begin() + 2);
  out.insert(out.end(), out5.end() - static_cast<std::ptrdiff_t>(like.size() - 2), out5.end());
  return out;
}

}  // namespace umwelt::nn::detail
