#pragma once
// The kernel calls. Each runs one kernel family on the context's backend
// (OpenCL, Vulkan or CPU) and returns at once; the Event says when it is done.
// Contracts and tolerances: docs/KERNELS.md.
#include <array>
#include <cstdint>
#include <optional>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

// leaky_relu: x >= 0 ? x : alpha * x. rsqrt: 1 / sqrt(x) for x >= 0 (the
// result for x < 0 is unspecified: GLSL leaves sqrt of a negative undefined).
// sigmoid: 1 / (1 + exp(-x)); tanh; hard_sigmoid: max(0, min(1, alpha * x + beta));
// hard_swish: x * max(0, min(1, x / 6 + 1/2)). Tolerances: docs/KERNELS.md.
enum class UnaryOp {
  identity, scale_shift, clamp, relu, abs, neg, square, leaky_relu, rsqrt, sigmoid, tanh, hard_sigmoid, hard_swish
};
// prelu: a >= 0 ? a : a * b (b: the slope, broadcast like any operand).
enum class BinaryOp { add, sub, mul, div, max, min, prelu };
enum class ReduceOp { sum, max, argmax };

// ---- elementwise family -------------------------------------------------
// Sets every element of `out` (any dtype, contiguous) to `value` converted to
// out's dtype: f32 takes the nearest float (a finite value beyond float's range
// is an error), i32 and u32 only integers in their range (1.5 into i32, -1 into
// u32 are errors). One overload, so fill(ctx, t, 0) and fill(ctx, t, 1.0) both mean
// what they say whatever t's dtype.
UMWELT_API Event fill(Context& ctx, const Tensor& out, double value);
// Sets every element of `out` (any dtype, contiguous) to the 32-bit pattern `bits`
// (e.g. +inf as 0x7f800000 for an unknown height, or a NaN with a payload).
UMWELT_API Event fill_bits(Context& ctx, const Tensor& out, std::uint32_t bits);
// dst = src. Same dtype and element count; contiguous views of any dtype, or
// strided f32 views of the same shape.
UMWELT_API Event copy(Context& ctx, const Tensor& src, const Tensor& dst);
// out = op(in) on f32; `in` broadcasts to out's shape. alpha/beta: scale_shift
// computes alpha * x + beta, clamp clamps to [alpha, beta].
UMWELT_API Event unary(Context& ctx, UnaryOp op, const Tensor& in, const Tensor& out, float alpha = 1.f,
                       float beta = 0.f);
inline Event scale_shift(Context& c, const Tensor& in, const Tensor& out, float scale, float shift) {
  return unary(c, UnaryOp::scale_shift, in, out, scale, shift);
}
inline Event clamp(Context& c, const Tensor& in, const Tensor& out, float lo, float hi) {
  return unary(c, UnaryOp::clamp, in, out, lo, hi);
}
// out = a op b on f32 with NumPy broadcasting of a and b to out's shape.
UMWELT_API Event binary(Context& ctx, BinaryOp op, const Tensor& a, const Tensor& b, const Tensor& out);
inline Event add(Context& c, const Tensor& a, const Tensor& b, const Tensor& out) {
  return binary(c, BinaryOp::add, a, b, out);
}
inline Event mul(Context& c, const Tensor& a, const Tensor& b, const Tensor& out) {
  return binary(c, BinaryOp::mul, a, b, out);
}

// ---- reduce family ------------------------------------------------------
// Whole-tensor reduction of f32 `in` into one element of `out`: f32 for sum and
// max, u32 for argmax (flat index into `in`, first maximum wins, NaN is maximal).
// An empty input gives sum 0, max -inf, argmax 0xffffffff.
UMWELT_API Event reduce(Context& ctx, ReduceOp op, const Tensor& in, const Tensor& out);
// Reduction along `axis`: `out` has in's shape without that axis (contiguous).
UMWELT_API Event reduce_axis(Context& ctx, ReduceOp op, const Tensor& in, std::size_t axis, const Tensor& out);

// ---- scatter_add family -------------------------------------------------
// grid[indices[i]] += values[i] (or += 1 when `values` is empty), for i32/u32
// grids. Indices at or past grid.numel() (negative i32 included) are dropped and
// added to dropped[0] (u32), which the caller zeroes. Deterministic: integer
// addition, so any order of threads gives the same grid.
UMWELT_API Event scatter_add(Context& ctx, const Tensor& indices, const Tensor& values, const Tensor& grid,
                             const Tensor& dropped);

// ---- conv3d family --------------------------------------------------------
enum class Activation { none, relu, leaky_relu };
// direct: one item per output, the plain baseline; tiled: register-tiled over
// output channels (the fast path, and what `automatic` picks).
enum class Conv3dAlgorithm { automatic, direct, tiled };

struct Conv3dOptions {
  // Per axis, in (d, h, w) order. Stride and dilation 1..255, padding 0..255 (zeros)
  // before the first element; padding_end after the last one (unset: same as padding).
  std::array<std::uint32_t, 3> stride{1, 1, 1}, padding{0, 0, 0}, dilation{1, 1, 1};
  std::optional<std::array<std::uint32_t, 3>> padding_end;
  // Grouped convolution: input channels C and output channels K split into `groups`
  // equal parts; weight is [K, C / groups, kD, kH, kW].
  std::uint32_t groups = 1;
  Activation activation = Activation::none;  // fused after the bias
  float slope = 0.01f;                       // of leaky_relu
  Conv3dAlgorithm algorithm = Conv3dAlgorithm::automatic;
};

