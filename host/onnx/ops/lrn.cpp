// ONNX LRN: local response normalisation across channels (an nn `lrn` layer).
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_lrn(Importer& im, const NodeProto&) {
  if (!im.attr("size")) im.fail("attribute `size` is required");
  const std::int64_t size = im.attr_int("size", 1);
  if (size < 1 || size > 65535) im.fail("attribute `size` = " + std::to_string(size) + " is outside 1..65535");
  const float alpha = im.attr_float("alpha", 1e-4f), beta = im.attr_float("beta", 0.75f),
              bias = im.attr_float("bias", 1.f);
  if (!(alpha >= 0.f)) im.fail("attribute `alpha` must be >= 0");
  if (!(bias > 0.f)) im.fail("attribute `bias` must be > 0 (the base of the power must stay positive)");
  Layer l = im.layer("lrn");
  l.inputs = {im.in(0)};
  // ONNX's window: floor((size - 1) / 2) channels before c (the layer's default).
  l.attributes = {{"size", {double(size)}}, {"alpha", {alpha}}, {"beta", {beta}}, {"bias", {bias}}};
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_LRN{{"LRN", 1, 17, {"alpha", "beta", "bias", "size"},
                      "across channels of [N, C, ...]; bias > 0, alpha >= 0"},
                     build_lrn};

}  // namespace umwelt::onnx
