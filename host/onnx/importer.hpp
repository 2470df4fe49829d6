#pragma once
// The ONNX importer's internals, shared by its core (onnx_import.cpp) and the op
// builders (ops/*.cpp). Each ONNX op is one OpEntry: its support-table row and the
// function that builds its layers, defined together in the op's file and listed
// once in UMWELT_ONNX_OPS below.
#include <onnx/onnx_pb.h>

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tensor_proto.hpp"
#include "umwelt/error.hpp"
#include "umwelt/nn.hpp"
#include "umwelt/onnx/import.hpp"

// Every supported op, in the order of the support table (docs/ONNX.md). Adding an
// op: its file in ops/ defining `const OpEntry op_<Name>{...}`, and one line here.
#define UMWELT_ONNX_OPS(X) \
  X(Conv)                  \
  X(ConvTranspose)         \
  X(MaxPool)               \
  X(MaxUnpool)             \
  X(AveragePool)           \
  X(GlobalAveragePool)     \
  X(PRelu)                 \
  X(Softmax)               \
  X(LogSoftmax)            \
  X(ArgMax)                \
  X(Relu)                  \
  X(LeakyRelu)             \
  X(Sigmoid)               \
  X(Tanh)                  \
  X(HardSigmoid)           \
  X(HardSwish)             \
  X(Clip)                  \
  X(Gemm)                  \
  X(MatMul)                \
  X(Add)                   \
  X(Mul)                   \
  X(Sub)                   \
  X(Div)                   \
  X(Max)                   \
  X(Min)                   \
  X(Flatten)               \
  X(Reshape)               \
  X(Identity)              \
  X(Dropout)               \
  X(BatchNormalization)    \
  X(Concat)                \
  X(LRN)                   \
  X(Pad)                   \
  X(ReduceMean)            \
  X(ReduceMax)             \
  X(ReduceSum)             \
  X(Squeeze)               \
  X(Unsqueeze)             \
  X(Transpose)             \
  X(Constant)              \
  X(Resize)                \
  X(Upsample)              \
  X(Shape)                 \
  X(Gather)                \
  X(Slice)                 \
  X(Cast)                  \
  X(ConstantOfShape)       \
  X(Floor)

namespace umwelt::onnx {

using nn::Layer;
using nn::ValueId;
using ::onnx::AttributeProto;
using ::onnx::NodeProto;

class Importer;
using Builder = std::function<void(Importer&, const NodeProto&)>;

struct OpEntry {
  OpSupport info;
  Builder build;
};
#define UMWELT_ONNX_DECLARE(name) extern const OpEntry op_##name;
UMWELT_ONNX_OPS(UMWELT_ONNX_DECLARE)
#undef UMWELT_ONNX_DECLARE

// The node being built, its attributes and the values defined so far.
class Importer {
 public:
  Importer(std::string what, const ImportOptions& o) : what_(std::move(what)), options_(o) {}

  nn::Graph graph;
  int opset = 0;

  [[noreturn]] void fail(const std::string& why) const { throw Error(ErrorCode::invalid_argument, where() + why); }
  std::string where() const {
    if (!node_) return what_ + ": ";
    return what_ + ": node `" +
           (node_->name().empty() ? node_->output_size() ? node_->output(0) : "?" : node_->name()) + "` (" +
           node_->op_type() + "): ";
  }

  void run(const ::onnx::ModelProto& model);

  // ---- attributes ----
  const AttributeProto* attr(const std::string& name) const {
    for (const auto& a : node_->attribute())
      if (a.name() == name) return &a;
    return nullptr;
  }
  std::int64_t attr_int(const std::string& name, std::int64_t def) const {
    const AttributeProto* a = attr(name);
    if (!a) return def;
    if (a->type() != AttributeProto::INT) fail("attribute `" + name + "` must be an int");
    return a->i();
  }
  float attr_float(const std::string& name, float def) const {
    const AttributeProto* a = attr(name);
    if (!a) return def;
    if (a->type() != AttributeProto::FLOAT) fail("attribute `" + name + "` must be a float");
    return a->f();
  }
  std::vector<std::int64_t> attr_ints(const std::string& name) const {
    const AttributeProto* a = attr(name);
    if (!a) return {};
    if (a->type() != AttributeProto::INTS) fail("attribute `" + name + "` must be a list of ints");
    return {a->ints().begin(), a->ints().end()};
  }
  std::string attr_string(const std::string& name, const std::string& def) const {
    const AttributeProto* a = attr(name);
    if (!a) return def;
    if (a->type() != AttributeProto::STRING) fail("attribute `" + name + "` must be a string");
    return a->s();
  }

