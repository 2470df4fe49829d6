// Running a Graph: constants uploaded once, activations placed in one arena by
// a liveness plan, layers dispatched back to back with no host round trip, and
// batches split when the arena would not fit the device or the budget. The
// device and host runs share one execute(); they differ only in how inputs and
// outputs reach the arena (device copies, or uploads and downloads).
#include <algorithm>
#include <limits>

#include "../access.hpp"
#include "../backend.hpp"
#include "op.hpp"
#include "umwelt/error.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::nn {
namespace {

constexpr std::uint64_t kAlign = 256;  // bytes; keeps every activation aligned for vector loads

[[noreturn]] void fail(const std::string& what, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, what + ": " + why);
}

// Whether two contiguous views share an element.
bool overlap(const Tensor& a, const Tensor& b) {
  return umwelt::detail::Access::impl(a.buffer()) == umwelt::detail::Access::impl(b.buffer()) && a.offset() < b.offset() + b.numel() &&
         b.offset() < a.offset() + a.numel();
}

}  // namespace

Network::Network(Context& ctx, Graph graph) : ctx_(&ctx), graph_(std::move(graph)) {
  if (graph_.outputs().empty()) fail("network", "the graph has no output");
  for (const Layer& l : graph_.layers()) ops_.push_back(&detail::find_op(l.op, l.name));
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

bool Network::batched(ValueId v) const { return graph_.batch_separable() && graph_.values()[v].batched; }

Shape Network::shape_at(ValueId v, std::size_t batch) const {
  Shape s = graph_.shape(v);
  if (batched(v)) s[0] = batch;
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
    p.bytes[v] = size[v];
    p.lifetime[v] = {birth[v], death[v]};
    p.peak_bytes = std::max(p.peak_bytes, at + size[v]);
    placed.push_back(v);
  }
  return p;
}

std::size_t Network::sub_batch(std::size_t batch) const {
  if (!graph_.batch_separable()) return batch;
  const std::uint64_t in_use = ctx_->bytes_in_use() - (arena_.valid() ? arena_.bytes() : 0);
  const std::uint64_t budget = ctx_->memory_budget();
  const std::uint64_t room =
      std::min<std::uint64_t>(ctx_->device().max_allocation, budget > in_use ? budget - in_use : 0);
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
  // Every dtype has 4-byte elements, so offsets count words.
  return Tensor(arena, root.dtype, shape_at(v, batch), plan.offset.at(value.root) / sizeof(float));
}

std::size_t Network::check_input_shape(std::size_t i, const Shape& got, const std::string& what) const {
  const ValueId id = graph_.inputs()[i];
  const Shape& want = graph_.shape(id);
  const std::ptrdiff_t skip = i == 0 && !want.empty() ? 1 : 0;  // the batch dim may differ
  bool ok = got.size() == want.size() && std::equal(got.begin() + skip, got.end(), want.begin() + skip);
  std::size_t batch = graph_.declared_batch();
  if (skip && ok) {
    batch = got[0];
    ok = batch >= 1 && (graph_.batch_separable() || batch == graph_.declared_batch());
  }
  if (!ok) {
    // The model's shape as the caller may feed it: a batch it accepts at any size
    // is N (not the declared value, which may have been taken from this very input).
    std::string model = to_string(want);
    if (skip && graph_.batch_separable()) model = "[N" + model.substr(model.find_first_of(",]"));
    fail(what, "shape " + to_string(got) + " does not match the model's " + model +
                   (skip ? (graph_.batch_separable() ? " (any batch N >= 1)"
                                                     : " (this model's batch is fixed at " + std::to_string(want[0]) + ")")
                         : ""));
  }
  return batch;
}

