// Graph passes: each rule finds groups of layers with an equivalent replacement,
// and rewrite() rebuilds the graph through the checked builders with every group
// replaced, so a rewrite can never produce a graph that could not be built by
// hand. Adding a pass: a rule (a function of the graph and a layer index that
// returns a Fusion) and a line calling rewrite() with it.
#include <algorithm>

#include "umwelt/error.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::nn {
namespace {

[[noreturn]] void fail(const std::string& pass, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, "pass `" + pass + "`: " + why);
}

// Checks a group a rule returned for layer `at`; false when a layer of it already
// belongs to a group of this round (it is then tried again on the rebuilt graph).
bool claimable(const Graph& g, const std::string& pass, std::size_t at, const Fusion& f,
               const std::vector<int>& group_of) {
  const auto& layers = g.layers();
  if (f.layers.empty() || f.layers.front() != at || !f.build)
    fail(pass, "a group must start at the layer it was found for (`" + layers[at].name + "`) and have a build step");
  for (std::size_t k = 0; k < f.layers.size(); ++k)
    if (f.layers[k] >= layers.size() || (k > 0 && f.layers[k] <= f.layers[k - 1]))
      fail(pass, "the group found at `" + layers[at].name + "` lists its layers out of order or out of range");
  for (std::size_t l : f.layers)
    if (group_of[l] >= 0) return false;
  // Only the last layer's output may be read outside the group (or be a graph output).
  for (std::size_t k = 0; k + 1 < f.layers.size(); ++k) {
    const ValueId out = layers[f.layers[k]].output;
    std::size_t inside = 0;
    for (std::size_t l : f.layers)
      for (ValueId v : layers[l].inputs) inside += g.values()[v].root == out;
    if (g.readers(out) != inside)
      fail(pass,
           "layer `" + layers[f.layers[k]].name + "` would be replaced, but its output is read outside the group");
  }
  return true;
}

// The graph with each group replaced by what its build step adds.
Graph rebuild(const Graph& g, const std::string& pass, const std::vector<Fusion>& groups,
              const std::vector<int>& group_of) {
  Graph out;
  const auto& values = g.values();
  std::vector<std::optional<ValueId>> mapped(values.size());
  // Constants (and views of them) are added when first read, so ones no layer reads
  // any more (a folded weight) are dropped.
  std::function<ValueId(ValueId)> value = [&](ValueId v) -> ValueId {
    if (v >= values.size()) fail(pass, "value " + std::to_string(v) + " does not exist");
    if (mapped[v]) return *mapped[v];
    const Graph::Value& val = values[v];
    if (val.constant < 0)
      fail(pass,
           "value `" + val.name + "` is read before it is rebuilt (a replacement reads a later or replaced layer)");
    mapped[v] = val.root == v ? out.constant(val.name, g.constant_data(v)) : out.reshape(value(val.source), val.shape);
    return *mapped[v];
  };
  for (ValueId v = 0; v < values.size(); ++v) {
    const Graph::Value& val = values[v];
    if (val.constant >= 0) continue;
    if (val.producer < 0 && val.root == v) {
      mapped[v] = out.input(val.name, val.shape);
    } else if (val.producer < 0) {
      // A view of an activation: gone with its source when that was replaced (and then unread).
      if (mapped[val.source]) mapped[v] = out.reshape(*mapped[val.source], val.shape);
    } else {
      const std::size_t li = static_cast<std::size_t>(val.producer);
      const Layer& layer = g.layers()[li];
      if (group_of[li] < 0) {
        Layer copy = layer;
        for (ValueId& in : copy.inputs) in = value(in);
        mapped[v] = out.add(std::move(copy));
        continue;
      }
      const Fusion& f = groups[static_cast<std::size_t>(group_of[li])];
      if (f.layers.back() != li) continue;  // replaced together with the group's last layer
      ValueId nv;
      try {
        nv = f.build(out, value);
      } catch (const Error& e) {
        const std::string msg = e.what();
        if (msg.rfind("pass `", 0) == 0) throw;
        fail(pass, "replacing `" + layer.name + "`: " + msg);
      }
      if (nv >= out.value_count() || out.shape(nv) != val.shape || out.values()[nv].batched != val.batched)
        fail(pass, "the replacement of `" + layer.name + "` computes " +
                       (nv < out.value_count() ? to_string(out.shape(nv)) : std::string("no value")) + " instead of " +
                       to_string(val.shape) + (val.batched ? " (with the batch)" : ""));
      mapped[v] = nv;
    }
  }
  for (const auto& [v, name] : g.outputs()) out.output(value(v), name);
  return out;
}

