// Host side of the lrn family: argument checks and the parameter struct.
// The arithmetic: kernels/shared/umwelt_lrn.h; contract: docs/KERNELS.md.
#include "umwelt/lrn.hpp"

#include <cmath>

#include "ops_support.hpp"
#include "umwelt_lrn.h"

namespace umwelt::ops {
using namespace support;

Event lrn(Context& ctx, const Tensor& in, const Tensor& out, const LrnOptions& o) {
  const std::string name = "lrn";
  check_owner(ctx, in, name, "in");
  check_owner(ctx, out, name, "out");
  check_dtype(in, {DType::f32}, name, "in");
  check_dtype(out, {DType::f32}, name, "out");
  if (in.rank() < 2) fail(name, "in " + in.describe() + " is not [N, C, ...]");
  if (!in.is_contiguous()) fail(name, "in " + in.describe() + " must be contiguous");
  if (!out.is_contiguous() || out.shape() != in.shape())
    fail(name, "out " + out.describe() + " must be contiguous with in's shape " + to_string(in.shape()));
  // Every element reads its neighbours' channels: in place would read results.
  if (detail::Access::impl(in.buffer()) == detail::Access::impl(out.buffer()) &&
      in.offset() < out.offset() + out.numel() && out.offset() < in.offset() + in.numel())
    fail(name, "out " + out.describe() + " overlaps in " + in.describe());
  if (o.size < 1 || o.size > 65535) fail(name, "size " + std::to_string(o.size) + " is outside 1..65535");
  const std::uint32_t before = o.before.value_or((o.size - 1) / 2);
  if (before > o.size - 1)
    fail(name, "before " + std::to_string(before) + " exceeds size - 1 = " + std::to_string(o.size - 1));
  if (!(o.alpha >= 0.f) || std::isinf(o.alpha)) fail(name, "alpha " + std::to_string(o.alpha) + " must be finite and >= 0");
  if (!(o.bias > 0.f) || std::isinf(o.bias)) fail(name, "bias " + std::to_string(o.bias) + " must be finite and > 0");
  if (!std::isfinite(o.beta)) fail(name, "beta must be finite");
  if (in.numel() == 0) return {};
  std::size_t inner = 1;
  for (std::size_t d = 2; d < in.rank(); ++d) inner *= in.shape()[d];
  abi::LrnParams p{};
  p.channels = u32(in.shape()[1], name, "channel count");
  p.inner = u32(inner, name, "spatial size");
  p.before = before;
  p.after = o.size - 1 - before;
  p.in_off = u32(in.offset(), name, "offset");
  p.out_off = u32(out.offset(), name, "offset");
  p.alpha_over_size = o.alpha / static_cast<float>(o.size);
  p.bias = o.bias;
  p.beta = o.beta;
  return launch(ctx, "lrn", {&in.buffer(), &out.buffer()}, p, u32(in.numel(), name, "element count"));
}

}  // namespace umwelt::ops
