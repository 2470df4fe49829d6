// Conformance of the resize family on every backend against the naive ONNX
// reference (tests/reference/naive.hpp, in double). Tolerances (docs/KERNELS.md):
// nearest copies an input element, exactly the reference's unless the exact
// coordinate lies within 8 eps (|c| + 1) of a rounding boundary (then either
// neighbour); linear is within M (2 sum_axes delta + 16 eps), M the largest
// neighbouring |x|.
#include <cmath>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"
#include "support/errors.hpp"

namespace umwelt::test {
namespace {

using ops::NearestRounding;
using ops::ResizeCoordinates;
using ops::ResizeMode;

constexpr ResizeCoordinates kCoords[] = {ResizeCoordinates::half_pixel, ResizeCoordinates::pytorch_half_pixel,
                                         ResizeCoordinates::align_corners, ResizeCoordinates::asymmetric,
                                         ResizeCoordinates::tf_half_pixel_for_nn};
constexpr NearestRounding kRoundings[] = {NearestRounding::round_prefer_floor, NearestRounding::round_prefer_ceil,
                                          NearestRounding::floor, NearestRounding::ceil};

struct ResizeCase {
  const char* label;
  naive::Dims input, output;
  std::array<double, 3> scales;  // 0: from the sizes
};

class Resize : public BackendTest {
 protected:
  void check(const ResizeCase& c, ResizeMode mode, ResizeCoordinates coord, NearestRounding rounding) {
    const auto x = random_floats(naive::count(c.input), 11, -4.f, 4.f);
    Tensor tx = ctx().tensor(DType::f32, c.input), to = ctx().tensor(DType::f32, c.output);
    tx.upload(x);
    ops::ResizeOptions o;
    o.mode = mode;
    o.coordinates = coord;
    o.nearest = rounding;
    o.scales = c.scales;
    ops::resize(ctx(), tx, to, o);
    const auto got = to.download<float>();
    double scales[3];
    for (int a = 0; a < 3; ++a)
      scales[a] = c.scales[a] > 0 ? c.scales[a] : double(c.output[2 + a]) / double(c.input[2 + a]);
    const auto ref = naive::resize(x, c.input, c.output, scales, mode == ResizeMode::linear,
                                   naive::ResizeCoord(int(coord)), naive::ResizeNearest(int(rounding)));
    const std::string what = std::string(c.label) + " mode " + std::to_string(int(mode)) + " coordinates " +
                             std::to_string(int(coord)) + " rounding " + std::to_string(int(rounding));
    if (mode == ResizeMode::linear) {
      EXPECT_TRUE(all_within(got, ref.out, ref.bound)) << what;
      return;
    }
    ASSERT_EQ(got.size(), ref.choices.size());
    int bad = 0;
    for (std::size_t i = 0; i < got.size() && bad < 3; ++i) {
      const auto& ch = ref.choices[i];
      if (std::find(ch.begin(), ch.end(), got[i]) == ch.end()) {
        ++bad;
        ADD_FAILURE() << what << ": element " << i << " is " << got[i] << ", the reference's " << ref.out[i];
      }
    }
  }
  void all_modes(const ResizeCase& c) {
    for (ResizeCoordinates coord : kCoords) {
      for (NearestRounding r : kRoundings) check(c, ResizeMode::nearest, coord, r);
      check(c, ResizeMode::linear, coord, NearestRounding::round_prefer_floor);
    }
  }
};

TEST_P(Resize, UpAndDownSamplingEveryModeIn2D) {
  const ResizeCase cases[] = {
      {"2-D x2 up", {2, 3, 1, 4, 5}, {2, 3, 1, 8, 10}, {1, 2, 2}},
      {"2-D x0.5 down", {1, 2, 1, 8, 6}, {1, 2, 1, 4, 3}, {1, 0.5, 0.5}},
      {"2-D non-integer scales 1.7, 0.6", {1, 2, 1, 5, 10}, {1, 2, 1, 8, 6}, {1, 1.7, 0.6}},
      {"2-D sizes 5x7 -> 7x3", {2, 1, 1, 5, 7}, {2, 1, 1, 7, 3}, {1, 0, 0}},
      {"2-D sizes 3x4 -> 8x9 (scale 8/3, 9/4)", {1, 3, 1, 3, 4}, {1, 3, 1, 8, 9}, {1, 0, 0}},
      {"2-D to one row and column", {1, 2, 1, 6, 5}, {1, 2, 1, 1, 1}, {1, 0, 0}},
      {"2-D x3 up from a single element", {1, 1, 1, 1, 1}, {1, 1, 1, 3, 3}, {1, 3, 3}},
  };
  for (const auto& c : cases) all_modes(c);
}

TEST_P(Resize, OneAndThreeSpatialDims) {
  const ResizeCase cases[] = {
      {"1-D x2.5 up", {2, 3, 1, 1, 9}, {2, 3, 1, 1, 22}, {1, 1, 2.5}},
      {"1-D sizes 13 -> 5", {1, 2, 1, 1, 13}, {1, 2, 1, 1, 5}, {1, 1, 0}},
      {"3-D x2 up (trilinear)", {1, 2, 3, 4, 3}, {1, 2, 6, 8, 6}, {2, 2, 2}},
      {"3-D mixed 0.5, 1.5, sizes", {2, 1, 6, 4, 5}, {2, 1, 3, 6, 7}, {0.5, 1.5, 0}},
  };
  for (const auto& c : cases) all_modes(c);
}

TEST_P(Resize, IntegerScalesAreExactAndRunsRepeat) {
  // x2 nearest (asymmetric, floor: PyTorch's F.interpolate nearest) repeats
  // each element; linear align_corners at the corners is the input itself.
  const naive::Dims in{1, 2, 1, 3, 4};
  const auto x = random_floats(naive::count(in), 5);
  Tensor tx = ctx().tensor(DType::f32, in), to = ctx().tensor(DType::f32, {1, 2, 1, 6, 8});
  tx.upload(x);
  ops::ResizeOptions o;
  o.coordinates = ResizeCoordinates::asymmetric;
  o.nearest = NearestRounding::floor;
  o.scales = {1, 2, 2};
  ops::resize(ctx(), tx, to, o);
  const auto got = to.download<float>();
  for (std::size_t c = 0; c < 2; ++c)
    for (std::size_t h = 0; h < 6; ++h)
      for (std::size_t w = 0; w < 8; ++w)
        ASSERT_EQ(got[(c * 6 + h) * 8 + w], x[(c * 3 + h / 2) * 4 + w / 2]) << c << "," << h << "," << w;
  o.mode = ResizeMode::linear;
  o.coordinates = ResizeCoordinates::align_corners;
  Tensor corners = ctx().tensor(DType::f32, {1, 2, 1, 7, 10});
  o.scales = {1, 0, 0};
  ops::resize(ctx(), tx, corners, o);
  const auto a = corners.download<float>();
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(a[c * 70], x[c * 12]);
    EXPECT_EQ(a[c * 70 + 9], x[c * 12 + 3]);
    EXPECT_EQ(a[c * 70 + 60], x[c * 12 + 8]);
    EXPECT_EQ(a[c * 70 + 69], x[c * 12 + 11]);
  }
  ops::resize(ctx(), tx, corners, o);
  EXPECT_TRUE(all_same(corners.download<float>(), a)) << "a second run differs";
}

TEST_P(Resize, OutputShapeAndBadArguments) {
  ops::ResizeOptions o;
  o.scales = {1, 0.6, 1.7};
  EXPECT_EQ(ops::resize_output_shape({2, 3, 4, 5, 10}, o), (Shape{2, 3, 4, 3, 17}));
  expect_invalid([&] { ops::resize_output_shape({2, 3, 5, 10}, o); }, "[N, C, D, H, W]");
  o.scales = {1, 0, 1};
  expect_invalid([&] { ops::resize_output_shape({2, 3, 4, 5, 10}, o); }, "from the sizes");
  o.scales = {1, 0.1, 1};
  expect_invalid([&] { ops::resize_output_shape({2, 3, 4, 5, 10}, o); }, "gives 0 elements");
  Tensor x = ctx().tensor(DType::f32, {1, 2, 1, 4, 4}), out = ctx().tensor(DType::f32, {1, 2, 1, 8, 8});
  o.scales = {1, 2, 2};
  ops::resize(ctx(), x, out, o);  // fine
  o.scales = {1, 2, 3};
  expect_invalid([&] { ops::resize(ctx(), x, out, o); }, "axis w must be floor");
  o.scales = {1, NAN, 2};
  expect_invalid([&] { ops::resize(ctx(), x, out, o); }, "scale of axis h");
  o.scales = {1, -1, 2};
  expect_invalid([&] { ops::resize(ctx(), x, out, o); }, "scale of axis h");
  o.scales = {0, 0, 0};
  expect_invalid([&] { ops::resize(ctx(), x, ctx().tensor(DType::f32, {1, 3, 1, 8, 8}), o); }, "N and C");
  expect_invalid([&] { ops::resize(ctx(), ctx().tensor(DType::i32, {1, 2, 1, 4, 4}), out, o); }, "dtype");
  expect_invalid([&] { ops::resize(ctx(), x.permute({0, 1, 2, 4, 3}), out, o); }, "contiguous");
  expect_invalid([&] { ops::resize(ctx(), x, ctx().tensor(DType::f32, {1, 2, 0, 8, 8}), o); }, "empty");
  o.mode = static_cast<ResizeMode>(7);
  expect_invalid([&] { ops::resize(ctx(), x, out, o); }, "unknown mode");
}

UMWELT_INSTANTIATE_BACKENDS(Resize);

}  // namespace
}  // namespace umwelt::test
