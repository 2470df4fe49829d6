// ONNX model -> nn::Graph. Each supported op is one row of `rows()` (the support
// table) with the function that builds its layers; every check that can fail
// names the node, the op and the attribute or input.
#include <onnx/onnx_pb.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include "tensor_proto.hpp"
#include "umwelt/error.hpp"
#include "umwelt/onnx/import.hpp"

namespace umwelt::onnx {
namespace {

using ::onnx::AttributeProto;
using ::onnx::NodeProto;
using nn::Layer;
using nn::LayerKind;
using nn::ValueId;

class Importer;
using Builder = std::function<void(Importer&, const NodeProto&)>;

struct Row {
  OpSupport info;
  Builder build;
};
const std::vector<Row>& rows();

class Importer {
 public:
  Importer(std::string what, const ImportOptions& o) : what_(std::move(what)), options_(o) {}

  nn::Graph graph;
  int opset = 0;

  [[noreturn]] void fail(const std::string& why) const { throw Error(ErrorCode::invalid_argument, where() + why); }
  std::string where() const {
    if (!node_) return what_ + ": ";
    return what_ + ": node `" + (node_->name().empty() ? node_->output_size() ? node_->output(0) : "?" : node_->name()) +
           "` (" + node_->op_type() + "): ";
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
  bool is_load_constant(int i) const { return has_input(i) && consts_.count(node_->input(i)); }
  void define(int output, ValueId v) {
    if (node_->output_size() <= output) fail("output " + std::to_string(output) + " is missing");
    env_[node_->output(output)] = v;
  }
  void define_constant(DecodedTensor t) { consts_[node_->output(0)] = std::move(t); }
  // How many nodes and graph outputs read `v`'s ONNX name (for fusing into its producer).
  bool single_use(int input) const {
    auto it = uses_.find(node_->input(input));
    return it != uses_.end() && it->second == 1;
  }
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
  Layer layer(LayerKind k) const {
    Layer l;
    l.kind = k;
    l.name = node_->name().empty() ? node_->output(0) : node_->name();
    return l;
  }

 private:
  std::string what_;
  ImportOptions options_;
  const NodeProto* node_ = nullptr;
  std::map<std::string, ValueId> env_;
  std::map<std::string, DecodedTensor> consts_;
  std::map<std::string, int> uses_;
};

Shape to_shape(const ::onnx::TypeProto& type, const std::string& name, std::size_t batch, const Importer& im) {
  if (!type.has_tensor_type()) im.fail("graph value `" + name + "` is not a tensor");
  const auto& t = type.tensor_type();
  if (t.elem_type() != ::onnx::TensorProto_DataType_FLOAT)
    im.fail("graph value `" + name + "` has dtype " + dtype_name(t.elem_type()) + "; only FLOAT is supported");
  if (!t.has_shape()) im.fail("graph value `" + name + "` has no shape");
  Shape s;
  for (int d = 0; d < t.shape().dim_size(); ++d) {
    const auto& dim = t.shape().dim(d);
    if (dim.has_dim_value()) {
      if (dim.dim_value() <= 0 || std::uint64_t(dim.dim_value()) > kMaxElements)
        im.fail("graph value `" + name + "` has dimension " + std::to_string(dim.dim_value()));
      s.push_back(static_cast<std::size_t>(dim.dim_value()));
    } else if (d == 0) {
      s.push_back(batch);  // a named batch dimension
    } else {
      im.fail("graph value `" + name + "` has a symbolic dimension " + std::to_string(d) + "; only dim 0 may be");
    }
  }
  checked_numel(s);
  return s;
}

void Importer::run(const ::onnx::ModelProto& model) {
  for (const auto& op : model.opset_import())
    if (op.domain().empty() || op.domain() == "ai.onnx") opset = static_cast<int>(op.version());
  if (opset == 0) fail("the model imports no opset of the default ONNX domain");
  // Each op's row says from which opset its semantics are implemented (6 for most;
  // earlier for ops unchanged since opset 1).
  if (opset < 1 || opset > kMaxOpset)
    fail("opset " + std::to_string(opset) + " is outside the supported 1-" + std::to_string(kMaxOpset));
  const auto& g = model.graph();
  for (const auto& t : g.initializer()) consts_[t.name()] = decode(t, what_ + ": initializer `" + t.name() + "`");
  for (const auto& n : g.node())
    for (const auto& name : n.input()) ++uses_[name];
  for (const auto& o : g.output()) ++uses_[o.name()];
  for (const auto& i : g.input()) {
    if (consts_.count(i.name())) continue;  // an initializer listed as input (IR < 4)
    env_[i.name()] = graph.input(i.name(), to_shape(i.type(), i.name(), options_.batch, *this));
  }
  for (const auto& n : g.node()) {
    node_ = &n;
    if (!n.domain().empty() && n.domain() != "ai.onnx") fail("domain `" + n.domain() + "` is not supported");
    const Row* row = nullptr;
    for (const Row& r : rows())
      if (r.info.op == n.op_type()) row = &r;
    if (!row) fail("op `" + n.op_type() + "` is not supported (docs/ONNX.md lists what is)");
    if (opset < row->info.first_opset || opset > row->info.last_opset)
      fail("op `" + n.op_type() + "` is supported in opsets " + std::to_string(row->info.first_opset) + "-" +
           std::to_string(row->info.last_opset) + ", the model uses " + std::to_string(opset));
    for (const auto& a : n.attribute())
      if (std::find(row->info.attributes.begin(), row->info.attributes.end(), a.name()) == row->info.attributes.end())
        fail("attribute `" + a.name() + "` is not supported");
    if (n.output_size() < 1 || n.output(0).empty()) fail("has no output");
    try {
      row->build(*this, n);
    } catch (const Error& e) {
      // Errors from the graph builder (shapes) get the node's name in front.
      const std::string msg = e.what();
      if (msg.rfind(what_, 0) == 0) throw;
      throw Error(e.code(), where() + msg);
    }
  }
  node_ = nullptr;
  for (const auto& o : g.output()) {
    ValueId v;
    if (auto it = env_.find(o.name()); it != env_.end()) {
      v = it->second;
    } else if (auto c = consts_.find(o.name()); c != consts_.end() && c->second.dtype == ::onnx::TensorProto_DataType_FLOAT) {
      v = graph.constant(o.name(), {c->second.shape, c->second.f32});
    } else {
      fail("graph output `" + o.name() + "` is not produced as a FLOAT tensor by any node");
    }
    // A declared static shape must agree with the inferred one.
    if (o.type().has_tensor_type() && o.type().tensor_type().has_shape()) {
      const auto& ds = o.type().tensor_type().shape();
      bool known = true;
      Shape declared;
      for (const auto& d : ds.dim()) {
        known = known && d.has_dim_value();
        declared.push_back(d.has_dim_value() ? static_cast<std::size_t>(std::max<std::int64_t>(d.dim_value(), 0)) : 0);
      }
      if (known && declared != graph.shape(v))
        fail("graph output `" + o.name() + "` is declared " + to_string(declared) + " but computes " +
             to_string(graph.shape(v)));
    }
    graph.output(v, o.name());
  }
}

// ---- the builders ---------------------------------------------------------

// Spatial attributes (kernel_shape, strides, pads, dilations) into the 3-D
// (d, h, w) arrays of the kernels; missing leading axes are 1 / 0.
struct Spatial {
  std::array<std::uint32_t, 3> kernel{1, 1, 1}, stride{1, 1, 1}, pad_begin{0, 0, 0}, pad_end{0, 0, 0},
      dilation{1, 1, 1};
};

Spatial spatial_attrs(Importer& im, std::size_t dims, const Shape& in_shape, const std::vector<std::size_t>& kernel) {
  Spatial s;
  const std::size_t lead = 3 - dims;
  auto fill = [&](const char* name, std::array<std::uint32_t, 3>& out, std::size_t count, std::size_t first,
                  std::int64_t lo) {
    const auto v = im.attr_ints(name);
    if (v.empty()) return;
    if (v.size() != count) im.fail("attribute `" + std::string(name) + "` has " + std::to_string(v.size()) +
                                   " values, expected " + std::to_string(count));
    for (std::size_t i = 0; i < dims; ++i) {
      const std::int64_t x = v[first + i];
      if (x < lo || x > 255)
        im.fail("attribute `" + std::string(name) + "` value " + std::to_string(x) + " is outside " +
                std::to_string(lo) + "..255");
      out[lead + i] = static_cast<std::uint32_t>(x);
    }
  };
  for (std::size_t i = 0; i < dims; ++i) {
    if (kernel[i] < 1 || kernel[i] > 255) im.fail("kernel size " + std::to_string(kernel[i]) + " is outside 1..255");
    s.kernel[lead + i] = static_cast<std::uint32_t>(kernel[i]);
  }
  fill("strides", s.stride, dims, 0, 1);
  fill("dilations", s.dilation, dims, 0, 1);
  fill("pads", s.pad_begin, 2 * dims, 0, 0);
  fill("pads", s.pad_end, 2 * dims, dims, 0);
  const std::string auto_pad = im.attr_string("auto_pad", "NOTSET");
  if (auto_pad == "VALID") {
    s.pad_begin = s.pad_end = {0, 0, 0};
  } else if (auto_pad == "SAME_UPPER" || auto_pad == "SAME_LOWER") {
    for (std::size_t i = 0; i < dims; ++i) {
      const std::size_t a = lead + i, n = in_shape[2 + i];
      const std::int64_t out = (std::int64_t(n) + s.stride[a] - 1) / s.stride[a];
      const std::int64_t span = std::int64_t(s.dilation[a]) * (s.kernel[a] - 1) + 1;
      const std::int64_t total = std::max<std::int64_t>((out - 1) * s.stride[a] + span - std::int64_t(n), 0);
      if (total > 510) im.fail("attribute `auto_pad` needs padding beyond 255");
      const auto small = static_cast<std::uint32_t>(total / 2), large = static_cast<std::uint32_t>(total - total / 2);
      s.pad_begin[a] = auto_pad == "SAME_UPPER" ? small : large;
      s.pad_end[a] = auto_pad == "SAME_UPPER" ? large : small;
    }
  } else if (auto_pad != "NOTSET") {
    im.fail("attribute `auto_pad` = `" + auto_pad + "` is not supported");
  }
  return s;
}

void build_conv(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0), w = im.in(1);
  const Shape xs = im.graph.shape(x), ws = im.graph.shape(w);
  if (xs.size() < 3 || xs.size() > 5 || ws.size() != xs.size())
    im.fail("input " + to_string(xs) + " / weight " + to_string(ws) + ": only 1-3 spatial dims are supported");
  const std::size_t dims = xs.size() - 2;
  const auto ks = im.attr_ints("kernel_shape");
  if (!ks.empty() && !std::equal(ks.begin(), ks.end(), ws.begin() + 2, ws.end(),
                                 [](std::int64_t a, std::size_t b) { return a == std::int64_t(b); }))
    im.fail("attribute `kernel_shape` does not match the weight " + to_string(ws));
  const std::int64_t group = im.attr_int("group", 1);
  if (group < 1 || ws[0] % std::uint64_t(group) || xs[1] != ws[1] * std::uint64_t(group))
    im.fail("attribute `group` = " + std::to_string(group) + " does not fit input " + to_string(xs) + " and weight " +
            to_string(ws));
  Spatial s = spatial_attrs(im, dims, xs, {ws.begin() + 2, ws.end()});
  Layer l = im.layer(LayerKind::conv);
  l.inputs = {x, w};
  if (im.has_input(2)) l.inputs.push_back(im.in(2));
  l.conv.stride = s.stride;
  l.conv.padding = s.pad_begin;
  l.conv.padding_end = s.pad_end;
  l.conv.dilation = s.dilation;
  l.conv.groups = static_cast<std::uint32_t>(group);
  im.define(0, im.graph.add(l));
}

// MaxPool / AveragePool on the 3-D kernels (1-3 spatial dims).
void build_pool(Importer& im, const NodeProto& n) {
  const bool max = n.op_type() == "MaxPool";
  im.no_extra_outputs(1);  // MaxPool's Indices output is not supported
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  if (xs.size() < 3 || xs.size() > 5) im.fail("input " + to_string(xs) + ": only 1-3 spatial dims are supported");
  const std::size_t dims = xs.size() - 2;
  const auto ks = im.attr_ints("kernel_shape");
  if (ks.size() != dims) im.fail("attribute `kernel_shape` must have " + std::to_string(dims) + " values");
  std::vector<std::size_t> kernel;
  for (auto k : ks) {
    if (k < 1 || k > 255) im.fail("attribute `kernel_shape` value " + std::to_string(k) + " is outside 1..255");
    kernel.push_back(static_cast<std::size_t>(k));
  }
  if (im.attr_int("storage_order", 0) != 0) im.fail("attribute `storage_order` = 1 is not supported");
  const Spatial s = spatial_attrs(im, dims, xs, kernel);
  Layer l = im.layer(max ? LayerKind::maxpool : LayerKind::avgpool);
  l.inputs = {x};
  l.pool.kernel = s.kernel;
  l.pool.stride = s.stride;
  l.pool.padding = s.pad_begin;
  l.pool.padding_end = s.pad_end;
  l.pool.dilation = s.dilation;
  l.pool.ceil_mode = im.attr_int("ceil_mode", 0) != 0;
  l.pool.count_include_pad = im.attr_int("count_include_pad", 0) != 0;
  im.define(0, im.graph.add(l));
}

void build_global_avgpool(Importer& im, const NodeProto&) {
  Layer l = im.layer(LayerKind::global_avgpool);
  l.inputs = {im.in(0)};
  im.define(0, im.graph.add(l));
}

// PRelu: slope broadcast to x (opset 7+: unidirectional NumPy broadcasting).
void build_prelu(Importer& im, const NodeProto&) {
  Layer l = im.layer(LayerKind::binary);
  l.binary = ops::BinaryOp::prelu;
  l.inputs = {im.in(0), im.in(1)};
  const Shape xs = im.graph.shape(l.inputs[0]), ss = im.graph.shape(l.inputs[1]);
  // Before opset 7 a 1-D slope of size C is per channel (how old PyTorch exports use it).
  if (im.opset < 7 && ss.size() == 1 && xs.size() > 2 && ss[0] == xs[1] && ss[0] != xs.back()) {
    Shape per_channel(xs.size() - 1, 1);
    per_channel[0] = ss[0];
    l.inputs[1] = im.graph.reshape(l.inputs[1], per_channel);
  }
  if (broadcast_shapes(im.graph.shape(l.inputs[0]), im.graph.shape(l.inputs[1])) != im.graph.shape(l.inputs[0]))
    im.fail("slope " + to_string(im.graph.shape(l.inputs[1])) + " does not broadcast to the input " +
            to_string(im.graph.shape(l.inputs[0])));
  im.define(0, im.graph.add(l));
}

// Softmax / LogSoftmax. Before opset 13 the input is coerced to 2-D at `axis`
// (default 1) and normalised over the flattened trailing dims; from 13 over one
// axis (default -1).
void build_softmax(Importer& im, const NodeProto& n) {
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  if (xs.empty()) im.fail("input must have rank >= 1");
  Layer l = im.layer(LayerKind::softmax);
  l.log = n.op_type() == "LogSoftmax";
  if (im.opset >= 13) {
    l.axis = im.axis(im.attr_int("axis", -1), xs.size(), "axis", true);
    l.inputs = {x};
    im.define(0, im.graph.add(l));
    return;
  }
  const std::int64_t a = im.attr_int("axis", 1);
  if (a < -std::int64_t(xs.size()) || a > std::int64_t(xs.size()))
    im.fail("attribute `axis` = " + std::to_string(a) + " is out of range for rank " + std::to_string(xs.size()));
  const std::size_t at = static_cast<std::size_t>(a < 0 ? a + std::int64_t(xs.size()) : a);
  std::size_t outer = 1, inner = 1;
  for (std::size_t i = 0; i < xs.size(); ++i) (i < at ? outer : inner) *= xs[i];
  const Shape original = xs;
  l.inputs = {im.graph.reshape(x, {outer, inner})};
  l.axis = 1;
  im.define(0, im.graph.reshape(im.graph.add(l), original));
}

// Squeeze / Unsqueeze: views. Axes come from the attribute before opset 13, from a
// constant input after.
void build_squeeze(Importer& im, const NodeProto& n) {
  const bool un = n.op_type() == "Unsqueeze";
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  const std::vector<std::int64_t> axes = im.opset >= 13 ? (im.has_input(1) ? im.int_constant(1) : std::vector<std::int64_t>{})
                                                        : im.attr_ints("axes");
  if (un && axes.empty()) im.fail("needs axes");
  const std::size_t rank = un ? xs.size() + axes.size() : xs.size();
  std::vector<bool> marked(rank, false);
  for (std::int64_t a : axes) {
    const std::size_t at = im.axis(a, rank, "axes", true);
    if (marked[at]) im.fail("axes repeats " + std::to_string(a));
    marked[at] = true;
  }
  Shape out;
  if (un) {
    for (std::size_t d = 0, from = 0; d < rank; ++d) out.push_back(marked[d] ? 1 : xs[from++]);
  } else {
    for (std::size_t d = 0; d < xs.size(); ++d) {
      if (marked[d] && xs[d] != 1) im.fail("axis " + std::to_string(d) + " has size " + std::to_string(xs[d]) + ", not 1");
      if (!(axes.empty() ? xs[d] == 1 : marked[d])) out.push_back(xs[d]);
    }
  }
  im.define(0, im.graph.reshape(x, out));
}

// Transpose: folded on the host for a constant (e.g. a weight), else a strided copy.
void build_transpose(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  Layer l = im.layer(LayerKind::transpose);
  l.inputs = {x};
  const auto perm = im.attr_ints("perm");
  for (std::size_t i = 0; i < xs.size(); ++i) l.perm.push_back(xs.size() - 1 - i);  // default: reverse
  if (im.attr("perm")) {
    if (perm.size() != xs.size()) im.fail("attribute `perm` must have " + std::to_string(xs.size()) + " values");
    for (std::size_t i = 0; i < perm.size(); ++i) {
      if (perm[i] < 0 || perm[i] >= std::int64_t(xs.size())) im.fail("attribute `perm` value out of range");
      l.perm[i] = static_cast<std::size_t>(perm[i]);
    }
    std::vector<std::size_t> sorted = l.perm;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 0; i < sorted.size(); ++i)
      if (sorted[i] != i) im.fail("attribute `perm` is not a permutation");
  }
  if (!im.graph.is_constant(x)) {
    im.define(0, im.graph.add(l));
    return;
  }
  Shape out;
  for (std::size_t d : l.perm) out.push_back(xs[d]);
  const std::vector<float> src = im.graph.constant_data(x).data;
  std::vector<float> dst(src.size());
  // Walk the output in order; strides of the input dims gathered through perm.
  std::vector<std::size_t> in_stride(xs.size(), 1), idx(out.size(), 0);
  for (std::size_t d = xs.size(); d-- > 1;) in_stride[d - 1] = in_stride[d] * xs[d];
  for (std::size_t i = 0; i < dst.size(); ++i) {
    std::size_t at = 0;
    for (std::size_t d = 0; d < out.size(); ++d) at += idx[d] * in_stride[l.perm[d]];
    dst[i] = src[at];
    for (std::size_t d = out.size(); d-- > 0;)
      if (++idx[d] < out[d]) break; else idx[d] = 0;
  }
  im.define(0, im.graph.constant(l.name + ".transposed", {out, std::move(dst)}));
}

// Relu / LeakyRelu: fused into the conv or gemm that feeds them when nothing else reads it.
void build_activation(Importer& im, const NodeProto& n) {
  const ValueId x = im.in(0);
  const bool leaky = n.op_type() == "LeakyRelu";
  const float slope = leaky ? im.attr_float("alpha", 0.01f) : 0.f;
  nn::Layer* p = im.graph.producer(x);
  if (p && (p->kind == LayerKind::conv || p->kind == LayerKind::gemm) && p->activation == ops::Activation::none &&
      im.single_use(0)) {
    p->activation = leaky ? ops::Activation::leaky_relu : ops::Activation::relu;
    p->slope = slope;
    im.define(0, x);
    return;
  }
  Layer l = im.layer(LayerKind::unary);
  l.inputs = {x};
  l.unary = leaky ? ops::UnaryOp::leaky_relu : ops::UnaryOp::relu;
  l.alpha = leaky ? slope : 1.f;
  im.define(0, im.graph.add(l));
}

void build_gemm(Importer& im, const NodeProto&) {
  Layer l = im.layer(LayerKind::gemm);
  l.inputs = {im.in(0), im.in(1)};
  if (im.rank(l.inputs[0]) != 2 || im.rank(l.inputs[1]) != 2) im.fail("inputs A and B must be 2-D");
  l.alpha = im.attr_float("alpha", 1.f);
  l.beta = im.attr_float("beta", 1.f);
  l.trans_a = im.attr_int("transA", 0) != 0;
  l.trans_b = im.attr_int("transB", 0) != 0;
  if (im.has_input(2)) {
    const ValueId c = im.in(2);
    const Shape out = {im.graph.shape(l.inputs[0])[l.trans_a ? 1 : 0], im.graph.shape(l.inputs[1])[l.trans_b ? 0 : 1]};
    // Opset 6: without `broadcast`, C must have the output's shape.
    if (im.opset < 7 && im.attr_int("broadcast", 0) == 0 && im.graph.shape(c) != out)
      im.fail("input C " + to_string(im.graph.shape(c)) + " must be " + to_string(out) + " when `broadcast` is 0");
    l.inputs.push_back(c);
  } else if (im.opset < 11) {
    im.fail("input C is required before opset 11");
  }
  im.define(0, im.graph.add(l));
}

void build_matmul(Importer& im, const NodeProto&) {
  Layer l = im.layer(LayerKind::gemm);
  l.inputs = {im.in(0), im.in(1)};
  if (im.rank(l.inputs[0]) < 2 || im.rank(l.inputs[1]) < 2)
    im.fail("1-D operands are not supported (A and B must be at least 2-D)");
  im.define(0, im.graph.add(l));
}

void build_binary(Importer& im, const NodeProto& n) {
  ValueId a = im.in(0), b = im.in(1);
  if (im.opset < 7) {
    // Legacy broadcasting: with broadcast=1, B aligns with A at `axis` (default: trailing).
    if (im.attr_int("broadcast", 0) != 0) {
      const std::size_t ra = im.rank(a), rb = im.rank(b);
      if (rb > ra) im.fail("input B has a higher rank than A under `broadcast`");
      const auto* ax = im.attr("axis");
      if (ax) {
        const std::size_t at = im.axis(im.attr_int("axis", 0), ra, "axis", true);
        if (at + rb > ra) im.fail("attribute `axis` places B past the end of A");
        Shape s = im.graph.shape(b);
        s.insert(s.end(), ra - at - rb, 1);
        b = im.graph.reshape(b, s);
      }
    } else if (im.graph.shape(a) != im.graph.shape(b)) {
      im.fail("inputs differ in shape and `broadcast` is 0");
    }
  }
  // MatMul followed by Add of a constant bias: the gemm's C.
  if (n.op_type() == "Add") {
    for (int side = 0; side < 2; ++side) {
      const ValueId m = side ? b : a, c = side ? a : b;
      nn::Layer* p = im.graph.producer(m);
      if (p && p->kind == LayerKind::gemm && p->inputs.size() == 2 && p->activation == ops::Activation::none &&
          im.single_use(side) && im.graph.is_constant(c) && im.rank(c) <= (im.rank(m) > 2 ? 1u : 2u) &&
          broadcast_shapes(im.graph.shape(c), im.graph.shape(m)) == im.graph.shape(m)) {
        p->inputs.push_back(c);
        im.define(0, m);
        return;
      }
    }
  }
  Layer l = im.layer(LayerKind::binary);
  l.binary = n.op_type() == "Add" ? ops::BinaryOp::add : ops::BinaryOp::mul;
  l.inputs = {a, b};
  im.define(0, im.graph.add(l));
}

void build_flatten(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0);
  const Shape s = im.graph.shape(x);
  const std::int64_t a = im.attr_int("axis", 1);
  const bool neg_ok = im.opset >= 11;
  if ((a < 0 && !neg_ok) || a < -std::int64_t(s.size()) || a > std::int64_t(s.size()))
    im.fail("attribute `axis` = " + std::to_string(a) + " is out of range for rank " + std::to_string(s.size()));
  const std::size_t at = static_cast<std::size_t>(a < 0 ? a + std::int64_t(s.size()) : a);
  std::size_t outer = 1, inner = 1;
  for (std::size_t i = 0; i < s.size(); ++i) (i < at ? outer : inner) *= s[i];
  im.define(0, im.graph.reshape(x, {outer, inner}));
}

