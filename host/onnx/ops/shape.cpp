// ONNX ops that are views of their input: Flatten, Reshape, Identity, Dropout (inference), Squeeze, Unsqueeze.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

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
    if (known == 0 || total % known)
      im.fail("shape " + to_string(out) + " cannot hold " + std::to_string(total) + " elements");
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

// Squeeze / Unsqueeze: views. Axes come from the attribute before opset 13, from a
// constant input after.
void build_squeeze(Importer& im, const NodeProto& n) {
  const bool un = n.op_type() == "Unsqueeze";
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  const std::vector<std::int64_t> axes =
      im.opset >= 13 ? (im.has_input(1) ? im.int_constant(1) : std::vector<std::int64_t>{}) : im.attr_ints("axes");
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
      if (marked[d] && xs[d] != 1)
        im.fail("axis " + std::to_string(d) + " has size " + std::to_string(xs[d]) + ", not 1");
      if (!(axes.empty() ? xs[d] == 1 : marked[d])) out.push_back(xs[d]);
    }
  }
  im.define(0, im.graph.reshape(x, out));
}

}  // namespace

const OpEntry op_Flatten{{"Flatten", 1, 17, {"axis"}, "a view, no copy"}, build_flatten};
const OpEntry op_Reshape{
    {"Reshape", 6, 17, {"allowzero"}, "shape must be a constant; 0 copies a dim, -1 is inferred; a view"},
    build_reshape};
const OpEntry op_Identity{{"Identity", 1, 17, {}, "a view"}, build_identity};
const OpEntry op_Dropout{
    {"Dropout", 6, 17, {"is_test", "ratio", "seed"}, "inference: identity; no mask output; training_mode false"},
    build_identity};
const OpEntry op_Squeeze{{"Squeeze", 1, 17, {"axes"}, "a view; axes constant (input from opset 13)"}, build_squeeze};
const OpEntry op_Unsqueeze{{"Unsqueeze", 1, 17, {"axes"}, "a view; axes constant (input from opset 13)"},
                           build_squeeze};

}  // namespace umwelt::onnx
