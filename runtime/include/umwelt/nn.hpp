#pragma once
// The network executor: a graph of layers built through `Graph`, loaded onto a
// Context as a `Network` (constants uploaded once, activations planned into one
// reused arena) and run with one call on device tensors (or host ones). Layers are
// registered ops; graph rewrites (folds, fusions) are passes that rebuild the
// graph through its checks. Knows nothing about file formats.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "umwelt/context.hpp"
#include "umwelt/conv_transpose.hpp"
#include "umwelt/export.hpp"
#include "umwelt/ops.hpp"
#include "umwelt/resize.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::nn {
namespace detail {
class Op;  // a registered layer op (runtime/src/nn/op.hpp)
}

using ValueId = std::size_t;

// A host-side f32 tensor, C order.
struct HostTensor {
  Shape shape;
  std::vector<float> data;
};

// One layer: `op` names a registered op (runtime/src/nn/ops/, one file each):
//   conv            x, w[, b]; 1-3 spatial dims; `conv`, fused `activation` / `slope`
//   conv_transpose  x, w [C, K / groups, kernel...][, b]; 1-3 spatial dims; `conv_transpose`,
//                   fused `activation` / `slope`
//   gemm            out = act(alpha * op(a) @ op(b) + beta * c); a, b[, c]; a may have
//                   leading dims (flattened), b is 2-D (or batched with a's leading dims)
//   unary           `unary` with alpha / beta as in ops::unary
//   binary          `binary`, NumPy broadcasting
//   batch_norm      x, scale, shift: x * scale + shift (inference batch norm with its
//                   statistics folded into a per-channel scale and shift); out has x's shape
//   concat          along `axis`
//   maxpool, avgpool  `pool`
//   maxpool_indices x -> u32 flat input index of each window's maximum (`pool`;
//                   attribute `column_major` 1: ONNX storage_order 1)
//   max_unpool      x f32, indices u32 (of the default unpooled shape, from `pool`)
//                   -> zeros with x at the indices; attribute `output_shape` (the
//                   full shape) zero-pads that at the end of each axis (ONNX)
//   argmax          x -> u32 index of the first maximum along `axis` (attribute
//                   `keepdims`, default 1)
//   global_avgpool  [N, C, spatial...] -> [N, C, 1...]
//   softmax         over `axis`, `log` for log_softmax
//   transpose       output dim i is input dim perm[i]
//   resize          [N, C, spatial...] (1-3 spatial dims), `resize` options (scales
//                   aligned to the last spatial dims); an axis of scale 0 takes its
//                   length from attributes["sizes"] (one value per spatial dim)
//   slice           attributes `begin`, `end`: the box [begin, end) of each dim (dim 0 whole)
//   lrn             ops::lrn across channels; attributes size (required), alpha, beta, bias,
//                   before (window channels before c; default floor((size - 1) / 2), ONNX's)
//   pad             attributes pads (2 * rank: the begins of every axis, then the ends; < 0
//                   crops), value, mode (0 constant, 1 edge, 2 reflect; those two: pads >= 0)
//   reduce          attributes op (0 sum, 1 max, 2 mean), axes (empty: all), keepdims (default 1);
//                   the reduced axes of size > 1 must be neighbours (size-1 axes between are skipped)
// Which fields matter depends on the op. Values are f32 unless an op says
// otherwise (e.g. indices or labels as u32); an op takes only f32 operands unless
// it says otherwise, and Graph::add checks that.
struct Layer {
  std::string op = "unary";
  std::string name;  // shown in errors
  std::vector<ValueId> inputs;
  ValueId output = 0;
  ops::Conv3dOptions conv;  // conv
  ops::ConvTransposeOptions conv_transpose;  // conv_transpose (its activation: the fields below)
  ops::Pool3dOptions pool;  // maxpool / avgpool
  ops::ResizeOptions resize;  // resize
  bool trans_a = false, trans_b = false;  // gemm
  float alpha = 1.f, beta = 1.f;          // gemm, unary
  ops::Activation activation = ops::Activation::none;  // fused after conv / gemm
  float slope = 0.01f;
  ops::UnaryOp unary = ops::UnaryOp::identity;
  ops::BinaryOp binary = ops::BinaryOp::add;
  std::size_t axis = 0;           // concat, softmax
  bool log = false;               // softmax -> log_softmax
  std::vector<std::size_t> perm;  // transpose
  // Attributes of ops that have no field above (a new op reads its own names here,
  // so adding one needs no change to this struct).
  std::map<std::string, std::vector<double>> attributes;
};