void build_reshape(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0);
  const Shape s = im.graph.shape(x);
  const auto want = im.int_constant(1);
  const bool allowzero = im.attr_int("allowzero", 0) != 0;
  Shape out;
  int infer = -1;
  std::size_t known = 1;
  for (std::size_t i = 0; i < want.size(); ++i) {
    std::int64_t d = want[i];
    if (d == 0 && !allowzero) {
      if (i >= s.size()) im.fail("shape value 0 at position " + std::to_string(i) + " has no input dim to copy");
      d = std::int64_t(s[i]);
    }
    if (d == -1) {
      if (infer >= 0) im.fail("shape has more than one -1");
      infer = static_cast<int>(i);
      out.push_back(1);
      continue;
    }
    if (d <= 0 || std::uint64_t(d) > kMaxElements) im.fail("shape value " + std::to_string(d) + " is not supported");
    out.push_back(static_cast<std::size_t>(d));
    known = static_cast<std::size_t>(checked_numel(out));
  }
  const std::size_t total = checked_numel(s);
  if (infer >= 0) {
    if (known == 0 || total % known) im.fail("shape " + to_string(out) + " cannot hold " + std::to_string(total) + " elements");
    out[static_cast<std::size_t>(infer)] = total / known;
  }
  im.define(0, im.graph.reshape(x, out));
}