// The layer after `after` that reads `v` itself (not through a view), when it is
// v's only reader.
std::optional<std::size_t> only_reader(const Graph& g, ValueId v, std::size_t after) {
  if (g.readers(v) != 1) return {};
  for (std::size_t j = after + 1; j < g.layers().size(); ++j)
    for (ValueId in : g.layers()[j].inputs)
      if (in == v) return j;
  return {};  // read through a view, or a graph output
}

// A per-channel operand of x [N, C, ...]: C on axis 1 once NumPy-aligned, 1 elsewhere.
bool per_channel(const Shape& s, const Shape& x) {
  if (x.size() < 2 || s.size() > x.size()) return false;
  Shape padded(x.size() - s.size(), 1);
  padded.insert(padded.end(), s.begin(), s.end());
  for (std::size_t d = 0; d < padded.size(); ++d)
    if (padded[d] != (d == 1 ? x[1] : 1)) return false;
  return true;
}

std::optional<Fusion> batch_norm_into_conv(const Graph& g, std::size_t at) {
  const Layer& conv = g.layers()[at];
  if (conv.op != "conv" || conv.activation != ops::Activation::none || !g.is_constant(conv.inputs[1]) ||
      (conv.inputs.size() > 2 && !g.is_constant(conv.inputs[2])))
    return {};
  const auto next = only_reader(g, conv.output, at);
  if (!next) return {};
  const Layer& bn = g.layers()[*next];
  const Shape& y = g.shape(conv.output);
  if (bn.op != "batch_norm" || bn.inputs[0] != conv.output || !g.is_constant(bn.inputs[1]) ||
      !g.is_constant(bn.inputs[2]) || !per_channel(g.shape(bn.inputs[1]), y) || !per_channel(g.shape(bn.inputs[2]), y))
    return {};
  return Fusion{{at, *next}, [&g, at, bn_at = *next](Graph& out, const std::function<ValueId(ValueId)>& value) {
                  const Layer& c = g.layers()[at];
                  const Layer& norm = g.layers()[bn_at];
                  const std::vector<float>& scale = g.constant_data(norm.inputs[1]).data;
                  const std::vector<float>& shift = g.constant_data(norm.inputs[2]).data;
                  const std::size_t k_out = scale.size();
                  // w' = w * scale[k], b' = b * scale[k] + shift[k].
                  HostTensor w = g.constant_data(c.inputs[1]);
                  const std::size_t per = w.data.size() / k_out;
                  for (std::size_t i = 0; i < w.data.size(); ++i) w.data[i] *= scale[i / per];
                  HostTensor b{{k_out}, std::vector<float>(k_out, 0.f)};
                  if (c.inputs.size() > 2) b.data = g.constant_data(c.inputs[2]).data;
                  for (std::size_t k = 0; k < k_out; ++k) b.data[k] = b.data[k] * scale[k] + shift[k];
                  Layer folded = c;
                  folded.inputs = {value(c.inputs[0]), out.constant(c.name + ".folded_weight", std::move(w)),
                                   out.constant(c.name + ".folded_bias", std::move(b))};
                  return out.add(std::move(folded));
                }};
}

