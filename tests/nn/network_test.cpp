// The network executor on every backend: the memory plan reuses buffers, runs
// match a host reference, sub-batching under a small budget gives the same
// outputs as one batch, and runs on device tensors give the host run's bits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::test {
namespace {

using nn::Graph;
using nn::HostTensor;
using nn::Layer;

// x [N, 2, 8, 8] -> conv 3x3 (4 ch, relu fused) -> conv 3x3 (4 ch) -> leaky -> flatten
// -> gemm (3 outputs, + bias) -> add of a constant: a chain whose activations die one by one.
Graph chain(std::size_t batch) {
  Graph g;
  const auto x = g.input("x", {batch, 2, 8, 8});
  const auto w1 = g.constant("w1", {{4, 2, 3, 3}, random_floats(72, 1, -1, 1)});
  const auto b1 = g.constant("b1", {{4}, random_floats(4, 2, -1, 1)});
  const auto w2 = g.constant("w2", {{4, 4, 3, 3}, random_floats(144, 3, -1, 1)});
  const auto w3 = g.constant("w3", {{64, 3}, random_floats(192, 4, -1, 1)});
  const auto b3 = g.constant("b3", {{3}, random_floats(3, 5, -1, 1)});
  const auto k = g.constant("k", {{1, 3}, {0.5f, -1.f, 2.f}});
  Layer c1;
  c1.op = "conv";
  c1.name = "c1";
  c1.inputs = {x, w1, b1};
  c1.activation = ops::Activation::relu;
  const auto y1 = g.add(c1);
  Layer c2 = c1;
  c2.name = "c2";
  c2.inputs = {y1, w2};
  c2.activation = ops::Activation::none;
  const auto y2 = g.add(c2);
  Layer lr;
  lr.op = "unary";
  lr.name = "leaky";
  lr.unary = ops::UnaryOp::leaky_relu;
  lr.alpha = 0.1f;
  lr.inputs = {y2};
  const auto y3 = g.reshape(g.add(lr), {batch, 64});
  Layer fc;
  fc.op = "gemm";
  fc.name = "fc";
  fc.inputs = {y3, w3, b3};
  const auto y4 = g.add(fc);
  Layer add;
  add.op = "binary";
  add.name = "add";
  add.inputs = {y4, k};
  g.output(g.add(add), "y");
  return g;
}

// The same network on the host, in double.
std::vector<double> chain_reference(const Graph& g, const std::vector<float>& x, std::size_t n) {
  auto c = [&](const char* name) {
    for (std::size_t v = 0; v < g.value_count(); ++v)
      if (g.values()[v].name == name && g.is_constant(v)) return g.constant_data(v).data;
    return std::vector<float>{};
  };
  const auto w1 = c("w1"), b1 = c("b1"), w2 = c("w2"), w3 = c("w3"), b3 = c("b3");
  auto conv = [](const std::vector<double>& in, std::size_t ch, std::size_t hw, const std::vector<float>& w,
                 const std::vector<float>* b) {
    const std::size_t o = hw - 2;
    std::vector<double> out(4 * o * o);
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t i = 0; i < o; ++i)
        for (std::size_t j = 0; j < o; ++j) {
          double s = b ? (*b)[k] : 0.0;
          for (std::size_t cc = 0; cc < ch; ++cc)
            for (std::size_t di = 0; di < 3; ++di)
              for (std::size_t dj = 0; dj < 3; ++dj)
                s += w[((k * ch + cc) * 3 + di) * 3 + dj] * in[(cc * hw + i + di) * hw + j + dj];
          out[(k * o + i) * o + j] = s;
        }
    return out;
  };
  std::vector<double> out;
  for (std::size_t s = 0; s < n; ++s) {
    std::vector<double> in(x.begin() + s * 128, x.begin() + (s + 1) * 128);
    auto y1 = conv(in, 2, 8, w1, &b1);
    for (double& v : y1) v = std::max(v, 0.0);
    auto y2 = conv(y1, 4, 6, w2, nullptr);
    for (double& v : y2) v = v >= 0 ? v : 0.1 * v;
    const double k[3] = {0.5, -1, 2};
    for (std::size_t j = 0; j < 3; ++j) {
      double acc = b3[j];
      for (std::size_t i = 0; i < 64; ++i) acc += y2[i] * w3[i * 3 + j];
      out.push_back(acc + k[j]);
    }
  }
  return out;
}

