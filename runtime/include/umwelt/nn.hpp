#pragma once
// The network executor: a graph of layers built through `Graph`, loaded onto a
// Context as a `Network` (constants uploaded once, activations planned into one
// reused arena) and run with one call. Knows nothing about file formats.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/ops.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::nn {

using ValueId = std::size_t;

// A host-side f32 tensor, C order.
struct HostTensor {
  Shape shape;
  std::vector<float> data;
};

enum class LayerKind { conv, gemm, unary, binary, concat, maxpool, avgpool, global_avgpool, softmax, transpose };

// One layer; which fields matter depends on `kind`.
struct Layer {
  LayerKind kind = LayerKind::unary;
  std::string name;  // shown in errors
  std::vector<ValueId> inputs;
  ValueId output = 0;
  ops::Conv3dOptions conv;  // conv: inputs x, w[, b]; 1-3 spatial dims
  ops::Pool3dOptions pool;  // maxpool / avgpool
  // gemm: out = act(alpha * op(a) @ op(b) + beta * c); inputs a, b[, c]; a may have
  // leading dims (flattened), b is 2-D.
  bool trans_a = false, trans_b = false;
  float alpha = 1.f, beta = 1.f;
  ops::Activation activation = ops::Activation::none;  // fused after conv / gemm
  float slope = 0.01f;
  ops::UnaryOp unary = ops::UnaryOp::identity;  // unary: alpha / beta as in ops::unary
  ops::BinaryOp binary = ops::BinaryOp::add;    // binary: NumPy broadcasting
  std::size_t axis = 0;                         // concat, softmax
  bool log = false;                             // softmax -> log_softmax
  std::vector<std::size_t> perm;                // transpose: output dim i is input dim perm[i]
};

// A network description. Shapes are full shapes at the declared batch; the
// first input's dim 0 is the batch dimension. Every builder call checks its
// operands and throws Error(invalid_argument) naming the layer.
class UMWELT_API Graph {
 public:
  ValueId input(const std::string& name, Shape shape);
  ValueId constant(const std::string& name, HostTensor value);
  // Same elements as `source`, another shape (no copy).
  ValueId reshape(ValueId source, Shape shape);
  ValueId add(Layer layer);  // infers the output shape; returns the output value
  void output(ValueId value, const std::string& name);

  // References into the graph stay valid only until the next value is added.
  const Shape& shape(ValueId v) const { return values_.at(v).shape; }
  bool is_constant(ValueId v) const { return values_.at(v).constant >= 0; }
  // The data of a constant value (or of a reshape of one); valid until the next constant is added.
  const HostTensor& constant_data(ValueId v) const;
  // The layer that produces `v`, or nullptr for inputs, constants and views of them.
  Layer* producer(ValueId v);
  std::size_t value_count() const { return values_.size(); }

  struct Value {
    std::string name;
    Shape shape;
    ValueId root;            // the value whose storage this one uses (itself unless a reshape)
    int producer = -1;       // layer index, -1 for inputs and constants
    int constant = -1;       // index into constants_
    bool batched = false;    // dim 0 is the batch dimension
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
  Shape infer(const Layer& layer) const;
  std::vector<Value> values_;
  std::vector<Layer> layers_;
  std::vector<HostTensor> constants_;
  std::vector<ValueId> inputs_;
  std::vector<std::pair<ValueId, std::string>> outputs_;
  bool separable_ = true;
};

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
class UMWELT_API Network {
 public:
  Network(Context& ctx, Graph graph);

  // Runs the network on `inputs` (one per graph input, in order). The first
  // input's dim 0 may be any batch N >= 1 when the graph is batch-separable (else it
  // must be the declared batch); the run is split into sub-batches when the
  // activations of all N would not fit the device's max buffer or the context's
  // memory budget. Returns the outputs in graph order.
  std::vector<HostTensor> run(const std::vector<HostTensor>& inputs);

  // The liveness-based plan for `batch` samples (no allocation).
  MemoryPlan plan(std::size_t batch) const;
  // The sub-batch size a run of `batch` samples would use.
  std::size_t sub_batch(std::size_t batch) const;
  std::uint64_t constant_bytes() const { return constant_bytes_; }
  const Graph& graph() const { return graph_; }
  Context& context() const { return *ctx_; }

 private:
  Shape shape_at(ValueId v, std::size_t batch) const;
  Tensor view(ValueId v, std::size_t batch, const MemoryPlan& plan, const Buffer& arena) const;
  void dispatch(const Layer& layer, std::size_t batch, const MemoryPlan& plan, const Buffer& arena);
  Context* ctx_;
  Graph graph_;
  std::vector<Buffer> constant_buffers_;
  std::uint64_t constant_bytes_ = 0;
  Buffer arena_;
};

}  // namespace umwelt::nn