std::optional<Fusion> bias_into_gemm(const Graph& g, std::size_t at) {
  const Layer& gemm = g.layers()[at];
  // beta scales c: only a gemm that would add the bias as it is.
  if (gemm.op != "gemm" || gemm.inputs.size() != 2 || gemm.activation != ops::Activation::none || gemm.beta != 1.f)
    return {};
  const ValueId m = gemm.output;
  const auto next = only_reader(g, m, at);
  if (!next) return {};
  const Layer& add = g.layers()[*next];
  if (add.op != "binary" || add.binary != ops::BinaryOp::add || add.inputs.size() != 2) return {};
  const ValueId c = add.inputs[0] == m ? add.inputs[1] : add.inputs[0];
  const Shape& ms = g.shape(m);
  if (!g.is_constant(c) || g.shape(c).size() > (ms.size() > 2 ? 1u : 2u) || broadcast_shapes(g.shape(c), ms) != ms)
    return {};
  return Fusion{{at, *next}, [&g, at, c](Graph& out, const std::function<ValueId(ValueId)>& value) {
                  Layer fused = g.layers()[at];
                  for (ValueId& in : fused.inputs) in = value(in);
                  fused.inputs.push_back(value(c));
                  return out.add(std::move(fused));
                }};
}

std::optional<Fusion> activation_into_producer(const Graph& g, std::size_t at) {
  const Layer& p = g.layers()[at];
  if ((p.op != "conv" && p.op != "conv_transpose" && p.op != "gemm") || p.activation != ops::Activation::none)
    return {};
  const auto next = only_reader(g, p.output, at);
  if (!next) return {};
  const Layer& act = g.layers()[*next];
  if (act.op != "unary" || (act.unary != ops::UnaryOp::relu && act.unary != ops::UnaryOp::leaky_relu)) return {};
  return Fusion{{at, *next}, [&g, at, act_at = *next](Graph& out, const std::function<ValueId(ValueId)>& value) {
                  const Layer& a = g.layers()[act_at];
                  Layer fused = g.layers()[at];
                  for (ValueId& in : fused.inputs) in = value(in);
                  const bool leaky = a.unary == ops::UnaryOp::leaky_relu;
                  fused.activation = leaky ? ops::Activation::leaky_relu : ops::Activation::relu;
                  fused.slope = leaky ? a.alpha : 0.f;  // unary leaky_relu's slope is its alpha
                  return out.add(std::move(fused));
                }};
}

}  // namespace

std::size_t rewrite(Graph& graph, const std::string& pass, const Rule& rule) {
  std::size_t total = 0;
  // A rule that keeps matching its own replacement would loop: the bound makes that an error.
  for (std::size_t round = 0; round <= graph.layers().size() + 1; ++round) {
    const std::size_t n = graph.layers().size();
    std::vector<int> group_of(n, -1);
    std::vector<Fusion> groups;
    for (std::size_t i = 0; i < n; ++i) {
      if (group_of[i] >= 0) continue;
      std::optional<Fusion> f = rule(graph, i);
      if (!f || !claimable(graph, pass, i, *f, group_of)) continue;
      for (std::size_t l : f->layers) group_of[l] = static_cast<int>(groups.size());
      groups.push_back(std::move(*f));
    }
    if (groups.empty()) return total;
    Graph rebuilt = rebuild(graph, pass, groups, group_of);
    graph = std::move(rebuilt);
    total += groups.size();
  }
  fail(pass, "still finds groups after as many rounds as the graph has layers");
}

std::size_t fold_batch_norm(Graph& graph) { return rewrite(graph, "fold_batch_norm", batch_norm_into_conv); }
std::size_t fuse_matmul_bias(Graph& graph) { return rewrite(graph, "fuse_matmul_bias", bias_into_gemm); }
std::size_t fuse_activations(Graph& graph) { return rewrite(graph, "fuse_activations", activation_into_producer); }

std::size_t optimize(Graph& graph) {
  // Folds first: a conv or gemm takes an activation only once nothing else will be folded into it.
  return fold_batch_norm(graph) + fuse_matmul_bias(graph) + fuse_activations(graph);
}

}  // namespace umwelt::nn
