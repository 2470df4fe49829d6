// ONNX Resize (opsets 10-17) and Upsample (7-9): the `resize` layer. Scales,
// sizes and roi must be known at load (initializers, Constant nodes, or shape
// arithmetic the importer folds: onnx_import.cpp), as every shape is static.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include <cmath>

#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

using ops::NearestRounding;
using ops::ResizeCoordinates;
using ops::ResizeMode;

ResizeMode mode_attr(Importer& im) {
  const std::string m = im.attr_string("mode", "nearest");
  if (m == "nearest") return ResizeMode::nearest;
  if (m == "linear" || m == "bilinear") return ResizeMode::linear;
  im.fail("attribute `mode` = `" + m + "` is not supported (nearest and linear are; cubic is not)");
}

// The layer for per-axis scales (N and C must stay) or, when `sizes` is given,
// the output lengths.
void build_layer(Importer& im, ValueId x, Layer l, const std::vector<float>& scales,
                 const std::vector<std::int64_t>& sizes) {
  const Shape& xs = im.graph.shape(x);
  if (xs.size() < 3 || xs.size() > 5)
    im.fail("input `X` " + to_string(xs) + " must be [N, C, spatial...] with 1-3 spatial dims");
  const std::size_t dims = xs.size() - 2, lead = 3 - dims;
  if (!sizes.empty()) {
    if (sizes.size() != xs.size())
      im.fail("`sizes` has " + std::to_string(sizes.size()) + " values for rank " + std::to_string(xs.size()));
    if (sizes[0] != std::int64_t(xs[0]) || sizes[1] != std::int64_t(xs[1]))
      im.fail("`sizes` may not resize N or C (input " + to_string(xs) + ")");
    std::vector<double> spatial;
    for (std::size_t i = 0; i < dims; ++i) {
      if (sizes[2 + i] < 1) im.fail("`sizes` value " + std::to_string(sizes[2 + i]) + " must be >= 1");
      spatial.push_back(double(sizes[2 + i]));
      l.resize.scales[lead + i] = 0;  // from the sizes
    }
    l.attributes["sizes"] = spatial;
  } else {
    if (scales.size() != xs.size())
      im.fail("`scales` has " + std::to_string(scales.size()) + " values for rank " + std::to_string(xs.size()));
    if (scales[0] != 1 || scales[1] != 1) im.fail("`scales` may not resize N or C (they must be 1)");
    for (std::size_t i = 0; i < dims; ++i) {
      if (!(std::isfinite(scales[2 + i]) && scales[2 + i] > 0))
        im.fail("`scales` value " + std::to_string(scales[2 + i]) + " must be finite and > 0");
      l.resize.scales[lead + i] = scales[2 + i];
    }
  }
  l.inputs = {x};
  im.define(0, im.graph.add(l));
}

void build_resize(Importer& im, const NodeProto& n) {
  Layer l = im.layer("resize");
  l.resize.mode = mode_attr(im);
  const ValueId x = im.in(0);
  if (n.op_type() == "Upsample" || im.opset < 11) {
    // Upsample and Resize-10: asymmetric coordinates, nearest rounds down.
    l.resize.coordinates = ResizeCoordinates::asymmetric;
    l.resize.nearest = NearestRounding::floor;
    std::vector<float> scales;
    if (n.op_type() == "Upsample" && im.opset < 9) {
      const AttributeProto* a = im.attr("scales");
      if (!a || a->type() != AttributeProto::FLOATS) im.fail("needs the attribute `scales` (floats)");
      scales.assign(a->floats().begin(), a->floats().end());
    } else {
      scales = im.float_constant(1, "scales");
    }
    build_layer(im, x, l, scales, {});
    return;
  }
  const std::string coord = im.attr_string("coordinate_transformation_mode", "half_pixel");
  if (coord == "half_pixel") l.resize.coordinates = ResizeCoordinates::half_pixel;
  else if (coord == "pytorch_half_pixel") l.resize.coordinates = ResizeCoordinates::pytorch_half_pixel;
  else if (coord == "align_corners") l.resize.coordinates = ResizeCoordinates::align_corners;
  else if (coord == "asymmetric") l.resize.coordinates = ResizeCoordinates::asymmetric;
  else if (coord == "tf_half_pixel_for_nn") l.resize.coordinates = ResizeCoordinates::tf_half_pixel_for_nn;
  else im.fail("attribute `coordinate_transformation_mode` = `" + coord + "` is not supported");
  const std::string near = im.attr_string("nearest_mode", "round_prefer_floor");
  if (near == "round_prefer_floor") l.resize.nearest = NearestRounding::round_prefer_floor;
  else if (near == "round_prefer_ceil") l.resize.nearest = NearestRounding::round_prefer_ceil;
  else if (near == "floor") l.resize.nearest = NearestRounding::floor;
  else if (near == "ceil") l.resize.nearest = NearestRounding::ceil;
  else im.fail("attribute `nearest_mode` = `" + near + "` is not supported");
  // roi matters only for tf_crop_and_resize (refused above); it must still be known.
  if (im.has_input(1) && !im.is_load_constant(1)) im.fail("input `roi` must be known at load");
  const std::vector<float> scales = im.has_input(2) ? im.float_constant(2, "scales") : std::vector<float>{};
  const std::vector<std::int64_t> sizes = im.has_input(3) ? im.int_constant(3) : std::vector<std::int64_t>{};
  if (scales.empty() == sizes.empty()) im.fail("needs exactly one of `scales` and `sizes` (non-empty)");
  build_layer(im, x, l, scales, sizes);
}

}  // namespace

const OpEntry op_Resize{{"Resize",
                         10,
                         17,
                         {"mode", "coordinate_transformation_mode", "nearest_mode", "cubic_coeff_a", "exclude_outside",
                          "extrapolation_value"},
                         "modes nearest and linear (1-3 spatial dims); coordinates half_pixel, pytorch_half_pixel, "
                         "align_corners, asymmetric, tf_half_pixel_for_nn (not tf_crop_and_resize); scales or sizes "
                         "known at load, N and C unchanged; opset 10: asymmetric, nearest floor"},
                        build_resize};
const OpEntry op_Upsample{{"Upsample", 7, 9, {"mode", "scales"},
                           "nearest and linear, asymmetric coordinates, nearest floor; scales (attribute, from opset 9 "
                           "an input known at load) 1 on N and C"},
                          build_resize};

}  // namespace umwelt::onnx