Event Network::execute(std::size_t batch, const Transfer& load, const Transfer& store) {
  const auto& ids = graph_.inputs();
  const auto& layers = graph_.layers();
  Event done;
  const std::size_t step = sub_batch(batch);
  for (std::size_t first = 0; first < batch; first += step) {
    const std::size_t count = std::min(step, batch - first);
    const MemoryPlan p = plan(count);
    if (!arena_.valid() || arena_.bytes() < p.peak_bytes) {
      arena_ = Buffer{};
      ctx_->finish();  // let the old arena go before asking for the new one
      arena_ = ctx_->alloc(std::max<std::uint64_t>(p.peak_bytes, kAlign));
    }
    for (std::size_t i = 0; i < ids.size(); ++i) load(i, first, count, view(ids[i], count, p, arena_));
    for (std::size_t l = 0; l < layers.size(); ++l) {
      std::vector<Tensor> in;
      for (ValueId v : layers[l].inputs) in.push_back(view(v, count, p, arena_));
      done.append(ops_[l]->encode(*ctx_, layers[l], in, view(layers[l].output, count, p, arena_)));
    }
    for (std::size_t o = 0; o < graph_.outputs().size(); ++o)
      store(o, first, count, view(graph_.outputs()[o].first, count, p, arena_));
  }
  return done;
}

std::vector<HostTensor> Network::run(const std::vector<HostTensor>& inputs) {
  const auto& ids = graph_.inputs();
  if (inputs.size() != ids.size())
    fail("network run", "expects " + std::to_string(ids.size()) + " inputs, got " + std::to_string(inputs.size()));
  std::size_t batch = graph_.declared_batch();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::string what = "network input " + std::to_string(i) + " `" + graph_.values()[ids[i]].name + "`";
    if (graph_.dtype(ids[i]) != DType::f32)
      fail(what, "is " + std::string(to_string(graph_.dtype(ids[i]))) +
                     "; host runs take f32 only: run the network on device tensors (Network::run(inputs, outputs))");
    const std::size_t b = check_input_shape(i, inputs[i].shape, what);
    if (i == 0) batch = b;
    if (inputs[i].data.size() != checked_numel(inputs[i].shape))
      fail(what, "has " + std::to_string(inputs[i].data.size()) + " values for shape " + to_string(inputs[i].shape));
  }

  std::vector<HostTensor> outs;
  for (const auto& [v, name] : graph_.outputs()) {
    if (graph_.dtype(v) != DType::f32)
      fail("network output `" + name + "`",
           "is " + std::string(to_string(graph_.dtype(v))) +
               "; host runs return f32 only: run the network on device tensors (Network::run(inputs, outputs))");
    HostTensor t;
    t.shape = shape_at(v, batch);
    t.data.resize(checked_numel(t.shape));
    outs.push_back(std::move(t));
  }
  // Samples [first, first + count) of a batched value, or all of an unbatched one.
  auto block = [&](ValueId v, std::size_t first, const Tensor& t) {
    return batched(v) ? first * (t.numel() / t.shape()[0]) : 0;
  };
  // Transfers are queued with the layers (in order, nothing blocks between
  // sub-batches); the host memory on both sides outlives the call, which waits
  // once at the end for the last download.
  Event transfers;
  auto queue = [&] {
    execute(
        batch,
        [&](std::size_t i, std::size_t first, std::size_t, const Tensor& t) {
          const float* src = inputs[i].data.data() + block(ids[i], first, t);
          transfers.append(t.buffer().upload_async(src, t.numel() * sizeof(float), t.offset() * sizeof(float)));
        },
        [&](std::size_t o, std::size_t first, std::size_t, const Tensor& t) {
          float* dst = outs[o].data.data() + block(graph_.outputs()[o].first, first, t);
          transfers.append(t.buffer().download_async(dst, t.numel() * sizeof(float), t.offset() * sizeof(float)));
        });
  };
  try {
    queue();
  } catch (...) {
    ctx_->finish();  // nothing queued may still write into `outs` once it is gone
    throw;
  }
  transfers.wait();
  return outs;
}

