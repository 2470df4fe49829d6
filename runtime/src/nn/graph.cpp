// Building a network graph: every layer's operands are checked and its output
// shape inferred here, so a Network only ever sees consistent graphs.
#include <algorithm>

#include "umwelt/error.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::nn {
namespace {

[[noreturn]] void fail(const std::string& layer, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, "layer `" + layer + "`: " + why);
}

// [N, C, spatial...] padded with leading spatial 1s to [N, C, D, H, W].
Shape to_5d(const Shape& s) {
  Shape out(s.begin(), s.begin() + 2);
  out.insert(out.end(), 5 - s.size(), 1);
  out.insert(out.end(), s.begin() + 2, s.end());
  return out;
}

}  // namespace

ValueId Graph::new_value(const std::string& name, Shape shape) {
  checked_numel(shape);
  Value v;
  v.name = name;
  v.shape = std::move(shape);
  v.root = values_.size();
  values_.push_back(std::move(v));
  return values_.size() - 1;
}

ValueId Graph::input(const std::string& name, Shape shape) {
  if (!layers_.empty()) fail(name, "inputs must be declared before the first layer");
  if (checked_numel(shape) == 0) fail(name, "input shape " + to_string(shape) + " has a zero dimension");
  const ValueId id = new_value(name, std::move(shape));
  values_[id].batched = inputs_.empty() && !values_[id].shape.empty();  // the first input carries the batch
  inputs_.push_back(id);
  return id;
}

