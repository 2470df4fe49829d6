// Host side of the image family: check the layout against the source tensor and
// the output's shape, then one launch over the output's elements.
#include <limits>
#include <string>

#include "ops_support.hpp"
#include "umwelt/image.hpp"
#include "umwelt_image.h"

namespace umwelt::ops {
namespace {
using support::fail;

std::uint32_t stride_of(const ImageLayout& l) { return l.row_stride ? l.row_stride : l.width * l.channels; }

// The bytes the layout spans, from byte 0 of the tensor.
std::uint64_t span(const ImageLayout& l) {
  return std::uint64_t(l.byte_offset) + std::uint64_t(stride_of(l)) * (l.height - 1) + std::uint64_t(l.width) * l.channels;
}
}  // namespace

std::size_t image_words(const ImageLayout& layout) {
  if (layout.width == 0 || layout.height == 0) return 0;
  return static_cast<std::size_t>((span(layout) + 3) / 4);
}

Event image_input(Context& ctx, const Tensor& src, const ImageLayout& l, const Tensor& out,
                  const ImageInputOptions& o) {
  const std::string name = "image_input";
  support::check_owner(ctx, src, name, "src");
  support::check_owner(ctx, out, name, "out");
  support::check_dtype(src, {DType::u32}, name, "src");
  support::check_dtype(out, {DType::f32}, name, "out");
  if (!src.is_contiguous()) fail(name, "src " + src.describe() + " must be contiguous");
  if (!out.is_contiguous()) fail(name, "out " + out.describe() + " must be contiguous");
  if (l.width == 0 || l.height == 0)
    fail(name, "image of " + std::to_string(l.width) + " x " + std::to_string(l.height) + " pixels is empty");
  if (l.channels != 1 && l.channels != 3 && l.channels != 4)
    fail(name, "image channels " + std::to_string(l.channels) + " must be 1, 3 or 4 bytes per pixel");
  if (l.width > 65535 || l.height > 65535)
    fail(name, "image of " + std::to_string(l.width) + " x " + std::to_string(l.height) + " exceeds 65535 pixels a side");
  if (l.row_stride != 0 && l.row_stride < l.width * l.channels)
    fail(name, "row stride " + std::to_string(l.row_stride) + " bytes is shorter than a row of " +
                   std::to_string(l.width * l.channels) + " bytes");
  for (std::size_t c = 0; c < 3; ++c)
    if (o.source_channel[c] >= l.channels)
      fail(name, "output channel " + std::to_string(c) + " reads source channel " +
                     std::to_string(o.source_channel[c]) + " of a " + std::to_string(l.channels) + "-channel image");
  const std::uint64_t bytes = std::uint64_t(src.numel()) * 4;
  if (span(l) > bytes)
    fail(name, "the image spans " + std::to_string(span(l)) + " bytes but src " + src.describe() + " holds " +
                   std::to_string(bytes));
  const Shape& s = out.shape();
  const bool ok = (s.size() == 3 && s[0] == 3) || (s.size() == 4 && s[0] == 1 && s[1] == 3);
  if (!ok) fail(name, "out " + out.describe() + " must be [3, H, W] or [1, 3, H, W]");
  const std::size_t h = s[s.size() - 2], w = s[s.size() - 1];
  if (h > 65535 || w > 65535) fail(name, "out " + out.describe() + " exceeds 65535 pixels a side");

  abi::ImageInputParams p{};
  p.src_w = l.width;
  p.src_h = l.height;
  p.src_stride = stride_of(l);
  p.src_channels = l.channels;
  p.src_off = support::u32(std::uint64_t(src.offset()) * 4 + l.byte_offset, name, "source byte offset");
  p.dst_w = static_cast<std::uint32_t>(w);
  p.dst_h = static_cast<std::uint32_t>(h);
  p.out_off = support::u32(out.offset(), name, "out offset");
  p.mode = o.resize == ImageResize::nearest ? UMW_IMAGE_NEAREST : UMW_IMAGE_LINEAR;
  p.map0 = o.source_channel[0];
  p.map1 = o.source_channel[1];
  p.map2 = o.source_channel[2];
  p.mean0 = o.mean[0];
  p.mean1 = o.mean[1];
  p.mean2 = o.mean[2];
  p.scale0 = o.scale[0];
  p.scale1 = o.scale[1];
  p.scale2 = o.scale[2];
  p.sx = static_cast<float>(double(l.width) / double(w));
  p.sy = static_cast<float>(double(l.height) / double(h));
  if (std::uint64_t(src.offset()) * 4 + span(l) > std::numeric_limits<std::uint32_t>::max())
    fail(name, "the image's last byte lies past the 2^32 bytes a kernel indexes");
  return support::launch(ctx, "image_input", {&src.buffer(), &out.buffer()}, p,
                         support::u32(out.numel(), name, "output count"));
}

}  // namespace umwelt::ops