// No two activations alive in the same step share a byte.
testing::AssertionResult disjoint_when_alive(const nn::MemoryPlan& p) {
  for (const auto& [a, la] : p.lifetime)
    for (const auto& [b, lb] : p.lifetime) {
      if (a >= b || la.first > lb.second || lb.first > la.second) continue;
      const auto a0 = p.offset.at(a), a1 = a0 + p.bytes.at(a), b0 = p.offset.at(b), b1 = b0 + p.bytes.at(b);
      if (a0 < b1 && b0 < a1) return testing::AssertionFailure() << "values " << a << " and " << b << " overlap";
    }
  return testing::AssertionSuccess();
}

// x -> c1 -> c2 -> add(c1, c2): c1 must outlive c2.
Graph residual(std::size_t batch, bool only_c1 = false) {
  Graph g;
  const auto x = g.input("x", {batch, 3, 6, 6});
  Layer c;
  c.op = "conv";
  c.conv.padding = {0, 1, 1};
  c.name = "c1";
  c.inputs = {x, g.constant("w1", {{3, 3, 3, 3}, random_floats(81, 21, -1, 1)})};
  const auto y1 = g.add(c);
  if (only_c1) {
    g.output(y1, "y1");
    return g;
  }
  c.name = "c2";
  c.inputs = {y1, g.constant("w2", {{3, 3, 3, 3}, random_floats(81, 22, -1, 1)})};
  const auto y2 = g.add(c);
  Layer add;
  add.op = "binary";
  add.name = "skip";
  add.inputs = {y1, y2};
  g.output(g.add(add), "y");
  return g;
}

class NetworkTest : public BackendTest {};

TEST_P(NetworkTest, ResidualBlockKeepsTheSkipAlive) {
  nn::Network net(ctx(), residual(2));
  const nn::MemoryPlan p = net.plan(2);
  EXPECT_TRUE(disjoint_when_alive(p));
  EXPECT_TRUE(disjoint_when_alive(nn::Network(ctx(), chain(1)).plan(5)));
  // The same result layer by layer: c1 alone, c2 alone on c1's output, then the sum on the host.
  HostTensor x{{2, 3, 6, 6}, random_floats(216, 23, -1, 1)};
  const auto y = net.run({x})[0];
  nn::Network first(ctx(), residual(2, true));
  const auto y1 = first.run({x})[0];
  Graph g2;
  Layer c;
  c.op = "conv";
  c.conv.padding = {0, 1, 1};
  c.name = "c2";
  c.inputs = {g2.input("y1", {2, 3, 6, 6}), g2.constant("w2", {{3, 3, 3, 3}, random_floats(81, 22, -1, 1)})};
  g2.output(g2.add(c), "y2");
  nn::Network second(ctx(), std::move(g2));
  const auto y2 = second.run({y1})[0];
  std::vector<double> want(y.data.size()), bound(y.data.size(), 0.0);
  for (std::size_t i = 0; i < want.size(); ++i) want[i] = double(y1.data[i]) + double(y2.data[i]);
  for (std::size_t i = 0; i < want.size(); ++i) bound[i] = 2 * kEps32 * std::abs(want[i]);  // one f32 add
  EXPECT_TRUE(all_within(y.data, want, bound));
}

TEST_P(NetworkTest, PlanReusesActivationBuffers) {
  nn::Network net(ctx(), chain(1));
  for (std::size_t batch : {1u, 7u}) {
    const nn::MemoryPlan p = net.plan(batch);
    EXPECT_GT(p.peak_bytes, 0u);
    // Five activations live one or two at a time: the plan must be well under their sum.
    EXPECT_LT(p.peak_bytes, p.activation_bytes);
  }
  // Overlap of live activations would show as wrong outputs in the tests below.
}

