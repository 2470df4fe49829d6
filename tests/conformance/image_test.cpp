// Conformance of the image family (an 8-bit image to a normalised NCHW input) on
// every backend against the naive reference. Tolerance (docs/KERNELS.md):
// nearest is exact up to the final (v - mean) * scale, |d| <= 2 eps |v - mean| |scale|;
// linear adds the f32 position error, 2 eps ((o + 1) s + 1) pixels per axis, times
// the steepest step between neighbours (255 per pixel), and 4 eps 255 for the blend.
#include <cmath>
#include <cstring>
#include <random>

#include "reference/naive_image.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"
#include "support/errors.hpp"
#include "umwelt/image.hpp"

namespace umwelt::test {
namespace {

std::vector<std::uint8_t> random_bytes(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(0, 255);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(d(rng));
  return v;
}

class Image : public BackendTest {
 protected:
  // Runs one case from a tensor that holds the image after `pad_bytes` of other data.
  void check(const naive::ImageCase& c, std::uint32_t pad_bytes = 0) {
    // The image's bytes end with its last pixel: the last row has no padding after it.
    const auto bytes = random_bytes(std::size_t(c.stride) * (c.height - 1) + std::size_t(c.width) * c.channels,
                                    c.width * 7 + c.out_w);
    ops::ImageLayout l{c.width, c.height, c.channels, c.stride, pad_bytes};
    std::vector<std::uint32_t> words(ops::image_words(l), 0xdeadbeefu);
    std::memcpy(reinterpret_cast<std::uint8_t*>(words.data()) + pad_bytes, bytes.data(), bytes.size());
    Tensor src = ctx().tensor(DType::u32, {words.size()});
    src.upload(words);
    Tensor out = ctx().tensor(DType::f32, {1, 3, c.out_h, c.out_w});
    ops::ImageInputOptions o;
    o.source_channel = c.map;
    o.mean = c.mean;
    o.scale = c.scale;
    o.resize = c.linear ? ops::ImageResize::linear : ops::ImageResize::nearest;
    ops::image_input(ctx(), src, l, out, o);
    const auto want = naive::image_input(bytes, c);
    std::vector<double> bound(want.size());
    for (std::uint32_t ch = 0; ch < 3; ++ch)
      for (std::uint32_t y = 0; y < c.out_h; ++y)
        for (std::uint32_t x = 0; x < c.out_w; ++x) {
          const std::size_t i = (std::size_t(ch) * c.out_h + y) * c.out_w + x;
          const double s = std::fabs(c.scale[ch]);
          double b = 2 * kEps32 * std::fabs(want[i]);  // = 2 eps |v - mean| |scale|
          if (c.linear) {
            const double sx = double(c.width) / c.out_w, sy = double(c.height) / c.out_h;
            const double pos = 2 * kEps32 * ((x + 1) * sx + 1) + 2 * kEps32 * ((y + 1) * sy + 1);
            b += (255 * pos + 4 * kEps32 * 255) * s;
          }
          bound[i] = b;
        }
    EXPECT_TRUE(all_within(out.download<float>(), want, bound))
        << c.width << "x" << c.height << "x" << c.channels << " -> " << c.out_w << "x" << c.out_h
        << (c.linear ? " linear" : " nearest");
  }
};

const std::array<float, 3> kImageNetMean{123.675f, 116.28f, 103.53f};
const std::array<float, 3> kImageNetScale{1 / 58.395f, 1 / 57.12f, 1 / 57.375f};

TEST_P(Image, BgrToRgbResizedBothWays) {
  for (bool linear : {false, true}) {
    check({640, 480, 3, 640 * 3, 300, 300, linear, {2, 1, 0}, kImageNetMean, kImageNetScale});  // down, anisotropic
    check({61, 47, 3, 61 * 3 + 5, 128, 96, linear, {2, 1, 0}, {0, 0, 0}, {1, 1, 1}});            // up, padded rows
    check({33, 20, 3, 33 * 3, 33, 20, linear, {0, 1, 2}, {10, 20, 30}, {-0.5f, 2, 0.25f}});       // same size
  }
}

TEST_P(Image, GreyAndFourChannelSourcesAtAnOffset) {
  check({50, 30, 1, 52, 25, 15, true, {0, 0, 0}, {127.5f, 127.5f, 127.5f}, {1 / 127.5f, 1 / 127.5f, 1 / 127.5f}}, 3);
  check({40, 24, 4, 160, 17, 31, true, {2, 1, 0}, {0, 0, 0}, {1 / 255.f, 1 / 255.f, 1 / 255.f}}, 6);
  check({40, 24, 4, 160, 17, 31, false, {3, 3, 0}, {0, 0, 0}, {1, 1, 1}}, 1);
}

TEST_P(Image, SinglePixelSourceFillsTheOutput) {
  check({1, 1, 3, 3, 7, 5, true, {2, 1, 0}, {0, 0, 0}, {1, 1, 1}});
  check({1, 1, 3, 3, 7, 5, false, {2, 1, 0}, {0, 0, 0}, {1, 1, 1}});
}

TEST_P(Image, BadArgumentsNameTheCause) {
  Tensor src = ctx().tensor(DType::u32, {100});
  Tensor out = ctx().tensor(DType::f32, {1, 3, 8, 8});
  expect_invalid([&] { ops::image_input(ctx(), src, {20, 20, 3}, out); }, "spans 1200 bytes");
  expect_invalid([&] { ops::image_input(ctx(), src, {10, 10, 2}, out); }, "must be 1, 3 or 4");
  expect_invalid([&] { ops::image_input(ctx(), src, {10, 0, 3}, out); }, "is empty");
  expect_invalid([&] { ops::image_input(ctx(), src, {10, 4, 3, 20}, out); }, "shorter than a row");
  expect_invalid([&] { ops::image_input(ctx(), src, {10, 10, 1}, out); }, "reads source channel 2");
  Tensor wrong = ctx().tensor(DType::f32, {2, 3, 8, 8});
  expect_invalid([&] { ops::image_input(ctx(), src, {10, 10, 3}, wrong); }, "must be [3, H, W] or [1, 3, H, W]");
  Tensor floats = ctx().tensor(DType::f32, {100});
  expect_invalid([&] { ops::image_input(ctx(), floats, {10, 10, 3}, out); }, "unsupported dtype");
}

}  // namespace

UMWELT_INSTANTIATE_BACKENDS(Image);

}  // namespace umwelt::test