void build_identity(Importer& im, const NodeProto& n) {
  if (n.op_type() == "Dropout") {
    im.no_extra_outputs(1);
    if (im.attr_int("is_test", 1) == 0 && im.opset < 7) im.fail("attribute `is_test` = 0 (training) is not supported");
    if (im.has_input(2)) {
      const auto t = im.int_constant(2);
      if (t.size() != 1 || t[0] != 0) im.fail("input `training_mode` must be a constant false");
    }
  }
  im.define(0, im.in(0));
}

void build_batchnorm(Importer& im, const NodeProto&) {
  im.no_extra_outputs(1);
  if (im.attr_int("is_test", 1) == 0 && im.opset < 7) im.fail("attribute `is_test` = 0 (training) is not supported");
  if (im.attr_int("spatial", 1) != 1) im.fail("attribute `spatial` = 0 is not supported");
  if (im.attr_int("training_mode", 0) != 0) im.fail("attribute `training_mode` = 1 is not supported");
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  if (xs.size() < 2) im.fail("input must be [N, C, ...]");
  const std::size_t c = xs[1];
  const char* names[] = {"scale", "B", "mean", "var"};
  bool all_constant = true;
  for (int i = 1; i <= 4; ++i) {
    const ValueId v = im.in(i);
    all_constant = all_constant && im.graph.is_constant(v);
    if (im.graph.shape(v) != Shape{c})
      im.fail(std::string("input `") + names[i - 1] + "` " + to_string(im.graph.shape(v)) + " must be [" +
              std::to_string(c) + "]");
  }
  const float eps = im.attr_float("epsilon", 1e-5f);
  Shape cs(xs.size() - 1, 1);  // [C, 1, ...]: a per-channel operand broadcast over N and space
  cs[0] = c;
  if (!all_constant) {
    // Statistics known only at run time: y = (x - mean) * (scale / sqrt(var + eps)) + B.
    auto unary = [&](ops::UnaryOp op, ValueId v, float alpha, float beta) {
      Layer l = im.layer(LayerKind::unary);
      l.unary = op;
      l.alpha = alpha;
      l.beta = beta;
      l.inputs = {v};
      return im.graph.add(l);
    };
    auto binary = [&](ops::BinaryOp op, ValueId a, ValueId b) {
      Layer l = im.layer(LayerKind::binary);
      l.binary = op;
      l.inputs = {a, b};
      return im.graph.add(l);
    };
    const ValueId inv_std = unary(ops::UnaryOp::rsqrt, unary(ops::UnaryOp::scale_shift, im.in(4), 1.f, eps), 1.f, 0.f);
    const ValueId gain = im.graph.reshape(binary(ops::BinaryOp::mul, im.in(1), inv_std), cs);
    const ValueId centred = binary(ops::BinaryOp::sub, x, im.graph.reshape(im.in(3), cs));
    im.define(0, binary(ops::BinaryOp::add, binary(ops::BinaryOp::mul, centred, gain), im.graph.reshape(im.in(2), cs)));
    return;
  }
  std::vector<std::vector<float>> p;  // copies: adding constants may move the graph's storage
  for (int i = 1; i <= 4; ++i) p.push_back(im.graph.constant_data(im.in(i)).data);
  // y = x * scale + shift, per channel.
  std::vector<float> scale(c), shift(c);
  for (std::size_t k = 0; k < c; ++k) {
    scale[k] = p[0][k] / std::sqrt(p[3][k] + eps);
    shift[k] = p[1][k] - p[2][k] * scale[k];
  }
  nn::Layer* conv = im.graph.producer(x);
  if (conv && conv->kind == LayerKind::conv && conv->activation == ops::Activation::none && im.single_use(0) &&
      im.graph.is_constant(conv->inputs[1]) && (conv->inputs.size() < 3 || im.graph.is_constant(conv->inputs[2]))) {
    // Folded into the conv: w' = w * scale[k], b' = b * scale[k] + shift[k].
    nn::HostTensor w = im.graph.constant_data(conv->inputs[1]);
    const std::size_t per = w.data.size() / c;
    for (std::size_t i = 0; i < w.data.size(); ++i) w.data[i] *= scale[i / per];
    nn::HostTensor b{{c}, std::vector<float>(c, 0.f)};
    if (conv->inputs.size() > 2) b.data = im.graph.constant_data(conv->inputs[2]).data;
    for (std::size_t k = 0; k < c; ++k) b.data[k] = b.data[k] * scale[k] + shift[k];
    const std::string base = conv->name;
    const ValueId wv = im.graph.constant(base + ".folded_weight", std::move(w));
    const ValueId bv = im.graph.constant(base + ".folded_bias", std::move(b));
    conv->inputs = {conv->inputs[0], wv, bv};
    im.define(0, x);
    return;
  }
  const ValueId sv = im.graph.constant(im.layer(LayerKind::binary).name + ".scale", {cs, scale});
  const ValueId tv = im.graph.constant(im.layer(LayerKind::binary).name + ".shift", {cs, shift});
  Layer mul = im.layer(LayerKind::binary);
  mul.binary = ops::BinaryOp::mul;
  mul.inputs = {x, sv};
  Layer add = im.layer(LayerKind::binary);
  add.binary = ops::BinaryOp::add;
  add.inputs = {im.graph.add(mul), tv};
  im.define(0, im.graph.add(add));
}

