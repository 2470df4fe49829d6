#pragma once
// The conv_transpose kernel family: transposed ("fractionally strided")
// convolution, the adjoint of conv3d, as PyTorch's ConvTranspose1d/2d/3d and
// ONNX ConvTranspose compute it. Contract: docs/KERNELS.md.
#include <array>
#include <cstdint>
#include <optional>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/ops.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

struct ConvTransposeOptions {
  // Per axis, in (d, h, w) order. Stride and dilation 1..255; padding 0..255
  // removed from the start of the full output (`padding`) and from its end
  // (`padding_end`, unset: same as padding); output_padding 0..255 added at the
  // end (PyTorch / ONNX output_padding).
  std::array<std::uint32_t, 3> stride{1, 1, 1}, padding{0, 0, 0}, output_padding{0, 0, 0}, dilation{1, 1, 1};
  std::optional<std::array<std::uint32_t, 3>> padding_end;
  // Input channels C and output channels K split into `groups` equal parts;
  // weight is [C, K / groups, kD, kH, kW] (PyTorch / ONNX layout).
  std::uint32_t groups = 1;
  Activation activation = Activation::none;  // fused after the bias
  float slope = 0.01f;                       // of leaky_relu
};

// [N, K, OD, OH, OW] for input [N, C, D, H, W] and weight [C, K / groups, kD, kH, kW]:
// OD = (D - 1) stride - padding - padding_end + dilation (kD - 1) + output_padding + 1.
// Throws invalid_argument when the shapes do not fit together or the output is empty.
UMWELT_API Shape conv_transpose_output_shape(const Shape& input, const Shape& weight,
                                             const ConvTransposeOptions& options = {});
// out = activation(conv_transpose(input, weight) + bias), NCDHW f32, contiguous
// views; `bias` [K] may be an empty Tensor. 1-D and 2-D run as [N, C, 1, 1, W] /
// [N, C, 1, H, W] with unit leading kernel dims.
UMWELT_API Event conv_transpose(Context& ctx, const Tensor& input, const Tensor& weight, const Tensor& bias,
                                const Tensor& out, const ConvTransposeOptions& options = {});

}  // namespace umwelt::ops
