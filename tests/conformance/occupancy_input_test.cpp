// Conformance of occupancy_input on every backend against the naive
// reference: patches sliced from a larger grid (strided views, with and
// without a batch dim of stacked patches) for each occupancy model.
// Tolerances (docs/KERNELS.md): binary_logodds and hit exact; density
// |d| <= eps (h + p + |h - p|) / (h + p + 2) + 8 eps |out|.
#include <cmath>
#include <limits>
#include <random>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {
using ops::OccupancyModel;

std::vector<std::uint32_t> random_counts(std::size_t n, std::uint32_t seed, std::uint32_t hi) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> d(0, hi);
  std::vector<std::uint32_t> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

class OccupancyInput : public BackendTest {
 protected:
  // A grid of `full` voxels and the patch view [z0.., y0.., x0..) of size `patch`.
  struct Patch {
    naive::Dims full, origin, patch;
    std::vector<std::size_t> strides() const { return {full[1] * full[2], full[2], 1}; }
    std::size_t offset() const { return (origin[0] * full[1] + origin[1]) * full[2] + origin[2]; }
  };

  void check_patch(const Patch& pc, OccupancyModel model, std::uint32_t max_count) {
    const std::size_t n = naive::count(pc.full);
    auto hits = random_counts(n, 71, max_count), passes = random_counts(n, 72, max_count);
    auto logodds = random_floats(n, 73, -6.f, 6.f);
    Tensor grid = model == OccupancyModel::binary_logodds ? ctx().tensor(DType::f32, pc.full) : ctx().tensor(DType::u32, pc.full);
    Tensor pass = ctx().tensor(DType::u32, pc.full);
    if (model == OccupancyModel::binary_logodds) grid.upload(logodds);
    else grid.upload(hits);
    pass.upload(passes);
    const Tensor gv(grid.buffer(), grid.dtype(), pc.patch, pc.strides(), pc.offset());
    const Tensor pv(pass.buffer(), DType::u32, pc.patch, pc.strides(), pc.offset());
    Tensor out = ctx().tensor(DType::f32, pc.patch);
    ops::occupancy_input(ctx(), model, gv, model == OccupancyModel::density ? pv : Tensor(), out);
    const auto h = naive::gather(hits, pc.patch, pc.strides(), pc.offset());
    const auto q = naive::gather(passes, pc.patch, pc.strides(), pc.offset());
    const auto l = naive::gather(logodds, pc.patch, pc.strides(), pc.offset());
    std::vector<double> want(h.size()), bound(h.size(), 0.0);
    for (std::size_t i = 0; i < h.size(); ++i) {
      if (model == OccupancyModel::binary_logodds) want[i] = naive::occupancy_logodds(l[i]);
      if (model == OccupancyModel::hit) want[i] = naive::occupancy_hit(h[i]);
      if (model == OccupancyModel::density) {
        want[i] = naive::occupancy_density(h[i], q[i]);
        const double hs = h[i], ps = q[i];
        bound[i] = kEps32 * (hs + ps + std::fabs(hs - ps)) / (hs + ps + 2) + 8 * kEps32 * std::fabs(want[i]);
      }
    }
    EXPECT_TRUE(all_within(out.download<float>(), want, bound))
        << "model " << static_cast<int>(model) << " patch " << to_string(pc.patch) << " of " << to_string(pc.full);
  }
};

TEST_P(OccupancyInput, PatchesOfALargerGridForEveryModel) {
  const Patch patches[] = {
      {{40, 36, 50}, {3, 1, 7}, {32, 32, 32}},  // a VoxNet 32^3 patch
      {{24, 24, 24}, {0, 0, 0}, {24, 24, 24}},  // the whole grid (contiguous)
      {{9, 8, 7}, {2, 3, 1}, {5, 1, 6}},        // odd, with a unit dim
  };
  for (const auto& pc : patches)
    for (auto model : {OccupancyModel::binary_logodds, OccupancyModel::density, OccupancyModel::hit}) {
      check_patch(pc, model, 3);           // small counts: exact conversions
      check_patch(pc, model, 0xffffffffu);  // counts past 2^24 round on conversion
    }
}