TEST_P(NetworkTest, ChainMatchesHostReference) {
  nn::Network net(ctx(), chain(1));
  ASSERT_TRUE(net.graph().batch_separable());
  for (std::size_t n : {1u, 3u}) {
    HostTensor x{{n, 2, 8, 8}, random_floats(n * 128, 9, -1, 1)};
    const auto out = net.run({x});
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].shape, (Shape{n, 3}));
    const auto want = chain_reference(net.graph(), x.data, n);
    std::vector<double> bound(want.size(), 1e-4);
    EXPECT_TRUE(all_within(out[0].data, want, bound)) << "batch " << n;
  }
}

// An upsampling decoder step: x [N, 4, 5, 6] -> conv_transpose 3x3, stride 2, pad 1,
// output_padding 1 (3 channels, + bias) -> leaky relu; the pass fuses the activation.
TEST_P(NetworkTest, ConvTransposeLayerMatchesTheReferenceAndTakesTheActivation) {
  Graph g;
  const auto x = g.input("x", {1, 4, 5, 6});
  const auto w = random_floats(4 * 3 * 9, 31, -1, 1), b = random_floats(3, 32, -1, 1);
  Layer up;
  up.op = "conv_transpose";
  up.name = "up";
  up.inputs = {x, g.constant("w", {{4, 3, 3, 3}, w}), g.constant("b", {{3}, b})};
  up.conv_transpose.stride = {1, 2, 2};
  up.conv_transpose.padding = {0, 1, 1};
  up.conv_transpose.output_padding = {0, 1, 1};
  const auto y = g.add(up);
  EXPECT_EQ(g.shape(y), (Shape{1, 3, 10, 12}));
  Layer lr;
  lr.op = "unary";
  lr.name = "leaky";
  lr.unary = ops::UnaryOp::leaky_relu;
  lr.alpha = 0.1f;
  lr.inputs = {y};
  g.output(g.add(lr), "y");
  EXPECT_EQ(nn::fuse_activations(g), 1u);
  ASSERT_EQ(g.layers().size(), 1u);
  EXPECT_EQ(g.layers()[0].activation, ops::Activation::leaky_relu);
  nn::Network net(ctx(), std::move(g));
  for (std::size_t n : {1u, 2u}) {
    HostTensor in{{n, 4, 5, 6}, random_floats(n * 120, 33, -1, 1)};
    const auto out = net.run({in});
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].shape, (Shape{n, 3, 10, 12}));
    const auto ref = naive::conv_transpose(in.data, {n, 4, 1, 5, 6}, w, {4, 3, 1, 3, 3}, &b, {1, 2, 2}, {0, 1, 1},
                                           {0, 1, 1}, {0, 1, 1}, {1, 1, 1}, 1, 2, 0.1f);
    std::vector<double> bound(ref.out.size());
    for (std::size_t i = 0; i < bound.size(); ++i) bound[i] = 40 * kEps32 * ref.abs_sum[i];
    EXPECT_TRUE(all_within(out[0].data, ref.out, bound)) << "batch " << n;
  }
  // The bias must match the output channels ([C, K, ...] weight: K = 3).
  Graph bad;
  Layer l = up;
  l.inputs = {bad.input("x", {1, 4, 5, 6}), bad.constant("w", {{4, 3, 3, 3}, w}),
              bad.constant("b", {{4}, {1, 2, 3, 4}})};
  EXPECT_THROW(bad.add(l), Error);
}

TEST_P(NetworkTest, SubBatchesUnderASmallBudgetGiveTheSameOutputs) {
  const std::size_t n = 10;
  HostTensor x{{n, 2, 8, 8}, random_floats(n * 128, 11, -1, 1)};
  nn::Network whole(ctx(), chain(1));
  EXPECT_EQ(whole.sub_batch(n), n);
  const auto ref = whole.run({x});

  // A context whose budget holds the constants and about 3 samples of activations
  ContextOptions o;
  o.backend = std::string(to_string(GetParam().backend));
  o.device_index = GetParam().index;
  // (plus 4 KiB for the small temporaries some layers allocate, and what a
  // context holds for itself: the Vulkan staging ring).
  o.memory_budget = whole.constant_bytes() + 3 * whole.plan(1).peak_bytes + 4096 + Context(o).bytes_in_use();
  Context small(o);
  nn::Network split(small, chain(1));
  const std::size_t step = split.sub_batch(n);
  EXPECT_GE(step, 1u);
  EXPECT_LT(step, n);
  const auto got = split.run({x});
  EXPECT_TRUE(all_same(got[0].data, ref[0].data));
}