void build_concat(Importer& im, const NodeProto& n) {
  Layer l = im.layer(LayerKind::concat);
  for (int i = 0; i < n.input_size(); ++i) l.inputs.push_back(im.in(i));
  if (l.inputs.empty()) im.fail("has no inputs");
  if (!im.attr("axis") && im.opset >= 4) im.fail("attribute `axis` is required");
  l.axis = im.axis(im.attr_int("axis", 1), im.rank(l.inputs[0]), "axis", im.opset >= 11);
  im.define(0, im.graph.add(l));
}

void build_constant(Importer& im, const NodeProto& n) {
  DecodedTensor t;
  if (const AttributeProto* a = im.attr("value")) {
    if (a->type() != AttributeProto::TENSOR) im.fail("attribute `value` must be a tensor");
    t = decode(a->t(), im.where() + "attribute `value`");
  } else if (im.attr("value_float")) {
    t.dtype = ::onnx::TensorProto_DataType_FLOAT;
    t.f32 = {im.attr_float("value_float", 0.f)};
  } else if (const AttributeProto* fs = im.attr("value_floats")) {
    t.dtype = ::onnx::TensorProto_DataType_FLOAT;
    t.f32.assign(fs->floats().begin(), fs->floats().end());
    t.shape = {t.f32.size()};
  } else if (im.attr("value_int")) {
    t.dtype = ::onnx::TensorProto_DataType_INT64;
    t.i64 = {im.attr_int("value_int", 0)};
  } else if (im.attr("value_ints")) {
    t.dtype = ::onnx::TensorProto_DataType_INT64;
    t.i64 = im.attr_ints("value_ints");
    t.shape = {t.i64.size()};
  } else {
    im.fail("needs one of the attributes value, value_float(s), value_int(s)");
  }
  (void)n;
  im.define_constant(std::move(t));
}