Event Network::run(const std::map<std::string, Tensor>& inputs, std::map<std::string, Tensor>& outputs) {
  const auto& ids = graph_.inputs();
  const auto& outs = graph_.outputs();
  auto input_names = [&] {
    std::string s;
    for (ValueId v : ids) s += (s.empty() ? "`" : ", `") + graph_.values()[v].name + "`";
    return s;
  };
  auto output_names = [&] {
    std::string s;
    for (const auto& o : outs) s += (s.empty() ? "`" : ", `") + o.second + "`";
    return s;
  };
  // A tensor the run can read or write: this context's, of the value's type, contiguous.
  auto check_tensor = [&](const Tensor& t, const std::string& what, DType type) {
    if (!t.buffer().valid()) fail(what, "has no buffer");
    if (umwelt::detail::Access::impl(t.buffer())->owner.get() != &umwelt::detail::Access::impl(*ctx_))
      fail(what, t.describe() + " belongs to another context than the network's");
    if (t.dtype() != type) fail(what, t.describe() + " must be " + std::string(to_string(type)));
    if (!t.is_contiguous()) fail(what, t.describe() + " must be contiguous");
  };
  for (const auto& entry : inputs) {
    const std::string& name = entry.first;  // not a structured binding: clang 14 cannot capture those
    const bool known = std::any_of(ids.begin(), ids.end(), [&](ValueId v) { return graph_.values()[v].name == name; });
    if (!known) fail("network input `" + name + "`", "the model has no such input (its inputs: " + input_names() + ")");
  }
  for (const auto& entry : outputs) {
    const std::string& name = entry.first;
    const bool known = std::any_of(outs.begin(), outs.end(), [&](const auto& o) { return o.second == name; });
    if (!known)
      fail("network output `" + name + "`", "the model has no such output (its outputs: " + output_names() + ")");
  }
  std::vector<Tensor> in(ids.size());
  std::size_t batch = graph_.declared_batch();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::string& name = graph_.values()[ids[i]].name;
    const std::string what = "network input `" + name + "`";
    const auto it = inputs.find(name);
    if (it == inputs.end()) fail(what, "is missing (the model's inputs: " + input_names() + ")");
    check_tensor(it->second, what, graph_.dtype(ids[i]));
    const std::size_t b = check_input_shape(i, it->second.shape(), what);
    if (i == 0) batch = b;
    in[i] = it->second;
  }
  std::vector<Tensor> out(outs.size());
  for (std::size_t o = 0; o < outs.size(); ++o) {
    const std::string what = "network output `" + outs[o].second + "`";
    const Shape want = shape_at(outs[o].first, batch);
    Tensor& t = outputs[outs[o].second];
    if (!t.buffer().valid()) {
      t = ctx_->tensor(graph_.dtype(outs[o].first), want);
    } else {
      check_tensor(t, what, graph_.dtype(outs[o].first));
      if (t.shape() != want) fail(what, t.describe() + " must have the shape " + to_string(want));
    }
    // Sub-batches write outputs while later inputs are still to be read.
    for (std::size_t i = 0; i < in.size(); ++i)
      if (overlap(t, in[i])) fail(what, t.describe() + " overlaps input `" + graph_.values()[ids[i]].name + "`");
    for (std::size_t p = 0; p < o; ++p)
      if (overlap(t, out[p])) fail(what, t.describe() + " overlaps output `" + outs[p].second + "`");
    out[o] = t;
  }
  // Device copies between the caller's tensors (sliced along dim 0) and the arena.
  auto part = [&](const Tensor& t, ValueId v, std::size_t first, std::size_t count) {
    return batched(v) ? t.slice(0, first, first + count) : t;
  };
  Event done;
  done.append(execute(
      batch,
      [&](std::size_t i, std::size_t first, std::size_t count, const Tensor& arena_view) {
        done.append(ops::copy(*ctx_, part(in[i], ids[i], first, count), arena_view));
      },
      [&](std::size_t o, std::size_t first, std::size_t count, const Tensor& arena_view) {
        done.append(ops::copy(*ctx_, arena_view, part(out[o], outs[o].first, first, count)));
      }));
  return done;
}

}  // namespace umwelt::nn
