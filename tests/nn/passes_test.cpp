// Graph passes: a graph and its rewritten form give the same outputs on every
// backend with fewer layers; a pass leaves what it must not touch alone; and the
// graph's checks reject a bad rewrite.
#include <gtest/gtest.h>

#include <cmath>

#include "support/backends.hpp"
#include "support/compare.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::test {
namespace {

using nn::Graph;
using nn::HostTensor;
using nn::Layer;
using nn::ValueId;

Layer layer(const char* op, const char* name, std::vector<ValueId> inputs) {
  Layer l;
  l.op = op;
  l.name = name;
  l.inputs = std::move(inputs);
  return l;
}

// x [2, 3, 6, 6] -> conv 3x3 (4 channels, bias) -> batch_norm [4, 1, 1] (`norms` of them) -> relu.
Graph conv_bn_relu(int norms = 1, bool conv_is_output = false) {
  Graph g;
  const auto x = g.input("x", {2, 3, 6, 6});
  Layer conv = layer("conv", "conv",
                     {x, g.constant("w", {{4, 3, 3, 3}, random_floats(108, 1, -1, 1)}),
                      g.constant("b", {{4}, random_floats(4, 2, -1, 1)})});
  conv.conv.padding = {0, 1, 1};
  ValueId y = g.add(conv);
  if (conv_is_output) g.output(y, "conv");
  for (int i = 0; i < norms; ++i)
    y = g.add(layer("batch_norm", "bn",
                    {y, g.constant("scale", {{4, 1, 1}, random_floats(4, 3 + i, 0.5f, 2.f)}),
                     g.constant("shift", {{4, 1, 1}, random_floats(4, 5 + i, -1, 1)})}));
  Layer relu = layer("unary", "relu", {y});
  relu.unary = ops::UnaryOp::relu;
  g.output(g.add(relu), "y");
  return g;
}

// x [4, 8] -> matmul [8, 5] -> + c [5] -> leaky relu (0.2).
Graph matmul_add_leaky() {
  Graph g;
  const auto x = g.input("x", {4, 8});
  const auto m = g.add(layer("gemm", "matmul", {x, g.constant("w", {{8, 5}, random_floats(40, 7, -1, 1)})}));
  const auto s = g.add(layer("binary", "add", {g.constant("c", {{5}, random_floats(5, 8, -1, 1)}), m}));
  Layer leaky = layer("unary", "leaky", {s});
  leaky.unary = ops::UnaryOp::leaky_relu;
  leaky.alpha = 0.2f;
  g.output(g.add(leaky), "y");
  return g;
}

std::vector<float> run(Context& ctx, const Graph& g, const HostTensor& x) {
  nn::Network net(ctx, g);
  return net.run({x}).at(0).data;
}

// |a - b| <= 1e-5 (1 + |b|): folding reorders a few roundings; a wrong fold moves results by O(1).
testing::AssertionResult close(const std::vector<float>& a, const std::vector<float>& b) {
  std::vector<double> want(b.begin(), b.end()), bound(b.size());
  for (std::size_t i = 0; i < b.size(); ++i) bound[i] = 1e-5 * (1 + std::abs(want[i]));
  return all_within(a, want, bound);
}

class Passes : public BackendTest {};

TEST_P(Passes, BatchNormFoldsAndReluFusesIntoTheConv) {
  for (int norms : {1, 2}) {
    const Graph before = conv_bn_relu(norms);
    Graph after = before;
    EXPECT_EQ(nn::optimize(after), std::size_t(norms) + 1) << norms;
    ASSERT_EQ(after.layers().size(), 1u);
    EXPECT_EQ(before.layers().size(), std::size_t(norms) + 2);
    EXPECT_EQ(after.layers()[0].op, "conv");
    EXPECT_EQ(after.layers()[0].activation, ops::Activation::relu);
    EXPECT_TRUE(after.batch_separable());
    // The weights no layer reads any more are gone with the rebuild.
    EXPECT_EQ(after.constants().size(), 2u);
    const HostTensor x{{2, 3, 6, 6}, random_floats(216, 9, -1, 1)};
    EXPECT_TRUE(close(run(ctx(), after, x), run(ctx(), before, x))) << norms << " batch norms";
  }
}

TEST_P(Passes, MatMulTakesTheAddAsBiasAndTheLeakyRelu) {
  const Graph before = matmul_add_leaky();
  Graph after = before;
  EXPECT_EQ(nn::fuse_matmul_bias(after), 1u);
  EXPECT_EQ(nn::fuse_activations(after), 1u);
  ASSERT_EQ(after.layers().size(), 1u);
  const Layer& gemm = after.layers()[0];
  EXPECT_EQ(gemm.inputs.size(), 3u);
  EXPECT_EQ(gemm.activation, ops::Activation::leaky_relu);
  EXPECT_EQ(gemm.slope, 0.2f);
  const HostTensor x{{4, 8}, random_floats(32, 10, -1, 1)};
  EXPECT_TRUE(close(run(ctx(), after, x), run(ctx(), before, x)));
}

UMWELT_INSTANTIATE_BACKENDS(Passes);

TEST(PassRules, AValueReadElsewhereIsNotFused) {
  // The conv's output is also a graph output: neither the fold nor the fusion may touch it.
  Graph g = conv_bn_relu(1, true);
  EXPECT_EQ(nn::optimize(g), 0u);
  EXPECT_EQ(g.layers().size(), 3u);
  // A conv that already has an activation takes no batch norm.
  Graph h;
  Layer conv = layer("conv", "conv", {h.input("x", {1, 2, 4, 4}), h.constant("w", {{2, 2, 1, 1}, {1, 2, 3, 4}})});
  conv.activation = ops::Activation::relu;
  const auto y = h.add(conv);
  h.output(
      h.add(layer("batch_norm", "bn", {y, h.constant("s", {{2, 1, 1}, {2, 3}}), h.constant("t", {{2, 1, 1}, {0, 1}})})),
      "y");
  EXPECT_EQ(nn::fold_batch_norm(h), 0u);
  // A gemm whose beta is not 1 keeps its add (c would be scaled).
  Graph m = matmul_add_leaky();
  Graph scaled;
  {
    const auto x = scaled.input("x", {4, 8});
    Layer mm = layer("gemm", "matmul", {x, scaled.constant("w", {{8, 5}, random_floats(40, 7, -1, 1)})});
    mm.beta = 0.5f;
    const auto v = scaled.add(mm);
    scaled.output(scaled.add(layer("binary", "add", {v, scaled.constant("c", {{5}, random_floats(5, 8, -1, 1)})})),
                  "y");
  }
  EXPECT_EQ(nn::fuse_matmul_bias(scaled), 0u);
  EXPECT_EQ(nn::fuse_matmul_bias(m), 1u);
}

TEST(PassRules, TheGraphsChecksRejectABadRewrite) {
  auto expect_error = [](const nn::Rule& rule, const char* needle) {
    Graph g = conv_bn_relu();
    try {
      nn::rewrite(g, "bad", rule);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
      EXPECT_NE(std::string(e.what()).find("pass `bad`"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  // The conv replaced by a pool: another shape.
  expect_error(
      [](const Graph& g, std::size_t at) -> std::optional<nn::Fusion> {
        if (g.layers()[at].op != "conv") return {};
        return nn::Fusion{{at}, [&g, at](Graph& out, const std::function<ValueId(ValueId)>& value) {
                            Layer pool = layer("maxpool", "pool", {value(g.layers()[at].inputs[0])});
                            pool.pool.kernel = {1, 2, 2};
                            pool.pool.stride = {1, 2, 2};
                            return out.add(pool);
                          }};
      },
      "instead of");
  // A replacement that breaks a builder check (a conv with a wrong bias).
  expect_error(
      [](const Graph& g, std::size_t at) -> std::optional<nn::Fusion> {
        if (g.layers()[at].op != "conv") return {};
        return nn::Fusion{{at}, [&g, at](Graph& out, const std::function<ValueId(ValueId)>& value) {
                            Layer conv = g.layers()[at];
                            for (ValueId& v : conv.inputs) v = value(v);
                            conv.inputs[2] = out.constant("bias", {{3}, {0, 0, 0}});
                            return out.add(conv);
                          }};
      },
      "bias [3] must be [4]");
  // The conv absorbed into the relu while the batch norm still reads it.
  expect_error(
      [](const Graph& g, std::size_t at) -> std::optional<nn::Fusion> {
        if (g.layers()[at].op != "conv") return {};
        return nn::Fusion{{at, at + 2}, [](Graph&, const std::function<ValueId(ValueId)>&) -> ValueId { return 0; }};
      },
      "read outside the group");
  // A replacement reading a value that is not rebuilt yet (the relu's output).
  expect_error(
      [](const Graph& g, std::size_t at) -> std::optional<nn::Fusion> {
        if (g.layers()[at].op != "conv") return {};
        return nn::Fusion{
            {at}, [&g](Graph&, const std::function<ValueId(ValueId)>& value) { return value(g.layers()[2].output); }};
      },
      "read before it is rebuilt");
  // A group that does not start at the layer it was found for.
  expect_error(
      [](const Graph&, std::size_t at) -> std::optional<nn::Fusion> {
        if (at != 1) return {};
        return nn::Fusion{{0, 1}, [](Graph&, const std::function<ValueId(ValueId)>&) -> ValueId { return 0; }};
      },
      "must start at the layer");
  // A rule that matches its own replacement forever.
  expect_error(
      [](const Graph& g, std::size_t at) -> std::optional<nn::Fusion> {
        if (g.layers()[at].op != "unary") return {};
        return nn::Fusion{{at}, [&g, at](Graph& out, const std::function<ValueId(ValueId)>& value) {
                            Layer l = g.layers()[at];
                            for (ValueId& v : l.inputs) v = value(v);
                            return out.add(l);
                          }};
      },
      "still finds groups");
}

}  // namespace
}  // namespace umwelt::test