const std::vector<Row>& rows() {
  static const std::vector<Row> table = {
      {{"Conv", 6, 17, {"auto_pad", "dilations", "group", "kernel_shape", "pads", "strides"},
        "1-3 spatial dims; groups; pads, auto_pad (NOTSET, VALID, SAME_UPPER, SAME_LOWER)"},
       build_conv},
      {{"MaxPool", 6, 17, {"auto_pad", "ceil_mode", "dilations", "kernel_shape", "pads", "storage_order", "strides"},
        "1-3 spatial dims; no Indices output; storage_order 0"},
       build_pool},
      {{"AveragePool", 6, 17, {"auto_pad", "ceil_mode", "count_include_pad", "kernel_shape", "pads", "strides"},
        "1-3 spatial dims"},
       build_pool},
      {{"GlobalAveragePool", 1, 17, {}, "[N, C, spatial...] -> [N, C, 1...]"}, build_global_avgpool},
      {{"PRelu", 6, 17, {}, "slope broadcasts to the input (NumPy rules; opset 6: a [C] slope is per channel)"},
       build_prelu},
      {{"Softmax", 6, 17, {"axis"}, "opset < 13: over the dims from `axis` (coerced to 2-D); 13+: over `axis`"},
       build_softmax},
      {{"LogSoftmax", 6, 17, {"axis"}, "as Softmax"}, build_softmax},
      {{"Relu", 6, 17, {}, "fused into a preceding Conv/Gemm when it is the only reader"}, build_activation},
      {{"LeakyRelu", 6, 17, {"alpha"}, "fused into a preceding Conv/Gemm when it is the only reader"},
       build_activation},
      {{"Gemm", 6, 17, {"alpha", "beta", "transA", "transB", "broadcast"},
        "A, B 2-D; C broadcasts to the output (opset 6: `broadcast`)"},
       build_gemm},
      {{"MatMul", 1, 17, {}, "A [..., M, K] @ B [K, N], or batched with equal leading dims (or a 2-D A); a following Add of a constant becomes its bias"},
       build_matmul},
      {{"Add", 6, 17, {"broadcast", "axis"}, "NumPy broadcasting; opset 6 legacy `broadcast`/`axis`"}, build_binary},
      {{"Mul", 6, 17, {"broadcast", "axis"}, "NumPy broadcasting; opset 6 legacy `broadcast`/`axis`"}, build_binary},
      {{"Flatten", 1, 17, {"axis"}, "a view, no copy"}, build_flatten},
      {{"Reshape", 6, 17, {"allowzero"}, "shape must be a constant; 0 copies a dim, -1 is inferred; a view"},
       build_reshape},
      {{"Identity", 1, 17, {}, "a view"}, build_identity},
      {{"Dropout", 6, 17, {"is_test", "ratio", "seed"}, "inference: identity; no mask output; training_mode false"},
       build_identity},
      {{"BatchNormalization", 6, 17, {"epsilon", "momentum", "is_test", "spatial", "training_mode"},
        "constant statistics: folded into a preceding Conv, else a per-channel scale and shift; run-time "
        "statistics: (x - mean) * scale / sqrt(var + eps) + B as element-wise layers; spatial 1"},
       build_batchnorm},
      {{"Concat", 6, 17, {"axis"}, "any axis"}, build_concat},
      {{"Squeeze", 1, 17, {"axes"}, "a view; axes constant (input from opset 13)"}, build_squeeze},
      {{"Unsqueeze", 1, 17, {"axes"}, "a view; axes constant (input from opset 13)"}, build_squeeze},
      {{"Transpose", 1, 17, {"perm"}, "folded at load for a constant, else a strided copy"}, build_transpose},
      {{"Constant", 6, 17, {"value", "value_float", "value_floats", "value_int", "value_ints"},
        "FLOAT or integer tensors, used at load"},
       build_constant},
  };
  return table;
}

}  // namespace

