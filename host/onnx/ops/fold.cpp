// Shape arithmetic folded at load: Shape, Gather, Slice, Squeeze, Unsqueeze,
// Concat, Cast, ConstantOfShape, Add/Mul/Div/Floor and integer Reshape/Transpose evaluated on the host
// when their inputs are known at load (shapes are static, dim 0 of an input is
// ImportOptions::batch), so what PyTorch emits around `F.interpolate(size=...)`
// and `x.view(x.size(0), -1)` becomes Resize's sizes and Reshape's shape.
// Each new op's support-table row (docs/ONNX.md) is defined beside its builder.
#include <algorithm>
#include <cmath>
#include <set>

#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

constexpr int kFloat = ::onnx::TensorProto_DataType_FLOAT;
constexpr int kInt64 = ::onnx::TensorProto_DataType_INT64;

// A load-time value: integers and floats both held as double (shape values are
// far below 2^53).
struct Val {
  bool is_float = false;
  Shape shape;
  std::vector<double> v;
};

Val from(const DecodedTensor& t) {
  Val r;
  r.is_float = t.dtype == kFloat;
  r.shape = t.shape;
  if (r.is_float) r.v.assign(t.f32.begin(), t.f32.end());
  else r.v.assign(t.i64.begin(), t.i64.end());
  return r;
}

DecodedTensor to(const Val& x) {
  DecodedTensor t;
  t.dtype = x.is_float ? kFloat : kInt64;
  t.shape = x.shape;
  for (double d : x.v) {
    if (x.is_float) t.f32.push_back(static_cast<float>(d));
    else t.i64.push_back(static_cast<std::int64_t>(d));
  }
  return t;
}

std::size_t numel(const Shape& s) {
  std::size_t n = 1;
  for (auto d : s) n *= d;
  return n;
}

std::vector<std::int64_t> ints(const Val& x) { return {x.v.begin(), x.v.end()}; }

// Index `a` (negative from the end) into [0, r).
std::size_t norm_axis(Importer& im, std::int64_t a, std::size_t r) {
  return im.axis(a, r, "axis", true);
}

Val broadcast(Importer& im, const Val& a, const Val& b, double (*f)(double, double)) {
  const std::size_t r = std::max(a.shape.size(), b.shape.size());
  Shape os(r);
  auto dim = [&](const Shape& s, std::size_t i) { return i + s.size() < r ? std::size_t(1) : s[i + s.size() - r]; };
  for (std::size_t i = 0; i < r; ++i) {
    const std::size_t x = dim(a.shape, i), y = dim(b.shape, i);
    if (x != y && x != 1 && y != 1) im.fail("shapes " + to_string(a.shape) + " and " + to_string(b.shape) + " do not broadcast");
    os[i] = std::max(x, y);
  }
  Val out;
  out.is_float = a.is_float || b.is_float;
  out.shape = os;
  out.v.resize(numel(os));
  for (std::size_t i = 0; i < out.v.size(); ++i) {
    std::size_t rest = i, ia = 0, ib = 0, sa = 1, sb = 1;
    for (std::size_t k = r; k-- > 0;) {
      const std::size_t c = rest % os[k];
      rest /= os[k];
      const std::size_t da = dim(a.shape, k), db = dim(b.shape, k);
      ia += (da == 1 ? 0 : c) * sa;
      ib += (db == 1 ? 0 : c) * sb;
      sa *= da;
      sb *= db;
    }
    out.v[i] = f(a.v[ia], b.v[ib]);
  }
  return out;
}

// Elements of x along `axis` picked by idx (Gather) or by a start/step range (Slice).
Val take(const Val& x, std::size_t axis, const std::vector<std::size_t>& idx, Shape idx_shape) {
  std::size_t outer = 1, inner = 1;
  for (std::size_t i = 0; i < axis; ++i) outer *= x.shape[i];
  for (std::size_t i = axis + 1; i < x.shape.size(); ++i) inner *= x.shape[i];
  Val r;
  r.is_float = x.is_float;
  r.shape.assign(x.shape.begin(), x.shape.begin() + std::ptrdiff_t(axis));
  r.shape.insert(r.shape.end(), idx_shape.begin(), idx_shape.end());
  r.shape.insert(r.shape.end(), x.shape.begin() + std::ptrdiff_t(axis) + 1, x.shape.end());
  for (std::size_t o = 0; o < outer; ++o)
    for (std::size_t k : idx)
      for (std::size_t i = 0; i < inner; ++i) r.v.push_back(x.v[(o * x.shape[axis] + k) * inner + i]);
  return r;
}

