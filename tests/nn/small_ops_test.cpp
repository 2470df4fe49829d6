// The nn ops pad and reduce (and lrn's attribute checks) on every backend,
// against plain index loops written here from their documented meaning
// (runtime/include/umwelt/nn.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "support/backends.hpp"
#include "support/compare.hpp"
#include "support/errors.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::test {
namespace {

using nn::Graph;
using nn::HostTensor;
using nn::Layer;

std::vector<std::size_t> unravel(std::size_t i, const Shape& s) {
  std::vector<std::size_t> c(s.size());
  for (std::size_t d = s.size(); d-- > 0;) c[d] = i % s[d], i /= s[d];
  return c;
}
std::size_t ravel(const std::vector<std::size_t>& c, const Shape& s) {
  std::size_t i = 0;
  for (std::size_t d = 0; d < s.size(); ++d) i = i * s[d] + c[d];
  return i;
}

// One layer on input x; returns its output on the backend.
HostTensor run_layer(Context& ctx, Layer l, const HostTensor& x) {
  Graph g;
  l.name = "l";
  l.inputs = {g.input("x", x.shape)};
  g.output(g.add(l), "y");
  nn::Network net(ctx, std::move(g));
  return net.run({x})[0];
}

// Pad: out index o maps to input o - begin; outside, constant / clamped (edge) /
// mirrored about the border (reflect).
std::vector<float> pad_reference(const HostTensor& x, const std::vector<long>& b, const std::vector<long>& e, int mode,
                                 float value, Shape& out_shape) {
  const std::size_t r = x.shape.size();
  out_shape.resize(r);
  for (std::size_t d = 0; d < r; ++d) out_shape[d] = std::size_t(long(x.shape[d]) + b[d] + e[d]);
  std::vector<float> out(std::accumulate(out_shape.begin(), out_shape.end(), std::size_t(1), std::multiplies<>()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto o = unravel(i, out_shape);
    std::vector<std::size_t> c(r);
    bool inside = true;
    for (std::size_t d = 0; d < r; ++d) {
      const long n = long(x.shape[d]);
      long k = long(o[d]) - b[d];
      if (k < 0 || k >= n) {
        if (mode == 0) inside = false;
        else if (mode == 1) k = std::clamp(k, 0L, n - 1);
        else k = k < 0 ? -k : 2 * (n - 1) - k;
      }
      c[d] = std::size_t(std::max(k, 0L));
    }
    out[i] = inside ? x.data[ravel(c, x.shape)] : value;
  }
  return out;
}

class SmallOps : public BackendTest {};

TEST_P(SmallOps, PadModesMatchIndexLoops) {
  struct Case {
    Shape shape;
    std::vector<long> begin, end;
    int mode;
  };
  const std::vector<Case> cases = {
      {{2, 3, 4}, {0, 2, 1}, {0, 1, 3}, 0},
      {{2, 3, 4}, {0, 1, -1}, {0, -2, 2}, 0},  // negative pads crop
      {{1, 4, 3, 5}, {0, 0, 2, 1}, {0, 0, 1, 3}, 1},
      {{1, 4, 3, 5}, {0, 3, 2, 4}, {0, 2, 2, 1}, 2},
      {{2, 2, 6}, {0, 1, 5}, {0, 1, 5}, 2},  // reflect as far as it reaches
      {{3, 5}, {1, 0}, {2, 0}, 0},             // the batch axis (not separable)
  };
  for (const auto& c : cases) {
    HostTensor x{c.shape, random_floats(std::accumulate(c.shape.begin(), c.shape.end(), std::size_t(1),
                                                        std::multiplies<>()), 5)};
    Layer l;
    l.op = "pad";
    std::vector<double> pads(c.begin.begin(), c.begin.end());
    pads.insert(pads.end(), c.end.begin(), c.end.end());
    l.attributes = {{"pads", pads}, {"mode", {double(c.mode)}}, {"value", {1.5}}};
    Shape want_shape;
    const auto want = pad_reference(x, c.begin, c.end, c.mode, 1.5f, want_shape);
    const HostTensor got = run_layer(ctx(), l, x);
    ASSERT_EQ(got.shape, want_shape) << "mode " << c.mode;
    EXPECT_TRUE(all_same(got.data, want)) << "mode " << c.mode << " shape " << to_string(c.shape);
  }
}

TEST_P(SmallOps, ReduceOverNeighbouringAxes) {
  const Shape s = {2, 3, 1, 4, 5};
  HostTensor x{s, random_floats(120, 6)};
  struct Case {
    std::vector<double> axes;
    int op;
    bool keep;
  };
  for (const Case& c : std::vector<Case>{{{1, 3}, 2, false},  // the size-1 axis between is skipped
                                         {{4}, 1, true},
                                         {{}, 0, true},
                                         {{2}, 2, false},
                                         {{0, 1}, 1, false}}) {
    Layer l;
    l.op = "reduce";
    l.attributes = {{"op", {double(c.op)}}, {"axes", c.axes}, {"keepdims", {double(c.keep)}}};
    std::vector<bool> red(s.size(), c.axes.empty());
    for (double a : c.axes) red[std::size_t(a)] = true;
    Shape kept, out_shape;
    for (std::size_t d = 0; d < s.size(); ++d) {
      kept.push_back(red[d] ? 1 : s[d]);
      if (!red[d] || c.keep) out_shape.push_back(red[d] ? 1 : s[d]);
    }
    const std::size_t n_out = std::accumulate(kept.begin(), kept.end(), std::size_t(1), std::multiplies<>());
    std::vector<double> sum(n_out, 0), mx(n_out, -INFINITY), abs_sum(n_out, 0), count(n_out, 0);
    for (std::size_t i = 0; i < x.data.size(); ++i) {
      auto co = unravel(i, s);
      for (std::size_t d = 0; d < s.size(); ++d)
        if (red[d]) co[d] = 0;
      const std::size_t o = ravel(co, kept);
      sum[o] += x.data[i];
      abs_sum[o] += std::fabs(x.data[i]);
      mx[o] = std::max(mx[o], double(x.data[i]));
      count[o] += 1;
    }
    std::vector<double> want(n_out), bound(n_out);
    for (std::size_t o = 0; o < n_out; ++o) {
      want[o] = c.op == 0 ? sum[o] : c.op == 1 ? mx[o] : sum[o] / count[o];
      // reduce_axis's sum bound, then the mean's scale (2 eps).
      bound[o] = c.op == 1 ? 0 : (count[o] + 2) * kEps32 * abs_sum[o] / (c.op == 2 ? count[o] : 1);
    }
    const HostTensor got = run_layer(ctx(), l, x);
    EXPECT_EQ(got.shape, out_shape);
    EXPECT_TRUE(all_within(got.data, want, bound)) << "op " << c.op << " axes " << c.axes.size();
  }
}

TEST(SmallOpsGraph, BadAttributesNameTheLayer) {
  auto add = [](Layer l, Shape s) {
    Graph g;
    l.name = "bad";
    l.inputs = {g.input("x", s)};
    g.add(l);
  };
  Layer reduce;
  reduce.op = "reduce";
  reduce.attributes = {{"axes", {1, 3}}};
  expect_invalid([&] { add(reduce, {2, 3, 4, 5}); }, "only neighbouring axes");
  reduce.attributes = {{"axes", {4}}};
  expect_invalid([&] { add(reduce, {2, 3, 4, 5}); }, "layer `bad`: axis 4");
  Layer pad;
  pad.op = "pad";
  pad.attributes = {{"pads", {0, 1, 0}}};
  expect_invalid([&] { add(pad, {2, 3}); }, "takes 4");
  pad.attributes = {{"pads", {0, 3, 0, 0}}, {"mode", {2}}};
  expect_invalid([&] { add(pad, {2, 3}); }, "reflect pads of axis 1 exceed");
  pad.attributes = {{"pads", {0, -1, 0, 0}}, {"mode", {1}}};
  expect_invalid([&] { add(pad, {2, 3}); }, "edge mode takes pads >= 0");
  pad.attributes = {{"pads", {0, -2, 0, -2}}};
  expect_invalid([&] { add(pad, {2, 3}); }, "crop more than");
  Layer lrn;
  lrn.op = "lrn";
  expect_invalid([&] { add(lrn, {1, 3, 4}); }, "needs attribute `size`");
  lrn.attributes = {{"size", {3}}, {"bias", {0}}};
  expect_invalid([&] { add(lrn, {1, 3, 4}); }, "bias");
  // Padding the batch axis makes the graph run at its declared batch only.
  Graph g;
  pad.attributes = {{"pads", {1, 0, 0, 0}}};
  pad.name = "p";
  pad.inputs = {g.input("x", {2, 3})};
  g.add(pad);
  EXPECT_FALSE(g.batch_separable());
}

UMWELT_INSTANTIATE_BACKENDS(SmallOps);

}  // namespace
}  // namespace umwelt::test