TEST_P(NetworkTest, BadInputsAreErrors) {
  nn::Network net(ctx(), chain(1));
  auto expect_invalid = [&](const std::vector<HostTensor>& in, const char* needle) {
    try {
      net.run(in);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_invalid({}, "expects 1 inputs");
  expect_invalid({{{1, 2, 8, 7}, std::vector<float>(112)}}, "does not match");
  expect_invalid({{{1, 2, 8, 8}, std::vector<float>(5)}}, "has 5 values");
  Graph g;
  const auto x = g.input("x", {1, 3});
  Layer l;
  l.op = "binary";
  l.name = "bad_add";
  l.inputs = {x, g.constant("c", {{4}, std::vector<float>(4)})};
  EXPECT_THROW(g.add(l), Error);
}

// A shape mismatch shows the model's shape as it may be fed: a batch the model takes
// at any size as N, not the declared value (which a caller, like `umwelt infer`,
// may have taken from the very input that is wrong), else the fixed batch.
TEST_P(NetworkTest, ShapeMismatchShowsTheModelsBatch) {
  auto message = [](nn::Network& net, const HostTensor& x) -> std::string {
    try {
      net.run({x});
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  };
  nn::Network any(ctx(), chain(32));
  ASSERT_TRUE(any.graph().batch_separable());
  EXPECT_NE(message(any, {{32, 8, 8}, std::vector<float>(2048)})
                .find("shape [32,8,8] does not match the model's [N,2,8,8] (any batch N >= 1)"),
            std::string::npos)
      << message(any, {{32, 8, 8}, std::vector<float>(2048)});

  Graph g;  // flattening the batch into one vector: only the declared batch fits
  const auto x = g.input("x", {2, 6});
  Layer relu;
  relu.op = "unary";
  relu.name = "relu";
  relu.unary = ops::UnaryOp::relu;
  relu.inputs = {g.reshape(x, {12})};
  g.output(g.add(relu), "y");
  ASSERT_FALSE(g.batch_separable());
  nn::Network fixed(ctx(), std::move(g));
  const std::string m = message(fixed, {{3, 6}, std::vector<float>(18)});
  EXPECT_NE(m.find("shape [3,6] does not match the model's [2,6] (this model's batch is fixed at 2)"), std::string::npos)
      << m;
}

// Two inputs and two outputs, so names cannot be matched by position by accident:
// sum = x + k, scaled = 3 * x - 1.
Graph two_in_two_out(std::size_t batch) {
  Graph g;
  const auto x = g.input("x", {batch, 3});
  const auto k = g.input("k", {1, 3});
  Layer add;
  add.op = "binary";
  add.name = "add";
  add.inputs = {x, k};
  Layer scale;
  scale.op = "unary";
  scale.name = "scale";
  scale.unary = ops::UnaryOp::scale_shift;
  scale.alpha = 3.f;
  scale.beta = -1.f;
  scale.inputs = {x};
  g.output(g.add(scale), "scaled");
  g.output(g.add(add), "sum");
  return g;
}

Tensor on_device(Context& ctx, const HostTensor& t) {
  Tensor d = ctx.tensor(DType::f32, t.shape);
  d.upload(t.data);
  return d;
}

TEST_P(NetworkTest, DeviceRunGivesTheHostRunsBits) {
  nn::Network net(ctx(), chain(1));
  for (std::size_t n : {1u, 4u}) {
    const HostTensor x{{n, 2, 8, 8}, random_floats(n * 128, 31, -1, 1)};
    const auto host = net.run({x});
    std::map<std::string, Tensor> out;
    net.run({{"x", on_device(ctx(), x)}}, out).wait();
    ASSERT_EQ(out.size(), 1u);
    ASSERT_TRUE(out.count("y"));
    EXPECT_EQ(out["y"].shape(), (Shape{n, 3}));
    EXPECT_TRUE(all_same(out["y"].download<float>(), host[0].data)) << "batch " << n;
  }
}

TEST_P(NetworkTest, DeviceRunWritesIntoTheCallersTensorsByName) {
  nn::Network net(ctx(), two_in_two_out(1));
  const std::size_t n = 5;
  const HostTensor x{{n, 3}, random_floats(n * 3, 41, -4, 4)}, k{{1, 3}, {0.5f, -2.f, 8.f}};
  // `sum` goes into the middle of a larger buffer: the elements around it stay.
  Buffer big = ctx().alloc(40 * sizeof(float));
  big.upload(std::vector<float>(40, 77.f));
  std::map<std::string, Tensor> out{{"sum", Tensor(big, DType::f32, {n, 3}, 7)}};
  net.run({{"k", on_device(ctx(), k)}, {"x", on_device(ctx(), x)}}, out);
  const std::vector<float> all = big.download_as<float>();
  for (std::size_t i = 0; i < 40; ++i) {
    if (i >= 7 && i < 7 + n * 3) {
      EXPECT_EQ(all[i], x.data[i - 7] + k.data[(i - 7) % 3]) << i;
    } else {
      EXPECT_EQ(all[i], 77.f) << i;
    }
  }
  ASSERT_TRUE(out.count("scaled"));  // allocated by the run
  const std::vector<float> scaled = out["scaled"].download<float>();
  const auto host = net.run({x, k});
  EXPECT_TRUE(all_same(scaled, host[0].data));
  // The allocated output is the caller's: a second run does not touch it.
  std::map<std::string, Tensor> again;
  const HostTensor x2{{n, 3}, random_floats(n * 3, 42, -4, 4)};
  net.run({{"k", on_device(ctx(), k)}, {"x", on_device(ctx(), x2)}}, again);
  EXPECT_TRUE(all_same(out["scaled"].download<float>(), scaled));
  EXPECT_FALSE(all_same(again["scaled"].download<float>(), scaled));
}

TEST_P(NetworkTest, DeviceRunSubBatchesUnderASmallBudget) {
  const std::size_t n = 10;
  const HostTensor x{{n, 2, 8, 8}, random_floats(n * 128, 11, -1, 1)};
  nn::Network whole(ctx(), chain(1));
  const auto ref = whole.run({x});
  ContextOptions o;
  o.backend = std::string(to_string(GetParam().backend));
  o.device_index = GetParam().index;
  // The constants, about 3 samples of activations, the input and output tensors, slack,
  // and what a context holds for itself (the Vulkan staging ring).
  o.memory_budget =
      whole.constant_bytes() + 3 * whole.plan(1).peak_bytes + n * 128 * 4 + 8192 + Context(o).bytes_in_use();
  Context small(o);
  nn::Network split(small, chain(1));
  const Tensor dx = on_device(small, x);
  ASSERT_LT(split.sub_batch(n), n);
  std::map<std::string, Tensor> out;
  split.run({{"x", dx}}, out);
  EXPECT_TRUE(all_same(out["y"].download<float>(), ref[0].data));
}

TEST_P(NetworkTest, DeviceRunErrorsNameTheTensorAndTheCause) {
  nn::Network net(ctx(), two_in_two_out(1));
  const Tensor x = on_device(ctx(), {{2, 3}, std::vector<float>(6, 1.f)});
  const Tensor k = on_device(ctx(), {{1, 3}, std::vector<float>(3, 1.f)});
  auto expect_invalid = [&](std::map<std::string, Tensor> in, std::map<std::string, Tensor> out,
                            std::vector<const char*> needles) {
    try {
      net.run(in, out);
      ADD_FAILURE() << "no error for " << needles[0];
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
      for (const char* needle : needles) EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_invalid({{"x", x}, {"k", k}, {"z", k}}, {}, {"network input `z`", "no such input", "`x`, `k`"});
  expect_invalid({{"x", x}}, {}, {"network input `k`", "is missing"});
  expect_invalid({{"x", x}, {"k", x}}, {}, {"network input `k`", "does not match"});
  Tensor ints = ctx().tensor(DType::i32, {2, 3});
  expect_invalid({{"x", ints}, {"k", k}}, {}, {"network input `x`", "must be f32"});
  Tensor wide = ctx().tensor(DType::f32, {3, 2});
  expect_invalid({{"x", wide.permute({1, 0})}, {"k", k}}, {}, {"network input `x`", "contiguous"});
  expect_invalid({{"x", Tensor{}}, {"k", k}}, {}, {"network input `x`", "no buffer"});
  ContextOptions o;
  o.backend = std::string(to_string(GetParam().backend));
  o.device_index = GetParam().index;
  Context other(o);
  const Tensor elsewhere = on_device(other, {{2, 3}, std::vector<float>(6, 1.f)});
  expect_invalid({{"x", elsewhere}, {"k", k}}, {}, {"network input `x`", "another context"});
  expect_invalid({{"x", x}, {"k", k}}, {{"total", Tensor{}}},
                 {"network output `total`", "no such output", "`scaled`, `sum`"});
  expect_invalid({{"x", x}, {"k", k}}, {{"sum", ctx().tensor(DType::f32, {1, 3})}},
                 {"network output `sum`", "must have the shape [2,3]"});
  expect_invalid({{"x", x}, {"k", k}}, {{"sum", x}}, {"network output `sum`", "overlaps input `x`"});
}

TEST_P(NetworkTest, ResizeLayersUpsampleAnyBatch) {
  // Bilinear align_corners 3x4 -> 5x7: even outputs are the inputs, odd ones
  // the means of their two (or four) neighbours; then 1-D nearest by sizes.
  Graph g;
  const auto x = g.input("x", {1, 2, 3, 4});
  Layer up;
  up.op = "resize";
  up.name = "up";
  up.inputs = {x};
  up.resize.mode = ops::ResizeMode::linear;
  up.resize.coordinates = ops::ResizeCoordinates::align_corners;
  up.attributes["sizes"] = {5, 7};
  const auto y = g.add(up);
  EXPECT_EQ(g.shape(y), (Shape{1, 2, 5, 7}));
  g.output(y, "y");
  const auto row = g.reshape(x, {1, 6, 4});  // the rows of x as 1-D signals
  Layer near;
  near.op = "resize";
  near.name = "near";
  near.inputs = {row};
  near.resize.coordinates = ops::ResizeCoordinates::asymmetric;
  near.resize.nearest = ops::NearestRounding::floor;
  near.resize.scales = {0, 0, 2};
  g.output(g.add(near), "z");
  nn::Network net(ctx(), g);
  ASSERT_TRUE(net.graph().batch_separable());
  for (std::size_t n : {1u, 3u}) {
    HostTensor tx{{n, 2, 3, 4}, random_floats(n * 24, 21, -1, 1)};
    const auto out = net.run({tx});
    ASSERT_EQ(out.size(), 2u);
    ASSERT_EQ(out[0].shape, (Shape{n, 2, 5, 7}));
    ASSERT_EQ(out[1].shape, (Shape{n, 6, 8}));
    auto in = [&](std::size_t p, double h, double w) {  // bilinear of the input at (h, w)
      const std::size_t h0 = std::size_t(h), w0 = std::size_t(w);
      const std::size_t h1 = std::min<std::size_t>(h0 + 1, 2), w1 = std::min<std::size_t>(w0 + 1, 3);
      const double rh = h - h0, rw = w - w0;
      auto v = [&](std::size_t a, std::size_t b) { return double(tx.data[(p * 3 + a) * 4 + b]); };
      return (1 - rh) * ((1 - rw) * v(h0, w0) + rw * v(h0, w1)) + rh * ((1 - rw) * v(h1, w0) + rw * v(h1, w1));
    };
    for (std::size_t p = 0; p < n * 2; ++p)
      for (std::size_t i = 0; i < 5; ++i)
        for (std::size_t j = 0; j < 7; ++j) {
          const float got = out[0].data[(p * 5 + i) * 7 + j];
          if (i % 2 == 0 && j % 2 == 0) EXPECT_EQ(got, tx.data[(p * 3 + i / 2) * 4 + j / 2]) << p << "," << i << "," << j;
          else EXPECT_NEAR(got, in(p, i / 2.0, j / 2.0), 1e-6) << p << "," << i << "," << j;
        }
    for (std::size_t p = 0; p < n * 6; ++p)
      for (std::size_t k = 0; k < 8; ++k) EXPECT_EQ(out[1].data[p * 8 + k], tx.data[p * 4 + k / 2]) << p << "," << k;
  }
  Graph bad;
  Layer l = up;
  l.inputs = {bad.input("x", {1, 2, 3, 4})};
  l.attributes["sizes"] = {5};
  EXPECT_THROW(bad.add(l), Error);  // one size for two spatial dims
  l.attributes.clear();
  EXPECT_THROW(bad.add(l), Error);  // scale 0 without sizes
}

// maxpool_indices -> max_unpool (the pooling's own indices) and argmax: u32
// values inside the graph, a u32 output read through the device run.
TEST_P(NetworkTest, IndexOpsRoundTripThroughU32Values) {
  Graph g;
  const auto x = g.input("x", {1, 2, 4, 6});
  Layer mp;
  mp.op = "maxpool";
  mp.name = "mp";
  mp.inputs = {x};
  mp.pool.kernel = {1, 2, 2};
  mp.pool.stride = {1, 2, 2};
  const auto y = g.add(mp);
  Layer mi = mp;
  mi.op = "maxpool_indices";
  mi.name = "mi";
  const auto idx = g.add(mi);
  EXPECT_EQ(g.dtype(idx), DType::u32);
  Layer up;
  up.op = "max_unpool";
  up.name = "up";
  up.inputs = {y, idx};
  up.pool = mp.pool;
  const auto back = g.add(up);
  EXPECT_EQ(g.shape(back), (Shape{1, 2, 4, 6}));
  EXPECT_EQ(g.dtype(back), DType::f32);
  Layer am;
  am.op = "argmax";
  am.name = "am";
  am.inputs = {x};
  am.axis = 3;
  am.attributes["keepdims"] = {0};
  const auto best = g.add(am);
  EXPECT_EQ(g.shape(best), (Shape{1, 2, 4}));
  g.output(back, "back");
  g.output(idx, "idx");
  g.output(best, "best");
  EXPECT_FALSE(g.batch_separable());  // flat indices count the batch
  nn::Network net(ctx(), std::move(g));
  std::vector<float> xv = random_floats(48, 11, -3.f, 3.f);
  Tensor tx = ctx().tensor(DType::f32, {1, 2, 4, 6});
  tx.upload(xv);
  std::map<std::string, Tensor> outs;
  net.run({{"x", tx}}, outs);
  const auto got_idx = outs.at("idx").download<std::uint32_t>();
  const auto got_back = outs.at("back").download<float>();
  const auto got_best = outs.at("best").download<std::uint32_t>();
  ASSERT_EQ(got_idx.size(), 12u);
  // Each index is its window's maximum, inside that window; unpooling puts it back there.
  std::vector<float> want_back(48, 0.f);
  for (std::size_t c = 0; c < 2; ++c)
    for (std::size_t oh = 0; oh < 2; ++oh)
      for (std::size_t ow = 0; ow < 3; ++ow) {
        std::size_t arg = 0;
        float m = -INFINITY;
        for (std::size_t kh = 0; kh < 2; ++kh)
          for (std::size_t kw = 0; kw < 2; ++kw) {
            const std::size_t at = c * 24 + (2 * oh + kh) * 6 + 2 * ow + kw;
            if (xv[at] > m) m = xv[at], arg = at;
          }
        EXPECT_EQ(got_idx[(c * 2 + oh) * 3 + ow], arg);
        want_back[arg] = m;
      }
  EXPECT_TRUE(all_same(got_back, want_back));
  for (std::size_t r = 0; r < 8; ++r)
    EXPECT_EQ(got_best[r], std::max_element(xv.begin() + 6 * r, xv.begin() + 6 * r + 6) - (xv.begin() + 6 * r));
  // Host runs return f32 only: the u32 output is refused, naming it.
  try {
    net.run(std::vector<HostTensor>{{{1, 2, 4, 6}, xv}});
    ADD_FAILURE() << "a host run returned a u32 output";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("network output `idx`"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("is u32; host runs return f32 only"), std::string::npos) << e.what();
  }
}

// A u32 graph input feeds max_unpool through the device run; host runs refuse it.
TEST_P(NetworkTest, U32GraphInputsRunOnDeviceTensors) {
  Graph g;
  const auto v = g.input("v", {1, 1, 2});
  const auto i = g.input("i", {1, 1, 2}, DType::u32);
  Layer up;
  up.op = "max_unpool";
  up.name = "up";
  up.inputs = {v, i};
  up.pool.kernel = {1, 1, 2};
  up.pool.stride = {1, 1, 2};
  up.attributes["output_shape"] = {1, 1, 5};
  g.output(g.add(up), "y");
  nn::Network net(ctx(), std::move(g));
  Tensor tv = ctx().tensor(DType::f32, {1, 1, 2}), ti = ctx().tensor(DType::u32, {1, 1, 2});
  tv.upload(std::vector<float>{1.5f, -2.f});
  ti.upload(std::vector<std::uint32_t>{3, 9});  // 9 is past the 5 outputs: skipped
  std::map<std::string, Tensor> outs;
  net.run({{"v", tv}, {"i", ti}}, outs);
  EXPECT_TRUE(all_same(outs.at("y").download<float>(), {0.f, 0.f, 0.f, 1.5f, 0.f}));
  // An f32 tensor for the u32 input is refused, naming it.
  std::map<std::string, Tensor> outs2;
  try {
    net.run({{"v", tv}, {"i", tv}}, outs2);
    ADD_FAILURE() << "an f32 tensor was taken for a u32 input";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("network input `i`"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("must be u32"), std::string::npos) << e.what();
  }
  try {
    net.run(std::vector<HostTensor>{{{1, 1, 2}, {1.f, 2.f}}, {{1, 1, 2}, {0.f, 1.f}}});
    ADD_FAILURE() << "a host run took a u32 input";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is u32; host runs take f32 only"), std::string::npos) << e.what();
  }
}

UMWELT_INSTANTIATE_BACKENDS(NetworkTest);

// An f32-only op given a u32 operand: refused at Graph::add, naming the layer,
// the operand and both types; the index ops refuse the wrong operand types too.
TEST(Graph, U32OperandsOfF32OnlyOpsAreRejected) {
  Graph g;
  const auto x = g.input("x", {1, 2, 4, 4});
  Layer mi;
  mi.op = "maxpool_indices";
  mi.name = "mi";
  mi.inputs = {x};
  mi.pool.kernel = {1, 2, 2};
  const auto idx = g.add(mi);
  Layer relu;
  relu.op = "unary";
  relu.name = "relu";
  relu.unary = ops::UnaryOp::relu;
  relu.inputs = {idx};
  try {
    g.add(relu);
    ADD_FAILURE() << "relu took a u32 operand";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
    EXPECT_NE(std::string(e.what()).find("layer `relu`: operand 0 is u32; `unary` takes f32 there"), std::string::npos)
        << e.what();
  }
  Layer up;
  up.op = "max_unpool";
  up.name = "up";
  up.pool.kernel = {1, 2, 2};
  up.inputs = {x, x};  // indices as f32
  try {
    g.add(up);
    ADD_FAILURE() << "max_unpool took f32 indices";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("operand 1 is f32; `max_unpool` takes u32 there"), std::string::npos)
        << e.what();
  }
  Layer am;
  am.op = "argmax";
  am.name = "am";
  am.inputs = {idx};
  am.axis = 1;
  try {
    g.add(am);
    ADD_FAILURE() << "argmax took a u32 operand";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("operand 0 is u32; `argmax` takes f32"), std::string::npos) << e.what();
  }
}

TEST(Graph, LayersNameARegisteredOp) {
  const std::vector<std::string> ops = nn::registered_ops();
  for (const char* op : {"conv", "conv_transpose", "gemm", "unary", "binary", "batch_norm", "concat", "maxpool",
                         "avgpool", "global_avgpool", "softmax", "transpose", "resize", "slice"})
    EXPECT_NE(std::find(ops.begin(), ops.end(), op), ops.end()) << op;
  Graph g;
  Layer l;
  l.op = "upsample";
  l.name = "up";
  l.inputs = {g.input("x", {1, 3})};
  try {
    g.add(l);
    ADD_FAILURE() << "an unknown op was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("layer `up`: unknown op `upsample`"), std::string::npos) << e.what();
  }
  EXPECT_THROW(g.input("x", {1, 3}), Error);  // names are unique
  g.output(0, "y");
  EXPECT_THROW(g.output(0, "y"), Error);
}

}  // namespace
}  // namespace umwelt::test