std::vector<std::int64_t> input_or_attr(Importer& im, int input, const char* attr) {
  if (im.opset >= 10 || input < 0) return im.has_input(input) ? im.int_constant(input) : std::vector<std::int64_t>{};
  return im.attr_ints(attr);
}

// One axis of a Slice: its clamped begin and end (ONNX's rules) and the step.
struct SliceAxis {
  std::size_t axis;
  std::int64_t begin, end, step;
};
std::vector<SliceAxis> slice_axes(Importer& im, const Shape& shape) {
  const auto starts = input_or_attr(im, 1, "starts"), ends = input_or_attr(im, 2, "ends");
  auto axes = input_or_attr(im, 3, "axes");
  const auto steps = im.opset >= 10 && im.has_input(4) ? im.int_constant(4) : std::vector<std::int64_t>{};
  if (starts.size() != ends.size()) im.fail("starts and ends differ in length");
  if (axes.empty())
    for (std::size_t i = 0; i < starts.size(); ++i) axes.push_back(std::int64_t(i));
  if (axes.size() != starts.size()) im.fail("axes and starts differ in length");
  std::vector<SliceAxis> out;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const std::size_t a = norm_axis(im, axes[i], shape.size());
    const std::int64_t n = std::int64_t(shape[a]), step = steps.empty() ? 1 : steps.at(i);
    if (step == 0) im.fail("a slice step is 0");
    auto clampi = [&](std::int64_t v, std::int64_t lo, std::int64_t hi) {
      if (v < 0) v += n;
      return std::min(std::max(v, lo), hi);
    };
    const std::int64_t b = step > 0 ? clampi(starts[i], 0, n) : clampi(starts[i], -1, n - 1);
    const std::int64_t e = step > 0 ? clampi(ends[i], 0, n) : clampi(ends[i], -1, n - 1);
    out.push_back({a, b, e, step});
  }
  return out;
}

Val slice(Importer& im, Val x) {
  for (const SliceAxis& s : slice_axes(im, x.shape)) {
    std::vector<std::size_t> idx;
    for (std::int64_t k = s.begin; s.step > 0 ? k < s.end : k > s.end; k += s.step) idx.push_back(std::size_t(k));
    x = take(x, s.axis, idx, {idx.size()});
  }
  return x;
}

const std::set<std::string> kFoldable = {"Shape", "Gather", "Slice", "Squeeze", "Unsqueeze", "Concat", "Cast",
                                         "ConstantOfShape", "Add", "Mul", "Div", "Floor", "Reshape", "Transpose"};

}  // namespace

