#pragma once
// The image family: an 8-bit camera image (BGR, RGB, BGRA, RGBA or grey, as
// OpenCV's cv::Mat holds it) to a normalised NCHW f32 network input in one
// kernel: channel order, resize to the network's input size, mean and scale.
// A frame thus goes from host bytes to the network with one upload.
// Contract: docs/KERNELS.md ("image").
#include <array>
#include <cstdint>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

// Where the bytes of an image lie in a u32 tensor (little-endian bytes).
struct ImageLayout {
  std::uint32_t width = 0, height = 0;
  std::uint32_t channels = 3;     // bytes per pixel: 1, 3 or 4
  std::uint32_t row_stride = 0;   // bytes from one row to the next; 0: width * channels
  std::uint32_t byte_offset = 0;  // first byte of the image in the tensor
};

enum class ImageResize { nearest, linear };  // OpenCV's INTER_NEAREST / INTER_LINEAR

struct ImageInputOptions {
  // Output channel c reads source channel source_channel[c] (BGR source to an RGB
  // network: {2, 1, 0}; grey: {0, 0, 0}).
  std::array<std::uint32_t, 3> source_channel{2, 1, 0};
  // out = (pixel - mean) * scale, the pixel in 0..255 (ImageNet's statistics:
  // mean {123.675, 116.28, 103.53}, scale 1 / {58.395, 57.12, 57.375}).
  std::array<float, 3> mean{0.f, 0.f, 0.f}, scale{1.f / 255.f, 1.f / 255.f, 1.f / 255.f};
  ImageResize resize = ImageResize::linear;
};

// The number of u32 words that hold the image's bytes (what to allocate).
UMWELT_API std::size_t image_words(const ImageLayout& layout);

// out: contiguous f32 [3, H, W] or [1, 3, H, W] (H, W: the network's input;
// the image is resized to it). src: u32, holding the layout's bytes.
UMWELT_API Event image_input(Context& ctx, const Tensor& src, const ImageLayout& layout, const Tensor& out,
                             const ImageInputOptions& options = {});

}  // namespace umwelt::ops