// The registered op names, sorted.
UMWELT_API std::vector<std::string> registered_ops();

// A network description. Shapes are full shapes at the declared batch; the
// first input's dim 0 is the batch dimension. Every builder call checks its
// operands and throws Error(invalid_argument) naming the layer; input names and
// output names are each unique.
class UMWELT_API Graph {
 public:
  // `dtype`: f32, or u32 / i32 for an input of indices or labels (device runs only).
  ValueId input(const std::string& name, Shape shape, DType dtype = DType::f32);
  ValueId constant(const std::string& name, HostTensor value);
  // Same elements as `source`, another shape (no copy).
  ValueId reshape(ValueId source, Shape shape);
  ValueId add(Layer layer);  // infers the output shape; returns the output value
  void output(ValueId value, const std::string& name);

  // References into the graph stay valid only until the next value is added.
  const Shape& shape(ValueId v) const { return values_.at(v).shape; }
  DType dtype(ValueId v) const { return values_.at(v).dtype; }
  bool is_constant(ValueId v) const { return values_.at(v).constant >= 0; }
  // The data of a constant value (or of a reshape of one); valid until the next constant is added.
  const HostTensor& constant_data(ValueId v) const;
  // The layer whose output `v` is, or nullptr for inputs, constants and views (reshapes).
  // Layers are changed only by rebuilding the graph (see the passes below).
  const Layer* producer(ValueId v) const;
  // How many layer inputs and graph outputs read `v`'s storage (through any view of it).
  std::size_t readers(ValueId v) const { return readers_.at(values_.at(v).root); }
  std::size_t value_count() const { return values_.size(); }

  struct Value {
    std::string name;
    Shape shape;
    ValueId root;            // the value whose storage this one uses (itself unless a reshape)
    ValueId source;          // what a reshape was made from (itself otherwise)
    int producer = -1;       // layer index, -1 for inputs and constants
    int constant = -1;       // index into constants_
    bool batched = false;    // dim 0 is the batch dimension
    DType dtype = DType::f32;  // constants are f32; an input as declared; a layer's output as its op says
  };
  const std::vector<Value>& values() const { return values_; }
  const std::vector<Layer>& layers() const { return layers_; }
  const std::vector<ValueId>& inputs() const { return inputs_; }
  const std::vector<std::pair<ValueId, std::string>>& outputs() const { return outputs_; }
  const std::vector<HostTensor>& constants() const { return constants_; }
  // False when some layer mixes samples along dim 0 (e.g. softmax over axis 0):
  // such a network runs only at its declared batch.
  bool batch_separable() const { return separable_; }
  std::size_t declared_batch() const;

 private:
  ValueId new_value(const std::string& name, Shape shape);
  std::vector<Value> values_;
  std::vector<Layer> layers_;
  std::vector<HostTensor> constants_;
  std::vector<ValueId> inputs_;
  std::vector<std::pair<ValueId, std::string>> outputs_;
  std::vector<std::size_t> readers_;  // per root value
  bool separable_ = true;
};

// ---- graph passes (passes.cpp) ------------------------------------------------
// A pass rewrites groups of layers into equivalent ones by rebuilding the graph
// through the builders above, so every replacement passes the same checks as a
// hand-built layer. A pass runs until it matches nothing and returns how many
// groups it replaced.

// Conv (no activation yet, constant weight and bias) whose only reader is a
// batch_norm with constant scale and shift: w' = w * scale[k], b' = b * scale[k] + shift[k].
UMWELT_API std::size_t fold_batch_norm(Graph& graph);
// A gemm of two operands (no activation, beta 1) whose only reader adds a constant c
// (c of rank <= 1, or 2 for a 2-D output, broadcasting to the output): c becomes its bias.
UMWELT_API std::size_t fuse_matmul_bias(Graph& graph);
// Conv, conv_transpose or gemm (no activation yet) whose only reader is a relu /
// leaky_relu unary: the activation runs inside the conv / gemm.
UMWELT_API std::size_t fuse_activations(Graph& graph);
// The passes above in the order the ONNX importer uses (folds before fusions, so
// Conv -> BatchNormalization -> Relu becomes one conv); returns the groups replaced.
UMWELT_API std::size_t optimize(Graph& graph);