bool fold_at_load(Importer& im, const NodeProto& n) {
  const std::string& op = n.op_type();
  if (!kFoldable.count(op)) return false;
  if (op == "Shape") {
    Shape s;
    if (const DecodedTensor* t = im.load_constant(0)) s = t->shape;
    else if (const ValueId* v = im.graph_value(0)) s = im.graph.shape(*v);
    else return false;
    const std::int64_t r = std::int64_t(s.size());
    std::int64_t b = im.attr_int("start", 0), e = im.attr_int("end", r);
    if (b < 0) b += r;
    if (e < 0) e += r;
    b = std::clamp<std::int64_t>(b, 0, r);
    e = std::clamp<std::int64_t>(e, 0, r);
    Val out;
    for (std::int64_t i = b; i < e; ++i) out.v.push_back(double(s[std::size_t(i)]));
    out.shape = {out.v.size()};
    im.define_constant(to(out));
    return true;
  }
  // Every other op folds only when all its (non-empty) inputs are known at load;
  // the importer then never sees it as a layer.
  std::vector<Val> in;
  for (int i = 0; i < n.input_size(); ++i) {
    if (n.input(i).empty()) continue;
    const DecodedTensor* t = im.load_constant(i);
    if (!t) return false;
    // Reshape and Transpose of weights stay their builders' business (views, or a
    // fold there); here only the integer tensors of shape arithmetic.
    if (i == 0 && (op == "Reshape" || op == "Transpose") && t->dtype == kFloat) return false;
    in.push_back(from(*t));
  }
  if (in.empty()) return false;
  Val out;
  if (op == "Gather") {
    const Val& x = in.at(0);
    if (x.shape.empty()) im.fail("Gather of a scalar");
    const std::size_t axis = norm_axis(im, im.attr_int("axis", 0), x.shape.size());
    std::vector<std::size_t> idx;
    for (double d : in.at(1).v) {
      const std::int64_t k = std::int64_t(d) < 0 ? std::int64_t(d) + std::int64_t(x.shape[axis]) : std::int64_t(d);
      if (k < 0 || k >= std::int64_t(x.shape[axis])) im.fail("index " + std::to_string(std::int64_t(d)) + " is out of range");
      idx.push_back(std::size_t(k));
    }
    out = take(x, axis, idx, in.at(1).shape);
  } else if (op == "Slice") {
    out = slice(im, in.at(0));
  } else if (op == "Squeeze" || op == "Unsqueeze") {
    out = in.at(0);
    const bool un = op == "Unsqueeze";
    const std::vector<std::int64_t> axes = im.opset >= 13 ? (in.size() > 1 ? ints(in[1]) : std::vector<std::int64_t>{})
                                                          : im.attr_ints("axes");
    const std::size_t rank = un ? out.shape.size() + axes.size() : out.shape.size();
    std::vector<bool> marked(rank, false);
    for (std::int64_t a : axes) marked[im.axis(a, rank, "axes", true)] = true;
    Shape s;
    for (std::size_t d = 0, from_d = 0; d < rank; ++d) {
      if (un) s.push_back(marked[d] ? 1 : out.shape[from_d++]);
      else if (!(axes.empty() ? out.shape[d] == 1 : marked[d])) s.push_back(out.shape[d]);
    }
    out.shape = s;
  } else if (op == "Concat") {
    const std::size_t r = in[0].shape.size();
    const std::size_t axis = norm_axis(im, im.attr_int("axis", 0), r);
    out = in[0];
    for (std::size_t k = 1; k < in.size(); ++k) {
      if (in[k].shape.size() != r) im.fail("inputs differ in rank");
      Val merged;
      merged.is_float = out.is_float;
      merged.shape = out.shape;
      merged.shape[axis] += in[k].shape[axis];
      std::size_t outer = 1;
      for (std::size_t i = 0; i < axis; ++i) outer *= out.shape[i];
      const std::size_t ca = out.v.size() / std::max<std::size_t>(outer, 1), cb = in[k].v.size() / std::max<std::size_t>(outer, 1);
      for (std::size_t o = 0; o < outer; ++o) {
        merged.v.insert(merged.v.end(), out.v.begin() + std::ptrdiff_t(o * ca), out.v.begin() + std::ptrdiff_t((o + 1) * ca));
        merged.v.insert(merged.v.end(), in[k].v.begin() + std::ptrdiff_t(o * cb), in[k].v.begin() + std::ptrdiff_t((o + 1) * cb));
      }
      out = merged;
    }
  } else if (op == "Cast") {
    const std::int64_t to_type = im.attr_int("to", 0);
    out = in.at(0);
    if (to_type == kFloat) {
      for (double& d : out.v) d = double(float(d));
      out.is_float = true;
    } else if (to_type == kInt64 || to_type == ::onnx::TensorProto_DataType_INT32) {
      for (double& d : out.v) d = std::trunc(d);  // ONNX: toward zero
      out.is_float = false;
    } else {
      im.fail("Cast to " + dtype_name(int(to_type)) + " is not supported at load (FLOAT, INT64, INT32 are)");
    }
  } else if (op == "ConstantOfShape") {
    for (double d : in.at(0).v) {
      if (d < 0 || d > double(kMaxElements)) im.fail("shape value " + std::to_string(d) + " is not supported");
      out.shape.push_back(std::size_t(d));
    }
    checked_numel(out.shape);
    double value = 0;
    out.is_float = true;
    if (const AttributeProto* a = im.attr("value")) {
      const Val v = from(decode(a->t(), im.where() + "attribute `value`"));
      if (v.v.size() != 1) im.fail("attribute `value` must hold one element");
      value = v.v[0];
      out.is_float = v.is_float;
    }
    out.v.assign(numel(out.shape), value);
  } else if (op == "Reshape") {
    // PyTorch's F.pad computes its pads this way (ConstantOfShape, Concat, Reshape,
    // Slice, Transpose, Reshape, Cast).
    out = in.at(0);
    const std::vector<std::int64_t> dims = ints(in.at(1));
    Shape s;
    std::size_t known = 1;
    int infer = -1;
    for (std::size_t d = 0; d < dims.size(); ++d) {
      std::int64_t v = dims[d];
      if (v == 0 && im.attr_int("allowzero", 0) == 0) v = d < in[0].shape.size() ? std::int64_t(in[0].shape[d]) : 0;
      if (v == -1) {
        if (infer >= 0) im.fail("more than one -1 in the shape");
        infer = int(d);
        s.push_back(1);
        continue;
      }
      if (v < 0) im.fail("shape value " + std::to_string(v) + " is not supported");
      s.push_back(std::size_t(v));
      known *= std::size_t(v);
    }
    if (infer >= 0) s[std::size_t(infer)] = known ? out.v.size() / known : 0;
    if (numel(s) != out.v.size()) im.fail("cannot reshape " + to_string(out.shape) + " to " + to_string(s));
    out.shape = s;
  } else if (op == "Transpose") {
    const Val& x = in.at(0);
    const std::size_t r = x.shape.size();
    std::vector<std::int64_t> perm = im.attr_ints("perm");
    if (perm.empty())
      for (std::size_t d = 0; d < r; ++d) perm.push_back(std::int64_t(r - 1 - d));
    if (perm.size() != r) im.fail("attribute `perm` does not match the rank");
    out.is_float = x.is_float;
    for (std::int64_t p : perm) out.shape.push_back(x.shape.at(std::size_t(p)));
    std::vector<std::size_t> stride(r, 1);
    for (std::size_t d = r; d-- > 1;) stride[d - 1] = stride[d] * x.shape[d];
    out.v.resize(x.v.size());
    for (std::size_t i = 0; i < out.v.size(); ++i) {
      std::size_t rest = i, at = 0;
      for (std::size_t d = r; d-- > 0;) {
        at += rest % out.shape[d] * stride[std::size_t(perm[d])];
        rest /= out.shape[d];
      }
      out.v[i] = x.v[at];
    }
  } else if (op == "Floor") {
    out = in.at(0);
    for (double& d : out.v) d = std::floor(d);
  } else {
    if (in.size() != 2) im.fail("needs two inputs");
    if (in[0].is_float != in[1].is_float) im.fail("inputs differ in type");
    const bool integer = !in[0].is_float;
    if (op == "Add") out = broadcast(im, in[0], in[1], [](double a, double b) { return a + b; });
    else if (op == "Mul") out = broadcast(im, in[0], in[1], [](double a, double b) { return a * b; });
    else if (integer) {
      for (double d : in[1].v)
        if (d == 0) im.fail("integer division by zero");
      out = broadcast(im, in[0], in[1], [](double a, double b) { return std::trunc(a / b); });
    } else {
      out = broadcast(im, in[0], in[1], [](double a, double b) { return double(float(a) / float(b)); });
    }
    if (!integer)
      for (double& d : out.v) d = double(float(d));
  }
  im.define_constant(to(out));
  return true;
}

