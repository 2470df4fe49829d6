// Building a network graph: every layer's operands are checked and its output
// shape inferred (by its registered op) here, so a Network only ever sees
// consistent graphs.
#include <algorithm>

#include "op.hpp"
#include "umwelt/error.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::nn {
using detail::fail;

ValueId Graph::new_value(const std::string& name, Shape shape) {
  checked_numel(shape);
  Value v;
  v.name = name;
  v.shape = std::move(shape);
  v.root = v.source = values_.size();
  values_.push_back(std::move(v));
  readers_.push_back(0);
  return values_.size() - 1;
}

ValueId Graph::input(const std::string& name, Shape shape, DType dtype) {
  if (!layers_.empty()) fail(name, "inputs must be declared before the first layer");
  if (checked_numel(shape) == 0) fail(name, "input shape " + to_string(shape) + " has a zero dimension");
  for (ValueId v : inputs_)
    if (values_[v].name == name) fail(name, "a graph input of this name exists already");
  const ValueId id = new_value(name, std::move(shape));
  values_[id].batched = inputs_.empty() && !values_[id].shape.empty();  // the first input carries the batch
  values_[id].dtype = dtype;
  inputs_.push_back(id);
  return id;
}

ValueId Graph::constant(const std::string& name, HostTensor value) {
  if (checked_numel(value.shape) != value.data.size())
    fail(name, "constant of shape " + to_string(value.shape) + " has " + std::to_string(value.data.size()) + " values");
  const ValueId id = new_value(name, value.shape);
  values_[id].constant = static_cast<int>(constants_.size());
  constants_.push_back(std::move(value));
  return id;
}

const HostTensor& Graph::constant_data(ValueId v) const {
  const Value& root = values_.at(values_.at(v).root);
  if (root.constant < 0) throw Error(ErrorCode::invalid_argument, "value `" + root.name + "` is not a constant");
  return constants_[static_cast<std::size_t>(root.constant)];
}

const Layer* Graph::producer(ValueId v) const {
  const int p = values_.at(v).producer;
  return p < 0 ? nullptr : &layers_[static_cast<std::size_t>(p)];
}

std::size_t Graph::declared_batch() const {
  return inputs_.empty() || values_[inputs_[0]].shape.empty() ? 1 : values_[inputs_[0]].shape[0];
}

ValueId Graph::reshape(ValueId source, Shape shape) {
  const Value& src = values_.at(source);
  if (checked_numel(shape) != checked_numel(src.shape))
    fail(src.name, "cannot reshape " + to_string(src.shape) + " to " + to_string(shape) + ": element counts differ");
  const bool batched = src.batched;
  const bool keeps_batch = !shape.empty() && shape[0] == src.shape[0];
  const ValueId root = src.root, id = new_value(src.name, std::move(shape));
  values_[id].root = root;
  values_[id].source = source;
  values_[id].constant = values_[root].constant;
  values_[id].dtype = values_[root].dtype;
  values_[id].producer = -1;
  // Per-sample blocks stay contiguous only when dim 0 is kept.
  values_[id].batched = batched && keeps_batch;
  if (batched && !keeps_batch) separable_ = false;
  return id;
}

void Graph::output(ValueId value, const std::string& name) {
  const ValueId root = values_.at(value).root;
  for (const auto& o : outputs_)
    if (o.second == name) throw Error(ErrorCode::invalid_argument, "graph output `" + name + "` is declared twice");
  outputs_.emplace_back(value, name);
  ++readers_[root];
}

ValueId Graph::add(Layer layer) {
  const detail::Op& op = detail::find_op(layer.op, layer.name);
  std::vector<Shape> in;
  std::vector<DType> types;
  for (ValueId v : layer.inputs) {
    if (v >= values_.size()) fail(layer.name, "input value " + std::to_string(v) + " does not exist");
    in.push_back(values_[v].shape);
    types.push_back(values_[v].dtype);
  }
  Shape out = op.infer(layer, in);
  const DType type = op.dtype(layer, types);
  if (checked_numel(out) == 0) fail(layer.name, "output " + to_string(out) + " is empty");
  // Batch bookkeeping: which outputs carry the batch, and whether any layer mixes samples.
  bool batched = false;
  for (ValueId v : layer.inputs) batched = batched || values_[v].batched;
  if (batched) {
    bool ok = out[0] == declared_batch();
    std::vector<detail::Operand> operands;
    for (ValueId v : layer.inputs) {
      const Value& value = values_[v];
      ok = ok && (!value.batched || value.shape.size() == out.size());
      operands.push_back({&value.shape, value.batched});
    }
    if (!ok || !op.separable(layer, operands, out)) separable_ = false;
  }
  for (ValueId v : layer.inputs) ++readers_[values_[v].root];
  const ValueId id = new_value(layer.name, std::move(out));
  values_[id].batched = batched;
  values_[id].dtype = type;
  values_[id].producer = static_cast<int>(layers_.size());
  layer.output = id;
  layers_.push_back(std::move(layer));
  return id;
}

}  // namespace umwelt::nn
