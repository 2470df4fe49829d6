// Running a Graph: constants uploaded once, activations placed in one arena by
// a liveness plan, layers dispatched back to back with no host round trip, and
// batches split when the arena would not fit the device or the budget.
#include <algorithm>
#include <limits>

#include "umwelt/error.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::nn {
namespace {

constexpr std::uint64_t kAlign = 256;  // bytes; keeps every activation aligned for vector loads

[[noreturn]] void fail(const std::string& what, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, what + ": " + why);
}

Shape to_5d(const Shape& s) {
  Shape out(s.begin(), s.begin() + 2);
  out.insert(out.end(), 5 - s.size(), 1);
  out.insert(out.end(), s.begin() + 2, s.end());
  return out;
}

}  // namespace

Network::Network(Context& ctx, Graph graph) : ctx_(&ctx), graph_(std::move(graph)) {
  if (graph_.outputs().empty()) fail("network", "the graph has no output");
  // Constants no layer or output reads (e.g. a weight replaced when a batch
  // norm was folded into it) are not uploaded.
  std::vector<bool> used(graph_.constants().size(), false);
  auto mark = [&](ValueId v) {
    const int c = graph_.values()[graph_.values()[v].root].constant;
    if (c >= 0) used[static_cast<std::size_t>(c)] = true;
  };
  for (const Layer& l : graph_.layers())
    for (ValueId v : l.inputs) mark(v);
  for (const auto& [v, name] : graph_.outputs()) mark(v);
  for (std::size_t i = 0; i < graph_.constants().size(); ++i) {
    const HostTensor& c = graph_.constants()[i];
    if (!used[i]) {
      constant_buffers_.emplace_back();
      continue;
    }
    Buffer b = ctx.alloc(std::max<std::size_t>(c.data.size(), 1) * sizeof(float));
    if (!c.data.empty()) b.upload(c.data);
    constant_bytes_ += b.bytes();
    constant_buffers_.push_back(std::move(b));
  }
}

Shape Network::shape_at(ValueId v, std::size_t batch) const {
  Shape s = graph_.shape(v);
  if (graph_.batch_separable() && graph_.values()[v].batched) s[0] = batch;
  return s;
}

MemoryPlan Network::plan(std::size_t batch) const {
  const auto& values = graph_.values();
  const auto& layers = graph_.layers();
  const std::size_t n = values.size(), end = layers.size() + 1;
  // Lifetime of each root activation in steps: inputs are born at step 0, the
  // output of layer i at step i + 1; graph outputs live to the end.
  std::vector<std::size_t> birth(n, 0), death(n, 0);
  std::vector<bool> activation(n, false);
  for (ValueId v = 0; v < n; ++v)
    if (values[v].root == v && values[v].constant < 0) {
      activation[v] = true;
      birth[v] = death[v] = values[v].producer < 0 ? 0 : std::size_t(values[v].producer) + 1;
    }
  for (std::size_t i = 0; i < layers.size(); ++i)
    for (ValueId in : layers[i].inputs) {
      const ValueId r = values[in].root;
      death[r] = std::max(death[r], i + 1);
    }
  for (const auto& [v, name] : graph_.outputs()) death[values[v].root] = end;

  MemoryPlan p;
  p.batch = batch;
  std::vector<std::uint64_t> size(n, 0);
  std::vector<ValueId> order;
  for (ValueId v = 0; v < n; ++v)
    if (activation[v]) {
      const std::uint64_t bytes = checked_numel(shape_at(v, batch)) * sizeof(float);
      size[v] = (bytes + kAlign - 1) / kAlign * kAlign;
      p.activation_bytes += size[v];
      order.push_back(v);
    }
  // Greedy by size (largest first): each block goes to the lowest offset that
  // does not overlap a placed block alive at the same time.
  std::stable_sort(order.begin(), order.end(), [&](ValueId a, ValueId b) { return size[a] > size[b]; });
  std::vector<ValueId> placed;
  for (ValueId v : order) {
    std::vector<std::pair<std::uint64_t, std::uint64_t>> busy;  // [begin, end) in bytes
    for (ValueId u : placed)
      if (birth[u] <= death[v] && birth[v] <= death[u]) busy.emplace_back(p.offset[u], p.offset[u] + size[u]);
    std::sort(busy.begin(), busy.end());
    std::uint64_t at = 0;
    for (const auto& [b, e] : busy) {
      if (b >= at + size[v]) break;
      at = std::max(at, e);
    }
    p.offset[v] = at;
    p.peak_bytes = std::max(p.peak_bytes, at + size[v]);
    placed.push_back(v);
  }
  return p;
}

