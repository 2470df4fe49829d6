// ONNX Softmax and LogSoftmax.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

// Softmax / LogSoftmax. Before opset 13 the input is coerced to 2-D at `axis`
// (default 1) and normalised over the flattened trailing dims; from 13 over one
// axis (default -1).
void build_softmax(Importer& im, const NodeProto& n) {
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  if (xs.empty()) im.fail("input must have rank >= 1");
  Layer l = im.layer("softmax");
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

}  // namespace

const OpEntry op_Softmax{
    {"Softmax", 6, 17, {"axis"}, "opset < 13: over the dims from `axis` (coerced to 2-D); 13+: over `axis`"},
    build_softmax};
const OpEntry op_LogSoftmax{{"LogSoftmax", 6, 17, {"axis"}, "as Softmax"}, build_softmax};

}  // namespace umwelt::onnx
