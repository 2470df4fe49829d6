// Parity of ops::maxpool3d_indices and ops::max_unpool3d with libtorch's
// max_pool2d/3d_with_indices and max_unpool2d/3d on every backend, on seeded
// random shapes (strides, dilations, symmetric padding, ceil mode, batch 1 and
// 3) and data with ties and NaNs. PyTorch's indices count inside each (n, c)
// plane; umwelt's over the whole tensor, so the plane offset is added before
// comparing. Values and indices must be equal (both exact).
//
// Without libtorch the tests skip, and fail under UMWELT_REQUIRE_PEERS=1 (CI).
#include <cmath>
#include <limits>
#include <random>

#include "support/backends.hpp"
#include "support/compare.hpp"
#include "umwelt/unpool.hpp"

#if UMWELT_HAVE_LIBTORCH
#include <torch/types.h>
#endif

namespace umwelt::test {
namespace {

struct Case {
  Shape input;  // [N, C, D, H, W]; D = 1 for the 2-D cases
  ops::Pool3dOptions options;
  bool two_d = false;
  std::string describe() const {
    const auto& o = options;
    auto a3 = [](const std::array<std::uint32_t, 3>& v) {
      return std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]);
    };
    return std::string(two_d ? "2-D " : "3-D ") + "input " + to_string(input) + " kernel " + a3(o.kernel) +
           " stride " + a3(o.stride) + " pad " + a3(o.padding) + " dilation " + a3(o.dilation) +
           (o.ceil_mode ? " ceil" : "");
  }
};

// A random case PyTorch accepts: padding at most half the kernel, a window that fits.
Case random_case(std::mt19937& gen, bool two_d) {
  auto pick = [&](std::uint32_t lo, std::uint32_t hi) { return std::uniform_int_distribution<std::uint32_t>(lo, hi)(gen); };
  for (;;) {
    Case c;
    c.two_d = two_d;
    c.input = {pick(1, 2) == 1 ? 1u : 3u, pick(1, 3), two_d ? 1 : pick(1, 7), pick(1, 9), pick(1, 10)};
    auto& o = c.options;
    bool fits = true;
    for (int a = 0; a < 3; ++a) {
      const bool unit = two_d && a == 0;
      o.kernel[a] = unit ? 1 : pick(1, 3);
      o.stride[a] = unit ? 1 : pick(1, 3);
      o.dilation[a] = unit ? 1 : pick(1, 2);
      o.padding[a] = unit ? 0 : pick(0, o.kernel[a] / 2);
      o.padding_end[a] = o.padding[a];
      fits = fits && c.input[2 + a] + 2 * o.padding[a] >= o.dilation[a] * (o.kernel[a] - 1) + 1;
    }
    o.ceil_mode = pick(0, 1) == 1;
    if (fits) return c;
  }
}

#if UMWELT_HAVE_LIBTORCH
torch::Tensor to_torch(const std::vector<float>& v, const Shape& s) {
  std::vector<std::int64_t> sizes(s.begin(), s.end());
  return torch::from_blob(const_cast<float*>(v.data()), sizes, torch::kFloat32).clone();
}
std::vector<std::int64_t> axes(const std::array<std::uint32_t, 3>& v, bool two_d) {
  if (two_d) return {v[1], v[2]};
  return {v[0], v[1], v[2]};
}
#endif

class UnpoolLibtorch : public BackendTest {
 protected:
  void SetUp() override {
#if !UMWELT_HAVE_LIBTORCH
    if (peers_required()) FAIL() << "UMWELT_REQUIRE_PEERS=1 but this build has no libtorch (install libtorch-dev)";
    GTEST_SKIP() << "libtorch not found at configure time (install libtorch-dev)";
#endif
  }

  void check(const Case& c, std::uint32_t seed) {
#if UMWELT_HAVE_LIBTORCH
    torch::NoGradGuard no_grad;
    const auto& o = c.options;
    const Shape os = ops::pool3d_output_shape(c.input, o);
    std::size_t nx = 1;
    for (auto v : c.input) nx *= v;
    // Four levels (ties in most windows) and a few NaNs.
    std::mt19937 gen(seed);
    std::vector<float> x(nx);
    for (auto& v : x) {
      const int r = std::uniform_int_distribution<int>(0, 40)(gen);
      v = r == 0 ? std::numeric_limits<float>::quiet_NaN() : float(r % 4);
    }
    Tensor tx = ctx().tensor(DType::f32, c.input), to = ctx().tensor(DType::f32, os);
    Tensor ti = ctx().tensor(DType::u32, os), tu = ctx().tensor(DType::f32, c.input);
    tx.upload(x);
    ops::maxpool3d_indices(ctx(), tx, to, ti, o);
    ops::max_unpool3d(ctx(), to, ti, tu);

    Shape ts = c.input;
    if (c.two_d) ts.erase(ts.begin() + 2);
    const torch::Tensor px = to_torch(x, ts);
    const auto k = axes(o.kernel, c.two_d), s = axes(o.stride, c.two_d), p = axes(o.padding, c.two_d),
               d = axes(o.dilation, c.two_d);
    std::tuple<torch::Tensor, torch::Tensor> pooled =
        c.two_d ? torch::max_pool2d_with_indices(px, k, s, p, d, o.ceil_mode)
                : torch::max_pool3d_with_indices(px, k, s, p, d, o.ceil_mode);
    const torch::Tensor values = std::get<0>(pooled).contiguous(), idx = std::get<1>(pooled).contiguous();
    std::vector<std::int64_t> spatial(ts.begin() + 2, ts.end());
    const torch::Tensor unpooled = (c.two_d ? torch::max_unpool2d(values, idx, spatial)
                                            : torch::max_unpool3d(values, idx, spatial, s, p))
                                       .contiguous();
    ASSERT_EQ(std::size_t(values.numel()), naive_count(os)) << c.describe() << ": output size differs from libtorch's";

    const std::size_t plane = nx / (c.input[0] * c.input[1]), per_plane_out = naive_count(os) / (os[0] * os[1]);
    std::vector<std::uint32_t> want_idx(std::size_t(idx.numel()));
    for (std::size_t i = 0; i < want_idx.size(); ++i)
      want_idx[i] = std::uint32_t((i / per_plane_out) * plane + std::size_t(idx.data_ptr<std::int64_t>()[i]));
    const float* v = values.data_ptr<float>();
    const float* u = unpooled.data_ptr<float>();
    EXPECT_TRUE(all_same(to.download<float>(), std::vector<float>(v, v + values.numel()))) << c.describe() << " values";
    EXPECT_TRUE(all_equal(ti.download<std::uint32_t>(), want_idx)) << c.describe() << " indices";
    EXPECT_TRUE(all_same(tu.download<float>(), std::vector<float>(u, u + unpooled.numel()))) << c.describe()
                                                                                              << " unpooled";
#else
    (void)c;
    (void)seed;
#endif
  }

  static std::size_t naive_count(const Shape& s) {
    std::size_t n = 1;
    for (auto v : s) n *= v;
    return n;
  }
};

TEST_P(UnpoolLibtorch, RandomShapes2dAnd3d) {
  std::mt19937 gen(21);
  for (int i = 0; i < 24; ++i) {
    const Case c = random_case(gen, i % 2 == 0);
    SCOPED_TRACE("case " + std::to_string(i) + ": " + c.describe());
    check(c, 900 + std::uint32_t(i));
    if (HasFatalFailure()) return;
  }
}

UMWELT_INSTANTIATE_BACKENDS(UnpoolLibtorch);

}  // namespace
}  // namespace umwelt::test
