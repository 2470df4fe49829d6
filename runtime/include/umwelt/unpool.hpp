#pragma once
// The unpool kernel family: max pooling that also returns where each maximum
// came from, and max unpooling, which puts values back at such indices
// (PyTorch max_pool*d(return_indices=True) / max_unpool*d, ONNX MaxPool's
// Indices output and MaxUnpool). Contract: docs/KERNELS.md, "unpool".
#include <cstdint>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/ops.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

// How maxpool3d_indices numbers input elements. Both count over the whole
// input tensor: plane (n, c) starts at (n * C + c) * D * H * W.
enum class IndexOrder {
  row_major,     // ((n*C + c)*D + d)*H*W + h*W + w (PyTorch plus the plane offset; ONNX storage_order 0)
  column_major,  // plane + (w*H + h)*D + d (ONNX storage_order 1)
};

// maxpool3d (same geometry, options and output shape; NCDHW f32, contiguous)
// that also writes to `indices` (u32, out's shape) the flat input index of each
// maximum. The first maximum of a window wins, and a NaN replaces any value
// (the last NaN of a window wins), as in PyTorch's CPU max_pool; a window of
// only -inf names its first in-bounds tap, one without in-bounds taps gives
// -inf and 0xffffffff. Exact. `out` may be an empty Tensor: only the indices
// are written.
UMWELT_API Event maxpool3d_indices(Context& ctx, const Tensor& input, const Tensor& out, const Tensor& indices,
                                   const Pool3dOptions& options, IndexOrder order = IndexOrder::row_major);

// The unpooled shape ONNX MaxUnpool and PyTorch give without an explicit one:
// per spatial axis (in - 1) * stride - padding - padding_end + kernel (dilation
// must be 1). `input` is [N, C, D, H, W].
UMWELT_API Shape max_unpool3d_output_shape(const Shape& input, const Pool3dOptions& options);

// out = 0 except out[indices[j]] = input[j] (flat over all of out, row-major),
// for f32 `input`, u32 `indices` of one shape and f32 `out` of the same rank with
// the same leading two dims (N, C); all contiguous, `out` overlapping neither.
// When several j name one element the last (largest j) wins, as a sequential
// loop would; indices >= out.numel() are skipped. Deterministic on every backend.
// `index_shape` (default: out's shape): the shape the indices count in, of out's
// rank and [N, C], placed at out's origin (ONNX MaxUnpool with an output_shape:
// indices of the default unpooled shape, the result zero-padded at the end of
// each axis); indices past it, or whose position lies outside out, are skipped.
// At most 3 spatial dims.
UMWELT_API Event max_unpool3d(Context& ctx, const Tensor& input, const Tensor& indices, const Tensor& out,
                              const Shape& index_shape = {});

}  // namespace umwelt::ops
