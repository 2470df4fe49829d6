// The resize kernel call: checks, the per-axis scale as ONNX computes it, and
// the launch (one item per output element).
#include <algorithm>
#include <cmath>

#include "ops_support.hpp"
#include "umwelt/resize.hpp"
#include "umwelt_resize.h"

namespace umwelt::ops {
namespace {
using namespace support;  // fail, u32, check_owner, check_dtype, launch
const char* const kAxis[3] = {"d", "h", "w"};

void check_scale(double s, std::size_t a) {
  if (!(std::isfinite(s) && s >= 0))
    fail("resize", "scale of axis " + std::string(kAxis[a]) + " = " + std::to_string(s) + " must be finite and > 0 (or 0: from the sizes)");
}
}  // namespace

Shape resize_output_shape(const Shape& input, const ResizeOptions& o) {
  if (input.size() != 5) fail("resize", "input " + to_string(input) + " is not [N, C, D, H, W]");
  Shape out = input;
  for (std::size_t a = 0; a < 3; ++a) {
    check_scale(o.scales[a], a);
    if (o.scales[a] == 0) fail("resize", "scale of axis " + std::string(kAxis[a]) + " is 0 (from the sizes): no output size to infer");
    const double n = std::floor(double(input[2 + a]) * o.scales[a]);
    if (n < 1 || n > 4294967295.0)
      fail("resize", "scale " + std::to_string(o.scales[a]) + " of axis " + kAxis[a] + " gives " +
                         std::to_string(static_cast<long long>(std::min(n, 1e18))) + " elements from " +
                         std::to_string(input[2 + a]));
    out[2 + a] = static_cast<std::size_t>(n);
  }
  return out;
}

Event resize(Context& ctx, const Tensor& input, const Tensor& out, const ResizeOptions& o) {
  const std::string name = "resize";
  check_owner(ctx, input, name, "input");
  check_owner(ctx, out, name, "out");
  check_dtype(input, {DType::f32}, name, "input");
  check_dtype(out, {DType::f32}, name, "out");
  if (!input.is_contiguous()) fail(name, "input " + input.describe() + " must be contiguous");
  if (!out.is_contiguous()) fail(name, "out " + out.describe() + " must be contiguous");
  const Shape& is = input.shape();
  const Shape& os = out.shape();
  if (is.size() != 5) fail(name, "input " + input.describe() + " is not [N, C, D, H, W]");
  if (os.size() != 5 || os[0] != is[0] || os[1] != is[1])
    fail(name, "out " + out.describe() + " must be [N, C, OD, OH, OW] with input's N and C " + to_string(is));
  if (static_cast<std::uint32_t>(o.mode) > 1) fail(name, "unknown mode");
  if (static_cast<std::uint32_t>(o.coordinates) > 4) fail(name, "unknown coordinate transformation");
  if (static_cast<std::uint32_t>(o.nearest) > 3) fail(name, "unknown nearest rounding");
  abi::ResizeParams p{};
  p.mode = static_cast<std::uint32_t>(o.mode) | static_cast<std::uint32_t>(o.coordinates) << 4 |
           static_cast<std::uint32_t>(o.nearest) << 8;
  std::uint32_t* in_len[3] = {&p.in_d, &p.in_h, &p.in_w};
  std::uint32_t* out_len[3] = {&p.out_d, &p.out_h, &p.out_w};
  float* scale[3] = {&p.scale_d, &p.scale_h, &p.scale_w};
  float* span[3] = {&p.span_d, &p.span_h, &p.span_w};
  for (std::size_t a = 0; a < 3; ++a) {
    const std::size_t in = is[2 + a], on = os[2 + a];
    if (in == 0 || on == 0) fail(name, "axis " + std::string(kAxis[a]) + " is empty (input " + input.describe() +
                                           ", out " + out.describe() + ")");
    // The coordinates are exact integers in f32 only up to 2^24.
    if (in > (1u << 24) || on > (1u << 24))
      fail(name, "axis " + std::string(kAxis[a]) + " is longer than 2^24 elements");
    check_scale(o.scales[a], a);
    double s = o.scales[a];
    if (s == 0) {
      s = double(on) / double(in);  // ONNX: the scale of `sizes` is output / input
    } else if (std::floor(double(in) * s) != double(on)) {
      fail(name, "out " + out.describe() + ": axis " + kAxis[a] + " must be floor(" + std::to_string(in) + " * " +
                     std::to_string(s) + ") = " + std::to_string(std::floor(double(in) * s)));
    }
    *in_len[a] = static_cast<std::uint32_t>(in);
    *out_len[a] = static_cast<std::uint32_t>(on);
    *scale[a] = static_cast<float>(s);
    *span[a] = static_cast<float>(s * double(in) - 1.0);  // ONNX's resized length (scale * in) - 1
  }
  u32(input.numel(), name, "input element count");
  p.in_off = u32(input.offset(), name, "offset");
  p.out_off = u32(out.offset(), name, "offset");
  return launch(ctx, "resize", {&input.buffer(), &out.buffer()}, p, u32(out.numel(), name, "output count"));
}

}  // namespace umwelt::ops