// Writing a pass. `layers` are indices into the graph being rewritten, ascending,
// the first being the layer the rule was asked about; the group's value is the
// last layer's output, and the other layers' outputs may be read only inside the
// group. `build` adds the replacement to the new graph, reading old values
// through `value` (which maps an old value to its new one; old layer outputs are
// there once their layer has been rebuilt, constants at any time), and returns the
// new value; it must have the old value's shape and batch dimension.
struct Fusion {
  std::vector<std::size_t> layers;
  std::function<ValueId(Graph& out, const std::function<ValueId(ValueId)>& value)> build;
};
using Rule = std::function<std::optional<Fusion>(const Graph& graph, std::size_t layer)>;
// Applies `rule` until it matches nothing; errors name `pass` and the layer.
UMWELT_API std::size_t rewrite(Graph& graph, const std::string& pass, const Rule& rule);

// Where each activation lives in the arena, for one batch size.
struct MemoryPlan {
  std::size_t batch = 0;
  std::uint64_t peak_bytes = 0;       // arena size: what the plan needs at once
  std::uint64_t activation_bytes = 0; // sum of every activation, as if none were reused
  std::map<ValueId, std::uint64_t> offset;  // byte offset of each root activation
  std::map<ValueId, std::uint64_t> bytes;   // its (aligned) size
  // Steps in which it is alive: inputs are written at step 0, layer i's output at
  // step i + 1; graph outputs live to the last step.
  std::map<ValueId, std::pair<std::size_t, std::size_t>> lifetime;
};

// A Graph loaded on one Context. Constants are uploaded here; runs reuse one
// arena per sub-batch size. Not thread-safe (like the Context).
//
// Batches: the first input's dim 0 may be any batch N >= 1 when the graph is
// batch-separable (else it must be the declared batch); a run is split into
// sub-batches (slices along dim 0) when the activations of all N would not fit
// the device's max buffer or the context's memory budget.
class UMWELT_API Network {
 public:
  Network(Context& ctx, Graph graph);

  // On the device. `inputs` names every graph input with a contiguous tensor of
  // this context, of the input's dtype (f32 unless declared otherwise) and the
  // graph's shape (dim 0 of the first one: the batch N). For each graph output
  // `name`: when `outputs[name]` holds a tensor (contiguous, of the output's dtype
  // and this context, the output's shape at batch N, not overlapping an input or
  // another output) the result is written there; otherwise a new tensor is
  // allocated and stored in `outputs[name]` — the caller's, valid as long as it is
  // held (later runs do not touch it). Inputs and outputs are copied to and from the
  // network's arena on the device (ops::copy), never through the host. Returns once
  // the work is queued; the Event covers it. Whatever comes later on the context
  // (a download, an upload into or a map of an input, another run) is ordered
  // after it.
  // Errors name the input or output and the cause (unknown or missing name, shape,
  // dtype, layout, context).
  Event run(const std::map<std::string, Tensor>& inputs, std::map<std::string, Tensor>& outputs);

  // On the host: `inputs` one per graph input, in order; returns the outputs in
  // graph order. Every input and output must be f32 (u32 ones: use the device run). Uploads straight into the arena and downloads straight from it
  // (blocking), and otherwise runs exactly as the device overload.
  std::vector<HostTensor> run(const std::vector<HostTensor>& inputs);

  // The liveness-based plan for `batch` samples (no allocation).
  MemoryPlan plan(std::size_t batch) const;
  // The sub-batch size a run of `batch` samples would use.
  std::size_t sub_batch(std::size_t batch) const;
  std::uint64_t constant_bytes() const { return constant_bytes_; }
  const Graph& graph() const { return graph_; }
  Context& context() const { return *ctx_; }

 private:
  // Moves sub-batch [first, first + count) of input / output `index` between the
  // caller and the arena view `arena_view`.
  using Transfer = std::function<void(std::size_t index, std::size_t first, std::size_t count, const Tensor& arena_view)>;
  // Plans, sub-batches and dispatches a run of `batch` samples.
  Event execute(std::size_t batch, const Transfer& load, const Transfer& store);
  // Checks input `i`'s shape against the graph's; returns the batch it implies.
  std::size_t check_input_shape(std::size_t i, const Shape& got, const std::string& what) const;
  bool batched(ValueId v) const;
  Shape shape_at(ValueId v, std::size_t batch) const;
  Tensor view(ValueId v, std::size_t batch, const MemoryPlan& plan, const Buffer& arena) const;
  Context* ctx_;
  Graph graph_;
  std::vector<const detail::Op*> ops_;  // each layer's registered op, looked up once
  std::vector<Buffer> constant_buffers_;
  std::uint64_t constant_bytes_ = 0;
  Buffer arena_;
};

}  // namespace umwelt::nn
