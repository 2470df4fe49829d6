#pragma once
// The lrn kernel family: local response normalisation across channels (ONNX
// LRN, PyTorch nn.LocalResponseNorm, AlexNet / GoogLeNet style).
// Contract and tolerance: docs/KERNELS.md ("lrn").
#include <cstdint>
#include <optional>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

struct LrnOptions {
  std::uint32_t size = 5;  // channels in the window, 1..65535
  float alpha = 1e-4f;     // >= 0
  float beta = 0.75f;      // finite
  float bias = 1.f;        // > 0 (with alpha >= 0 the base of the power stays positive)
  // Channels of the window before channel c (the rest, size - 1 - before, after it).
  // Unset: ONNX's floor((size - 1) / 2). PyTorch puts size / 2 before, which
  // differs for even sizes only.
  std::optional<std::uint32_t> before;
};

// out[n, c, s...] = in[n, c, s...] / (bias + alpha / size * sum of in[n, k, s...]^2
// over k in [c - before, c + after] inside [0, C))^beta.
// in and out: contiguous f32 of one shape [N, C, spatial...] (rank >= 2), not overlapping.
UMWELT_API Event lrn(Context& ctx, const Tensor& in, const Tensor& out, const LrnOptions& options = {});

}  // namespace umwelt::ops