// [N, K, OD, OH, OW] for input [N, C, D, H, W] and weight [K, C, kD, kH, kW], with
// PyTorch's rule OD = floor((D + 2 pad - dilation (kD - 1) - 1) / stride) + 1.
// Throws invalid_argument when the shapes do not fit together or the output is empty.
UMWELT_API Shape conv3d_output_shape(const Shape& input, const Shape& weight, const Conv3dOptions& options = {});
// out = activation(conv3d(input, weight) + bias), NCDHW f32, contiguous views; `bias`
// [K] may be an empty Tensor.
UMWELT_API Event conv3d(Context& ctx, const Tensor& input, const Tensor& weight, const Tensor& bias, const Tensor& out,
                        const Conv3dOptions& options = {});

// ---- pool3d family ---------------------------------------------------------
struct Pool3dOptions {
  // Per axis (d, h, w). Window 1..255, stride 1..255, dilation 1..255, padding
  // 0..255 before (padding) and after (padding_end) each axis.
  std::array<std::uint32_t, 3> kernel{2, 2, 2}, stride{2, 2, 2}, padding{0, 0, 0}, padding_end{0, 0, 0},
      dilation{1, 1, 1};
  bool ceil_mode = false;          // PyTorch/ONNX ceil_mode; floor (the default) otherwise
  bool count_include_pad = false;  // avgpool3d: divide by the full window, padding included
};
// [N, C, OD, OH, OW] for input [N, C, D, H, W] (PyTorch/ONNX output-size rule).
UMWELT_API Shape pool3d_output_shape(const Shape& input, const Pool3dOptions& options);
// Max over each window; padding never wins (it is -inf). NCDHW f32, contiguous.
UMWELT_API Event maxpool3d(Context& ctx, const Tensor& input, const Tensor& out, const Pool3dOptions& options);
// Mean over each window (of its in-bounds elements unless count_include_pad).
UMWELT_API Event avgpool3d(Context& ctx, const Tensor& input, const Tensor& out, const Pool3dOptions& options);
// Mean over all spatial positions: input [N, C, ...], out [N, C] (or [N, C, 1, ...]).
// Summed in a fixed order (docs/KERNELS.md), the same on every backend.
UMWELT_API Event global_avgpool(Context& ctx, const Tensor& input, const Tensor& out);

// ---- gemm family ------------------------------------------------------------
struct GemmOptions {
  float alpha = 1.f, beta = 1.f;  // out = act(alpha * a @ b + beta * c)
  Activation activation = Activation::none;
  float slope = 0.01f;  // of leaky_relu
};
// Matrix product, optionally batched: a [M, K] or [B, M, K], b [K, N] or [B, K, N],
// out [M, N] or [B, M, N] contiguous. a and b may be any strided views (a transpose
// is a permuted view; a batch stride of 0 broadcasts). c broadcasts to out's shape
// (e.g. a bias [N], [M, 1], a scalar [1]) or is an empty Tensor. f32. K = 0 gives
// act(beta * c). out must not overlap the inputs. Contract: docs/KERNELS.md.
UMWELT_API Event gemm(Context& ctx, const Tensor& a, const Tensor& b, const Tensor& c, const Tensor& out,
                      const GemmOptions& options = {});
// Fully connected layer: out [M, N] = act(x [M, K] @ weight [N, K]^T + bias [N]).
UMWELT_API Event dense(Context& ctx, const Tensor& x, const Tensor& weight, const Tensor& bias, const Tensor& out,
                       Activation activation = Activation::none, float slope = 0.01f);

// ---- softmax family ---------------------------------------------------------
// Softmax (or log-softmax) along dimension `axis` of a contiguous f32 tensor,
// i.e. over the middle axis of the [outer, shape[axis], inner] view. out has
// in's shape (in == out allowed). Numerically stable (the maximum is subtracted first);
// log-softmax is x - max - log(sum exp(x - max)). A NaN or +inf in a line gives a NaN line.
UMWELT_API Event softmax(Context& ctx, const Tensor& in, const Tensor& out, std::size_t axis, bool log = false);

// ---- occupancy_input family ---------------------------------------------------
// The network input from an occupancy grid (thesis 4.3.1 models, 4.3.2 input layer).
enum class OccupancyModel { binary_logodds, density, hit };
// out (f32, contiguous, same shape as the grid view) =
//   binary_logodds: clamp(logodds, -4, 4)            (grid: f32 log-odds)
//   density:        (mu - 0.5) * 2, mu = (1 + h) / (2 + h + p)  (Beta(1,1) posterior mean;
//                   hits h and passes p: u32 grids of the same shape)
//   hit:            (min(h, 1) - 0.5) * 2             (h: u32 hit counts)
// grid and passes may be strided views (a 32^3 patch of a larger grid, with a leading
// batch dim for stacked patches); `passes` is an empty Tensor except for density.
// For a network input [B, 1, D, H, W], pass out.reshape({B, D, H, W}).
UMWELT_API Event occupancy_input(Context& ctx, OccupancyModel model, const Tensor& grid, const Tensor& passes,
                                 const Tensor& out);

}  // namespace umwelt::ops