namespace {
// Reached only when fold_at_load could not evaluate the node.
void build_load_only(Importer& im, const NodeProto& n) {
  if (n.op_type() == "Cast" && im.attr_int("to", 0) == kFloat && im.graph_value(0)) {
    im.define(0, im.in(0));  // FLOAT to FLOAT: the value itself
    return;
  }
  im.fail("is supported only on values known at load (shape arithmetic), and input `" +
          (n.input_size() ? n.input(0) : std::string("?")) + "` or another is computed at run time");
}
}  // namespace

const OpEntry op_Shape{{"Shape", 1, 17, {"start", "end"}, "folded at load (shapes are static)"}, build_load_only};
const OpEntry op_Gather{{"Gather", 1, 17, {"axis"}, "only on values known at load (folded)"}, build_load_only};
// Slice of data computed at run time (an FCN's crop): unit steps, bounds known at
// load, dim 0 whole; the box becomes an nn `slice` layer (a strided copy).
void build_slice(Importer& im, const NodeProto& n) {
  if (!im.graph_value(0)) return build_load_only(im, n);
  const ValueId x = im.in(0);
  const Shape s = im.graph.shape(x);
  std::vector<double> begin(s.size(), 0.0), end(s.begin(), s.end());
  for (const SliceAxis& a : slice_axes(im, s)) {
    if (a.step != 1)
      im.fail("a Slice of run-time data with step " + std::to_string(a.step) + " is not supported (steps must be 1)");
    begin[a.axis] = double(a.begin);
    end[a.axis] = double(a.end);
  }
  Layer l = im.layer("slice");
  l.inputs = {x};
  l.attributes["begin"] = begin;
  l.attributes["end"] = end;
  im.define(0, im.graph.add(l));
}

const OpEntry op_Slice{{"Slice", 1, 17, {"starts", "ends", "axes"},
                        "folded at load on known values; on run-time data: unit steps, bounds known at load, dim 0 "
                        "whole (a strided copy)"},
                       build_slice};
const OpEntry op_Cast{{"Cast", 6, 17, {"to"}, "folded at load to FLOAT, INT64 or INT32; FLOAT to FLOAT at run time"},
                      build_load_only};
const OpEntry op_ConstantOfShape{{"ConstantOfShape", 9, 17, {"value"}, "folded at load"}, build_load_only};
const OpEntry op_Floor{{"Floor", 6, 17, {}, "only on values known at load (folded)"}, build_load_only};

}  // namespace umwelt::onnx