TEST_P(OccupancyInput, StackedPatchesWithABatchDim) {
  // Four 8^3 patches at z = 0, 5, 10, 15 of a [32, 20, 24] grid, as one [4, 8, 8, 8] view.
  const naive::Dims full = {32, 20, 24}, view = {4, 8, 8, 8};
  const std::vector<std::size_t> strides = {5 * 20 * 24, 20 * 24, 24, 1};
  const std::size_t offset = (0 * 20 + 2) * 24 + 3;
  auto hits = random_counts(naive::count(full), 81, 5), passes = random_counts(naive::count(full), 82, 5);
  Tensor h = ctx().tensor(DType::u32, full), p = ctx().tensor(DType::u32, full);
  h.upload(hits);
  p.upload(passes);
  Tensor out = ctx().tensor(DType::f32, view);
  ops::occupancy_input(ctx(), OccupancyModel::density, Tensor(h.buffer(), DType::u32, view, strides, offset),
                       Tensor(p.buffer(), DType::u32, view, strides, offset), out);
  const auto hv = naive::gather(hits, view, strides, offset), pv = naive::gather(passes, view, strides, offset);
  std::vector<double> want(hv.size()), bound(hv.size());
  for (std::size_t i = 0; i < hv.size(); ++i) {
    want[i] = naive::occupancy_density(hv[i], pv[i]);
    bound[i] = 8 * kEps32 * std::fabs(want[i]);  // small counts convert exactly
  }
  EXPECT_TRUE(all_within(out.download<float>(), want, bound));
  // The network's [B, 1, D, H, W] input is the same memory: write through a reshaped view.
  Tensor net_in = ctx().tensor(DType::f32, {4, 1, 8, 8, 8});
  ops::occupancy_input(ctx(), OccupancyModel::hit, Tensor(h.buffer(), DType::u32, view, strides, offset), Tensor(),
                       net_in.reshape({4, 8, 8, 8}));
  const auto got = net_in.download<float>();
  for (std::size_t i = 0; i < hv.size(); ++i) ASSERT_EQ(got[i], hv[i] > 0 ? 1.f : -1.f) << i;
}

TEST_P(OccupancyInput, SpecialValues) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  Tensor l = ctx().tensor(DType::f32, {7}), out = ctx().tensor(DType::f32, {7});
  l.upload(std::vector<float>{-inf, inf, nan, -4.f, 4.f, 3.5f, -0.f});
  ops::occupancy_input(ctx(), OccupancyModel::binary_logodds, l, Tensor(), out);
  EXPECT_TRUE(all_same(out.download<float>(), {-4.f, 4.f, nan, -4.f, 4.f, 3.5f, -0.f}));
  Tensor h = ctx().tensor(DType::u32, {5}), p = ctx().tensor(DType::u32, {5}), o5 = ctx().tensor(DType::f32, {5});
  h.upload(std::vector<std::uint32_t>{0, 1, 0, 7, 0xffffffffu});
  p.upload(std::vector<std::uint32_t>{0, 1, 2, 0, 0xffffffffu});
  ops::occupancy_input(ctx(), OccupancyModel::density, h, p, o5);
  // Unobserved: mu = 0.5 -> 0; equal evidence -> 0; (0 - 2) / 4; (7 - 0) / 9.
  const auto d = o5.download<float>();
  EXPECT_EQ(d[0], 0.f);
  EXPECT_EQ(d[1], 0.f);
  EXPECT_EQ(d[2], -0.5f);
  EXPECT_NEAR(d[3], 7.0 / 9.0, 5 * kEps32);
  EXPECT_EQ(d[4], 0.f);
  ops::occupancy_input(ctx(), OccupancyModel::hit, h, Tensor(), o5);
  EXPECT_TRUE(all_same(o5.download<float>(), {-1.f, 1.f, -1.f, 1.f, 1.f}));
}

TEST_P(OccupancyInput, RejectsBadArguments) {
  auto expect_invalid = [](auto&& f, const char* needle) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one mentioning `" << needle << "`";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  Tensor f = ctx().tensor(DType::f32, {4, 4}), u = ctx().tensor(DType::u32, {4, 4}), out = ctx().tensor(DType::f32, {4, 4});
  Tensor small = ctx().tensor(DType::u32, {2, 4}), big_out = ctx().tensor(DType::f32, {8, 4});
  expect_invalid([&] { ops::occupancy_input(ctx(), OccupancyModel::binary_logodds, u, Tensor(), out); }, "log-odds");
  expect_invalid([&] { ops::occupancy_input(ctx(), OccupancyModel::hit, f, Tensor(), out); }, "hit counts");
  expect_invalid([&] { ops::occupancy_input(ctx(), OccupancyModel::density, u, Tensor(), out); }, "passes must be given");
  expect_invalid([&] { ops::occupancy_input(ctx(), OccupancyModel::density, u, small, out); }, "passes");
  expect_invalid([&] { ops::occupancy_input(ctx(), OccupancyModel::hit, u, u, out); }, "only by the density model");
  expect_invalid([&] { ops::occupancy_input(ctx(), OccupancyModel::hit, u, Tensor(), big_out); }, "grid's shape");
  expect_invalid([&] { ops::occupancy_input(ctx(), OccupancyModel::hit, u, Tensor(), u); }, "out");
  expect_invalid([&] { ops::occupancy_input(ctx(), OccupancyModel::hit, u, Tensor(), out.permute({1, 0})); }, "contiguous");
}

UMWELT_INSTANTIATE_BACKENDS(OccupancyInput);

}  // namespace
}  // namespace umwelt::test