std::size_t Network::sub_batch(std::size_t batch) const {
  if (!graph_.batch_separable()) return batch;
  const std::uint64_t in_use = ctx_->bytes_in_use() - (arena_.valid() ? arena_.bytes() : 0);
  const std::uint64_t budget = ctx_->memory_budget();
  const std::uint64_t room = std::min<std::uint64_t>(ctx_->device().max_allocation,
                                                     budget > in_use ? budget - in_use : 0);
  const std::uint64_t one = plan(1).peak_bytes;
  if (one > room)
    throw Error(ErrorCode::out_of_memory, "network: one sample needs " + std::to_string(one) +
                                              " bytes of activations, but only " + std::to_string(room) +
                                              " fit the device's max buffer and the memory budget");
  std::size_t s = static_cast<std::size_t>(std::min<std::uint64_t>(batch, room / std::max<std::uint64_t>(one, 1)));
  while (s > 1 && plan(s).peak_bytes > room) --s;
  s = std::max<std::size_t>(s, 1);
  // Even chunks: ceil(batch / chunks) samples each.
  const std::size_t chunks = (batch + s - 1) / s;
  return (batch + chunks - 1) / chunks;
}

Tensor Network::view(ValueId v, std::size_t batch, const MemoryPlan& plan, const Buffer& arena) const {
  const auto& value = graph_.values()[v];
  const auto& root = graph_.values()[value.root];
  if (root.constant >= 0)
    return Tensor(constant_buffers_[static_cast<std::size_t>(root.constant)], DType::f32, value.shape);
  return Tensor(arena, DType::f32, shape_at(v, batch), plan.offset.at(value.root) / sizeof(float));
}

void Network::dispatch(const Layer& l, std::size_t batch, const MemoryPlan& plan, const Buffer& arena) {
  Context& ctx = *ctx_;
  auto in = [&](std::size_t i) { return view(l.inputs[i], batch, plan, arena); };
  const Tensor out = view(l.output, batch, plan, arena);
  switch (l.kind) {
    case LayerKind::conv: {
      ops::Conv3dOptions o = l.conv;
      o.activation = l.activation;
      o.slope = l.slope;
      const Tensor x = in(0), w = in(1);
      ops::conv3d(ctx, x.reshape(to_5d(x.shape())), w.reshape(to_5d(w.shape())), l.inputs.size() > 2 ? in(2) : Tensor{},
                  out.reshape(to_5d(out.shape())), o);
      return;
    }
    case LayerKind::gemm: {
      ops::GemmOptions o;
      o.alpha = l.alpha;
      o.beta = l.beta;
      o.activation = l.activation;
      o.slope = l.slope;
      const Tensor a = in(0), b = in(1);
      const Tensor c = l.inputs.size() > 2 ? in(2) : Tensor{};
      if (b.rank() == 2) {
        // Rows of a (any leading dims) times one matrix; transposes are permuted views.
        const Tensor a2 = l.trans_a ? a.permute({1, 0}) : a.reshape({a.numel() / a.shape().back(), a.shape().back()});
        const Tensor b2 = l.trans_b ? b.permute({1, 0}) : b;
        const Tensor out2 = out.reshape({a2.shape()[0], b2.shape()[1]});
        // c is [N], 2-D with a 2-D output, or the full output shape (checked by the graph).
        const Tensor c2 = c.buffer().valid() && c.rank() > 1 && out.rank() > 2 ? c.reshape(out2.shape()) : c;
        ops::gemm(ctx, a2, b2, c2, out2, o);
        return;
      }
      // Batched: leading dims flattened; a 2-D a is shared by every batch (stride 0).
      const std::size_t m = out.shape()[out.rank() - 2], n = out.shape().back(), k = a.shape().back();
      const std::size_t batches = out.numel() / (m * n);
      const Tensor a3 = a.rank() == 2 ? Tensor(a.buffer(), DType::f32, {batches, m, k}, {0, k, 1}, a.offset())
                                      : a.reshape({batches, m, k});
      const Tensor c3 = c.buffer().valid() && c.rank() > 1 ? c.reshape({batches, m, n}) : c;
      ops::gemm(ctx, a3, b.reshape({batches, k, n}), c3, out.reshape({batches, m, n}), o);
      return;
    }
    case LayerKind::unary:
      ops::unary(ctx, l.unary, in(0), out, l.alpha, l.beta);
      return;
    case LayerKind::binary:
      ops::binary(ctx, l.binary, in(0), in(1), out);
      return;
    case LayerKind::concat: {
      std::size_t at = 0;
      for (std::size_t i = 0; i < l.inputs.size(); ++i) {
        const Tensor x = in(i);
        const std::size_t len = x.shape()[l.axis];
        ops::copy(ctx, x, out.slice(l.axis, at, at + len));
        at += len;
      }
      return;
    }
    case LayerKind::maxpool:
    case LayerKind::avgpool: {
      const Tensor x = in(0);
      const Tensor x5 = x.reshape(to_5d(x.shape())), out5 = out.reshape(to_5d(out.shape()));
      if (l.kind == LayerKind::maxpool)
        ops::maxpool3d(ctx, x5, out5, l.pool);
      else
        ops::avgpool3d(ctx, x5, out5, l.pool);
      return;
    }
    case LayerKind::global_avgpool:
      ops::global_avgpool(ctx, in(0), out);
      return;
    case LayerKind::softmax:
      ops::softmax(ctx, in(0), out, l.axis, l.log);
      return;
  }
  fail("layer `" + l.name + "`", "unknown layer kind");
}