const std::vector<OpSupport>& support_table() {
  static const std::vector<OpSupport> infos = [] {
    std::vector<OpSupport> out;
    for (const Row& r : rows()) out.push_back(r.info);
    return out;
  }();
  return infos;
}

Model parse_model(const void* data, std::size_t bytes, const std::string& what, const ImportOptions& options) {
  ::onnx::ModelProto proto;
  if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
      !proto.ParseFromArray(data, static_cast<int>(bytes)))
    throw Error(ErrorCode::invalid_argument, what + ": not a valid ONNX model (protobuf parse failed)");
  if (options.batch < 1) throw Error(ErrorCode::invalid_argument, what + ": batch must be >= 1");
  Importer im(what, options);
  try {
    im.run(proto);
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.rfind(what, 0) == 0) throw;
    throw Error(e.code(), what + ": " + msg);  // graph-level checks get the file's name too
  }
  Model m;
  m.opset = im.opset;
  m.graph = std::move(im.graph);
  for (ValueId v : m.graph.inputs()) m.input_names.push_back(m.graph.values()[v].name);
  for (const auto& [v, name] : m.graph.outputs()) m.output_names.push_back(name);
  return m;
}

Model load_model(const std::string& path, const ImportOptions& options) {
  const std::string bytes = read_file(path);
  return parse_model(bytes.data(), bytes.size(), path, options);
}

}  // namespace umwelt::onnx