  // ---- values ----
  bool has_input(int i) const { return node_->input_size() > i && !node_->input(i).empty(); }
  ValueId in(int i) {
    if (!has_input(i)) fail("input " + std::to_string(i) + " is missing");
    const std::string& name = node_->input(i);
    if (auto it = env_.find(name); it != env_.end()) return it->second;
    if (auto it = consts_.find(name); it != consts_.end()) {
      if (it->second.dtype != ::onnx::TensorProto_DataType_FLOAT)
        fail("input `" + name + "` has dtype " + dtype_name(it->second.dtype) + "; only FLOAT is supported here");
      const ValueId v = graph.constant(name, {it->second.shape, it->second.f32});
      env_[name] = v;
      return v;
    }
    fail("input `" + name + "` is not defined before this node");
  }
  // An integer constant input (a Reshape shape, ...).
  std::vector<std::int64_t> int_constant(int i) {
    if (!has_input(i)) fail("input " + std::to_string(i) + " is missing");
    auto it = consts_.find(node_->input(i));
    if (it == consts_.end() || it->second.dtype == ::onnx::TensorProto_DataType_FLOAT)
      fail("input " + std::to_string(i) + " `" + node_->input(i) +
           "` must be an integer constant (an initializer or Constant node)");
    return it->second.i64;
  }
  // A FLOAT constant input (Resize's scales, ...); `what` names it in errors.
  std::vector<float> float_constant(int i, const char* what) {
    if (!has_input(i)) fail("input `" + std::string(what) + "` is missing");
    auto it = consts_.find(node_->input(i));
    if (it == consts_.end() || it->second.dtype != ::onnx::TensorProto_DataType_FLOAT)
      fail("input `" + std::string(what) + "` (`" + node_->input(i) +
           "`) must be a FLOAT tensor known at load (an initializer, a Constant node or folded shape arithmetic)");
    return it->second.f32;
  }
  bool is_load_constant(int i) const { return has_input(i) && consts_.count(node_->input(i)); }
  // The value of input i when it is known at load, else nullptr.
  const DecodedTensor* load_constant(int i) const {
    if (!has_input(i)) return nullptr;
    auto it = consts_.find(node_->input(i));
    return it == consts_.end() ? nullptr : &it->second;
  }
  // The graph value of input i when it is one (not a load constant), else nullptr.
  const ValueId* graph_value(int i) const {
    if (!has_input(i)) return nullptr;
    auto it = env_.find(node_->input(i));
    return it == env_.end() ? nullptr : &it->second;
  }
  const NodeProto& node() const { return *node_; }
  void define(int output, ValueId v) {
    if (node_->output_size() <= output) fail("output " + std::to_string(output) + " is missing");
    env_[node_->output(output)] = v;
  }
  void define_constant(DecodedTensor t, int output = 0) { consts_[node_->output(output)] = std::move(t); }
  void no_extra_outputs(int allowed) const {
    for (int i = allowed; i < node_->output_size(); ++i)
      if (!node_->output(i).empty())
        fail("output " + std::to_string(i) + " (`" + node_->output(i) + "`) is not supported (training-only output)");
  }
  std::size_t rank(ValueId v) const { return graph.shape(v).size(); }
  std::size_t axis(std::int64_t a, std::size_t r, const char* attr_name, bool negative_ok) const {
    if ((a < 0 && !negative_ok) || a < -std::int64_t(r) || a >= std::int64_t(r))
      fail("attribute `" + std::string(attr_name) + "` = " + std::to_string(a) + " is out of range for rank " +
           std::to_string(r));
    return static_cast<std::size_t>(a < 0 ? a + std::int64_t(r) : a);
  }
  // A layer of registered op `op` (nn.hpp) named after the node.
  Layer layer(const char* op) const {
    Layer l;
    l.op = op;
    l.name = node_->name().empty() ? node_->output(0) : node_->name();
    return l;
  }

 private:
  std::string what_;
  ImportOptions options_;
  const NodeProto* node_ = nullptr;
  std::map<std::string, ValueId> env_;
  std::map<std::string, DecodedTensor> consts_;
};

// Spatial attributes (kernel_shape, strides, pads, dilations) into the 3-D
// (d, h, w) arrays of the kernels; missing leading axes are 1 / 0.
struct Spatial {
  std::array<std::uint32_t, 3> kernel{1, 1, 1}, stride{1, 1, 1}, pad_begin{0, 0, 0}, pad_end{0, 0, 0},
      dilation{1, 1, 1};
};
// Shape arithmetic on values known at load (ops/fold.cpp): evaluates the node on
// the host and defines its output as a load constant when every input is one
// (Shape needs only the static shape). Returns false when it cannot.
bool fold_at_load(Importer& im, const NodeProto& n);

Spatial spatial_attrs(Importer& im, std::size_t dims, const Shape& in_shape, const std::vector<std::size_t>& kernel);

}  // namespace umwelt::onnx