std::vector<HostTensor> Network::run(const std::vector<HostTensor>& inputs) {
  const auto& ids = graph_.inputs();
  if (inputs.size() != ids.size())
    fail("network run", "expects " + std::to_string(ids.size()) + " inputs, got " + std::to_string(inputs.size()));
  const std::size_t declared = graph_.declared_batch();
  std::size_t batch = declared;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const Shape& want = graph_.shape(ids[i]);
    const Shape& got = inputs[i].shape;
    const std::string what = "network input " + std::to_string(i) + " `" + graph_.values()[ids[i]].name + "`";
    const std::ptrdiff_t skip = i == 0 && !want.empty() ? 1 : 0;  // the batch dim may differ
    bool ok = got.size() == want.size() && std::equal(got.begin() + skip, got.end(), want.begin() + skip);
    if (skip && ok) {
      batch = got[0];
      ok = batch >= 1 && (graph_.batch_separable() || batch == declared);
    }
    if (!ok)
      fail(what, "shape " + to_string(got) + " does not match the model's " + to_string(want) +
                     (i == 0 ? (graph_.batch_separable() ? " (any batch >= 1)" : " (this model's batch is fixed)")
                             : ""));
    if (inputs[i].data.size() != checked_numel(got))
      fail(what, "has " + std::to_string(inputs[i].data.size()) + " values for shape " + to_string(got));
  }

  std::vector<HostTensor> outs;
  for (const auto& [v, name] : graph_.outputs()) {
    HostTensor t;
    t.shape = shape_at(v, batch);
    t.data.resize(checked_numel(t.shape));
    outs.push_back(std::move(t));
  }
  const std::size_t step = sub_batch(batch);
  for (std::size_t first = 0; first < batch; first += step) {
    const std::size_t count = std::min(step, batch - first);
    const MemoryPlan p = plan(count);
    if (!arena_.valid() || arena_.bytes() < p.peak_bytes) {
      arena_ = Buffer{};
      ctx_->finish();  // let the old arena go before asking for the new one
      arena_ = ctx_->alloc(std::max<std::uint64_t>(p.peak_bytes, kAlign));
    }
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const Tensor t = view(ids[i], count, p, arena_);
      const bool batched = graph_.batch_separable() && graph_.values()[ids[i]].batched;
      const std::size_t per = t.numel() / (batched ? count : 1);
      const float* src = inputs[i].data.data() + (batched ? first * per : 0);
      arena_.upload(src, t.numel() * sizeof(float), t.offset() * sizeof(float));
    }
    for (const Layer& l : graph_.layers()) dispatch(l, count, p, arena_);
    for (std::size_t o = 0; o < outs.size(); ++o) {
      const ValueId v = graph_.outputs()[o].first;
      const Tensor t = view(v, count, p, arena_);
      const bool batched = graph_.batch_separable() && graph_.values()[v].batched;
      const std::size_t per = t.numel() / (batched ? count : 1);
      t.buffer().download(outs[o].data.data() + (batched ? first * per : 0), t.numel() * sizeof(float),
                          t.offset() * sizeof(float));
    }
  }
  return outs;
}

}  // namespace umwelt::nn