ValueId Graph::constant(const std::string& name, HostTensor value) {
  if (checked_numel(value.shape) != value.data.size())
    fail(name, "constant of shape " + to_string(value.shape) + " has " + std::to_string(value.data.size()) +
                   " values");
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

Layer* Graph::producer(ValueId v) {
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
  values_[id].constant = values_[root].constant;
  values_[id].producer = -1;
  // Per-sample blocks stay contiguous only when dim 0 is kept.
  values_[id].batched = batched && keeps_batch;
  if (batched && !keeps_batch) separable_ = false;
  return id;
}

void Graph::output(ValueId value, const std::string& name) {
  values_.at(value);
  outputs_.emplace_back(value, name);
}

Shape Graph::infer(const Layer& l) const {
  auto in = [&](std::size_t i) -> const Shape& { return values_.at(l.inputs.at(i)).shape; };
  auto need_inputs = [&](std::size_t lo, std::size_t hi) {
    if (l.inputs.size() < lo || l.inputs.size() > hi)
      fail(l.name, "takes " + std::to_string(lo) + " to " + std::to_string(hi) + " inputs, got " +
                       std::to_string(l.inputs.size()));
    for (ValueId v : l.inputs)
      if (v >= values_.size()) fail(l.name, "input value " + std::to_string(v) + " does not exist");
  };
  switch (l.kind) {
    case LayerKind::conv: {
      need_inputs(2, 3);
      const Shape &x = in(0), &w = in(1);
      if (x.size() < 3 || x.size() > 5 || w.size() != x.size())
        fail(l.name, "conv needs input [N, C, spatial...] with 1-3 spatial dims and a weight of the same rank, got " +
                         to_string(x) + " and " + to_string(w));
      if (l.inputs.size() == 3 && in(2) != Shape{w[0]})
        fail(l.name, "bias " + to_string(in(2)) + " must be [" + std::to_string(w[0]) + "]");
      Shape out5 = ops::conv3d_output_shape(to_5d(x), to_5d(w), l.conv);
      Shape out(out5.begin(), out5.begin() + 2);
      out.insert(out.end(), out5.end() - static_cast<std::ptrdiff_t>(x.size() - 2), out5.end());
      return out;
    }
    case LayerKind::gemm: {
      // a [..., M, K] (or [K, M] transposed) @ b [K, N] (or [N, K]); with a batched b
      // [B..., K, N], a is [B..., M, K] with the same leading dims or 2-D (shared).
      need_inputs(2, 3);
      const Shape &a = in(0), &b = in(1);
      if (a.size() < 2 || b.size() < 2 || ((l.trans_a || l.trans_b) && (a.size() != 2 || b.size() != 2)))
        fail(l.name, "gemm needs a [..., M, K] and b [..., K, N] (2-D when transposed), got " + to_string(a) +
                         " and " + to_string(b));
      const std::size_t k = l.trans_a ? a[0] : a.back();
      const std::size_t kb = l.trans_b ? b[1] : b[b.size() - 2], n = l.trans_b ? b[0] : b.back();
      if (k != kb) fail(l.name, "inner dimensions differ: a " + to_string(a) + ", b " + to_string(b));
      Shape out;
      if (b.size() == 2) {
        out = l.trans_a ? Shape{a[1], n} : a;
        out.back() = n;
      } else {
        if (a.size() != 2 && (a.size() != b.size() || !std::equal(a.begin(), a.end() - 2, b.begin())))
          fail(l.name, "batched product needs equal leading dims (or a 2-D a): " + to_string(a) + " @ " +
                           to_string(b));
        out = Shape(b.begin(), b.end() - 2);
        out.push_back(a[a.size() - 2]);
        out.push_back(n);
      }
      if (l.inputs.size() == 3 && broadcast_shapes(in(2), out) != out)
        fail(l.name, "c " + to_string(in(2)) + " does not broadcast to the output " + to_string(out));
      if (l.inputs.size() == 3 && out.size() > 2 && in(2).size() > 1 && in(2) != out)
        fail(l.name, "c " + to_string(in(2)) + " must be [N] or the output's shape " + to_string(out));
      return out;
    }
    case LayerKind::unary:
      need_inputs(1, 1);
      return in(0);
    case LayerKind::binary:
      need_inputs(2, 2);
      return broadcast_shapes(in(0), in(1));
    case LayerKind::concat: {
      need_inputs(1, 1 << 20);
      Shape out = in(0);
      if (l.axis >= out.size()) fail(l.name, "concat axis " + std::to_string(l.axis) + " out of range");
      for (std::size_t i = 1; i < l.inputs.size(); ++i) {
        Shape s = in(i);
        if (s.size() != out.size()) fail(l.name, "concat inputs differ in rank");
        const std::size_t along = s[l.axis];
        s[l.axis] = out[l.axis];
        if (s != out) fail(l.name, "concat input " + to_string(in(i)) + " does not match " + to_string(in(0)));
        out[l.axis] += along;
      }
      return out;
    }
    case LayerKind::softmax:
      need_inputs(1, 1);
      if (l.axis >= in(0).size()) fail(l.name, "softmax axis " + std::to_string(l.axis) + " out of range");
      return in(0);
    case LayerKind::maxpool:
    case LayerKind::avgpool: {
      need_inputs(1, 1);
      const Shape& x = in(0);
      if (x.size() < 3 || x.size() > 5) fail(l.name, "pooling needs [N, C, spatial...] with 1-3 spatial dims");
      const Shape out5 = ops::pool3d_output_shape(to_5d(x), l.pool);
      Shape out(out5.begin(), out5.begin() + 2);
      out.insert(out.end(), out5.end() - static_cast<std::ptrdiff_t>(x.size() - 2), out5.end());
      return out;
    }
    case LayerKind::global_avgpool: {
      need_inputs(1, 1);
      Shape out = in(0);
      if (out.size() < 3) fail(l.name, "global pooling needs [N, C, spatial...]");
      std::fill(out.begin() + 2, out.end(), 1);
      return out;
    }
  }
  fail(l.name, "unknown layer kind");
}

ValueId Graph::add(Layer layer) {
  Shape out = infer(layer);
  if (checked_numel(out) == 0) fail(layer.name, "output " + to_string(out) + " is empty");
  // Batch bookkeeping: which outputs carry the batch, and whether any layer mixes samples.
  bool batched = false;
  for (ValueId v : layer.inputs) batched = batched || values_[v].batched;
  if (batched) {
    const std::size_t b0 = declared_batch();
    bool ok = out[0] == b0;
    for (std::size_t i = 0; i < layer.inputs.size(); ++i) {
      const Value& v = values_[layer.inputs[i]];
      if (v.batched) {
        ok = ok && v.shape.size() == out.size();
      } else {
        // A per-sample operand must broadcast along dim 0 (or not reach it).
        const bool reaches_dim0 = v.shape.size() == out.size() && v.shape[0] != 1;
        const bool elementwise = layer.kind == LayerKind::binary || layer.kind == LayerKind::concat;
        if (elementwise && reaches_dim0) ok = false;
        if (layer.kind == LayerKind::concat) ok = false;  // a fixed block cannot grow with the batch
        if (layer.kind == LayerKind::gemm && i == 2 && reaches_dim0) ok = false;
      }
    }
    if (layer.kind == LayerKind::gemm &&
        (layer.trans_a || values_[layer.inputs[1]].batched || values_[layer.inputs[1]].shape.size() > 2))
      ok = false;
    if ((layer.kind == LayerKind::concat || layer.kind == LayerKind::softmax) && layer.axis == 0) ok = false;
    if (!ok) separable_ = false;
  }
  const ValueId id = new_value(layer.name, std::move(out));
  values_[id].batched = batched;
  values_[id].producer = static_cast<int>(layers_.size());
  layer.output = id;
  layers_.push_back(std::move(layer));
  return id;
}

}  // namespace umwelt::nn
