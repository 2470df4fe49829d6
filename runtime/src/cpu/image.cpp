// CPU implementation of the image family: the ABI's scalar arithmetic per output
// element, rows in parallel.
#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_image.h"

namespace umwelt::detail::cpu {

void image_input(const CpuCall& c) {
  namespace abi = umwelt::abi;
  const auto& p = params<abi::ImageInputParams>(c);
  const auto* src = buffer<const std::uint32_t>(c, 0);
  auto* out = buffer<float>(c, 1);
  auto fetch = [&](std::uint32_t y, std::uint32_t x, std::uint32_t ch) {
    const std::uint32_t b = p.src_off + y * p.src_stride + x * p.src_channels + ch;
    return static_cast<float>(abi::umw_image_byte(src[b >> 2], b));
  };
  parallel_range(c.begin, c.end, 4096, [&](std::uint32_t b, std::uint32_t e) {
    const std::uint32_t plane = p.dst_w * p.dst_h;
    for (std::uint32_t i = b; i < e; ++i) {
      const std::uint32_t ch = i / plane, y = (i % plane) / p.dst_w, x = i % p.dst_w;
      const std::uint32_t s = ch == 0 ? p.map0 : (ch == 1 ? p.map1 : p.map2);
      float v;
      if (p.mode == UMW_IMAGE_NEAREST) {
        v = fetch(abi::umw_image_nearest(y, p.src_h, p.dst_h), abi::umw_image_nearest(x, p.src_w, p.dst_w), s);
      } else {
        const float fy = abi::umw_image_position(y, p.sy), fx = abi::umw_image_position(x, p.sx);
        const std::uint32_t y0 = abi::umw_image_lower(fy, p.src_h), x0 = abi::umw_image_lower(fx, p.src_w);
        const std::uint32_t y1 = abi::umw_image_upper(y0, p.src_h), x1 = abi::umw_image_upper(x0, p.src_w);
        v = abi::umw_image_blend(fetch(y0, x0, s), fetch(y0, x1, s), fetch(y1, x0, s), fetch(y1, x1, s),
                                 abi::umw_image_weight(fx, x0, p.src_w), abi::umw_image_weight(fy, y0, p.src_h));
      }
      const float mean = ch == 0 ? p.mean0 : (ch == 1 ? p.mean1 : p.mean2);
      const float scale = ch == 0 ? p.scale0 : (ch == 1 ? p.scale1 : p.scale2);
      out[p.out_off + i] = (v - mean) * scale;
    }
  });
}

}  // namespace umwelt::detail::cpu
