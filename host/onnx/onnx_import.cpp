// ONNX model -> nn::Graph: the importer's core. It checks each node against its
// op's support-table row (ops/*.cpp, listed in importer.hpp), runs the op's
// builder, and at the end rewrites the graph with nn::optimize (batch-norm
// folding, MatMul + Add bias, activation fusion). Every check that can fail names
// the node, the op and the attribute or input.
#include "umwelt/onnx/import.hpp"

#include <onnx/onnx_pb.h>

#include <algorithm>
#include <filesystem>
#include <limits>

#include "../io/printable.hpp"  // the one escaping helper of the host readers (header-only)
#include "importer.hpp"
#include "tensor_proto.hpp"
#include "umwelt/error.hpp"
#include "umwelt/onnx/import.hpp"

namespace umwelt::onnx {
namespace {

const std::vector<const OpEntry*>& op_entries() {
#define UMWELT_ONNX_ENTRY(name) &op_##name,
  static const std::vector<const OpEntry*> table = {UMWELT_ONNX_OPS(UMWELT_ONNX_ENTRY)};
#undef UMWELT_ONNX_ENTRY
  return table;
}

// The graph's element type of an ONNX one: FLOAT is f32; INT64 (indices) is u32
// inside the graph (every index a kernel makes or takes is below 2^32).
DType to_dtype(const ::onnx::TypeProto& type, const std::string& name, const Importer& im) {
  if (!type.has_tensor_type()) im.fail("graph value `" + name + "` is not a tensor");
  const int t = type.tensor_type().elem_type();
  if (t == ::onnx::TensorProto_DataType_FLOAT) return DType::f32;
  if (t == ::onnx::TensorProto_DataType_INT64) return DType::u32;
  im.fail("graph value `" + name + "` has dtype " + dtype_name(t) + "; only FLOAT and INT64 (as u32) are supported");
}

Shape to_shape(const ::onnx::TypeProto& type, const std::string& name, std::size_t batch, const Importer& im) {
  if (!type.has_tensor_type()) im.fail("graph value `" + name + "` is not a tensor");
  const auto& t = type.tensor_type();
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
}  // namespace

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
  for (const auto& i : g.input()) {
    if (consts_.count(i.name())) continue;  // an initializer listed as input (IR < 4)
    if (auto c = options_.constant_inputs.find(i.name()); c != options_.constant_inputs.end()) {
      // Fixed by the caller: an INT64 constant, as an initializer would be.
      if (!i.type().has_tensor_type() || i.type().tensor_type().elem_type() != ::onnx::TensorProto_DataType_INT64)
        fail("graph input `" + i.name() + "` is given as a constant but is not INT64");
      DecodedTensor d;
      d.dtype = ::onnx::TensorProto_DataType_INT64;
      d.shape = {c->second.size()};
      d.i64 = c->second;
      consts_[i.name()] = std::move(d);
      continue;
    }
    env_[i.name()] = graph.input(i.name(), to_shape(i.type(), i.name(), options_.batch, *this),
                                 to_dtype(i.type(), i.name(), *this));
  }
  for (const auto& n : g.node()) {
    node_ = &n;
    if (!n.domain().empty() && n.domain() != "ai.onnx") fail("domain `" + n.domain() + "` is not supported");
    const OpEntry* row = nullptr;
    for (const OpEntry* r : op_entries())
      if (r->info.op == n.op_type()) row = r;
    if (!row) fail("op `" + n.op_type() + "` is not supported (docs/ONNX.md lists what is)");
    if (opset < row->info.first_opset || opset > row->info.last_opset)
      fail("op `" + n.op_type() + "` is supported in opsets " + std::to_string(row->info.first_opset) + "-" +
           std::to_string(row->info.last_opset) + ", the model uses " + std::to_string(opset));
    for (const auto& a : n.attribute())
      if (std::find(row->info.attributes.begin(), row->info.attributes.end(), a.name()) == row->info.attributes.end())
        fail("attribute `" + a.name() + "` is not supported");
    if (n.output_size() < 1 || n.output(0).empty()) fail("has no output");
    try {
      if (!fold_at_load(*this, n)) row->build(*this, n);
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
    } else if (auto c = consts_.find(o.name());
               c != consts_.end() && c->second.dtype == ::onnx::TensorProto_DataType_FLOAT) {
      v = graph.constant(o.name(), {c->second.shape, c->second.f32});
    } else {
      fail("graph output `" + o.name() + "` is not produced as a FLOAT tensor by any node");
    }
    // INT64 outputs (indices) are the graph's u32 values; FLOAT ones f32.
    const DType declared_type = to_dtype(o.type(), o.name(), *this);
    if (declared_type != graph.dtype(v))
      fail("graph output `" + o.name() + "` is declared " +
           dtype_name(o.type().tensor_type().elem_type()) + " but computes " + std::string(to_string(graph.dtype(v))));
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

Spatial spatial_attrs(Importer& im, std::size_t dims, const Shape& in_shape, const std::vector<std::size_t>& kernel) {
  Spatial s;
  const std::size_t lead = 3 - dims;
  auto fill = [&](const char* name, std::array<std::uint32_t, 3>& out, std::size_t count, std::size_t first,
                  std::int64_t lo) {
    const auto v = im.attr_ints(name);
    if (v.empty()) return;
    if (v.size() != count)
      im.fail("attribute `" + std::string(name) + "` has " + std::to_string(v.size()) + " values, expected " +
              std::to_string(count));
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

const std::vector<OpSupport>& support_table() {
  static const std::vector<OpSupport> infos = [] {
    std::vector<OpSupport> out;
    for (const OpEntry* r : op_entries()) out.push_back(r->info);
    return out;
  }();
  return infos;
}

Model parse_model(const void* data, std::size_t bytes, const std::string& what, const ImportOptions& options) {
  ::onnx::ModelProto proto;
  // Zero bytes are a valid (empty) protobuf message: say what it really is.
  if (bytes == 0) throw Error(ErrorCode::invalid_argument, what + ": is empty (0 bytes), not an ONNX model");
  if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
      !proto.ParseFromArray(data, static_cast<int>(bytes)))
    throw Error(ErrorCode::invalid_argument, what + ": not a valid ONNX model (protobuf parse failed)");
  // Protobuf parses many other messages (a serialized tensor, say) as a model
  // with some fields set; every model has a graph.
  if (!proto.has_graph())
    throw Error(ErrorCode::invalid_argument, what + ": not an ONNX model (it has no graph)");
  if (options.batch < 1) throw Error(ErrorCode::invalid_argument, what + ": batch must be >= 1");
  Importer im(what, options);
  try {
    im.run(proto);
    nn::optimize(im.graph);
  } catch (const Error& e) {
    // Graph-level checks get the file's name too; names and op types from the
    // file are escaped (the file may hold any bytes).
    std::string msg = e.what();
    if (msg.rfind(what, 0) == 0) msg.erase(0, what.size() + (msg.compare(what.size(), 2, ": ") == 0 ? 2 : 0));
    throw Error(e.code(), what + ": " + io::detail::printable(msg, 4096));
  }
  Model m;
  m.opset = im.opset;
  m.graph = std::move(im.graph);
  for (ValueId v : m.graph.inputs()) m.input_names.push_back(m.graph.values()[v].name);
  for (const auto& [v, name] : m.graph.outputs()) m.output_names.push_back(name);
  for (const auto& prop : proto.metadata_props()) m.metadata[prop.key()] = prop.value();
  return m;
}

Model load_model(const std::string& path, const ImportOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(ErrorCode::invalid_argument, path + ": is a directory, not an ONNX model file");
  const std::string bytes = read_file(path);
  return parse_model(bytes.data(), bytes.size(), path, options);
}

}  // namespace umwelt::onnx
