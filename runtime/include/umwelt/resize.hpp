#pragma once
// The resize kernel family: nearest and linear (bilinear, trilinear) resizing
// of NCDHW f32 tensors as ONNX Resize (opsets 11-17) and PyTorch's
// F.interpolate define it. Contract and tolerance: docs/KERNELS.md.
#include <array>
#include <cstdint>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

enum class ResizeMode : std::uint32_t { nearest = 0, linear = 1 };
// ONNX's coordinate_transformation_mode: where output index x samples the input.
enum class ResizeCoordinates : std::uint32_t {
  half_pixel = 0,          // (x + 0.5) / scale - 0.5 (PyTorch align_corners=False)
  pytorch_half_pixel = 1,  // as half_pixel, but -0.5 when the resized length is 1
  align_corners = 2,       // x * (in - 1) / (resized length - 1) (PyTorch align_corners=True)
  asymmetric = 3,          // x / scale (PyTorch's nearest)
  tf_half_pixel_for_nn = 4,  // (x + 0.5) / scale
};
// ONNX's nearest_mode: how a fractional coordinate picks its neighbour.
enum class NearestRounding : std::uint32_t { round_prefer_floor = 0, round_prefer_ceil = 1, floor = 2, ceil = 3 };

struct ResizeOptions {
  ResizeMode mode = ResizeMode::nearest;
  ResizeCoordinates coordinates = ResizeCoordinates::half_pixel;
  NearestRounding nearest = NearestRounding::round_prefer_floor;
  // ONNX's scale per spatial axis (d, h, w): output / input, finite and > 0. A
  // scale of 0 means "from the sizes": output length / input length, as ONNX
  // computes it when Resize is given `sizes`.
  std::array<double, 3> scales{0, 0, 0};
};

// [N, C, floor(D * scale_d), ...] for input [N, C, D, H, W] (every scale > 0).
UMWELT_API Shape resize_output_shape(const Shape& input, const ResizeOptions& options);
// out = input resized to out's shape ([N, C, OD, OH, OW], contiguous f32; a
// scale > 0 must give that length: floor(in * scale)). Throws invalid_argument
// for other shapes, dtypes, views or scales.
UMWELT_API Event resize(Context& ctx, const Tensor& input, const Tensor& out, const ResizeOptions& options);

}  // namespace umwelt::ops
