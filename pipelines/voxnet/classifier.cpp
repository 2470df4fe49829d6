#include "umwelt/voxnet/classifier.hpp"

#include <map>
#include <string>

#include "umwelt/error.hpp"

namespace umwelt::voxnet {
namespace {

[[noreturn]] void fail(const std::string& why) {
  throw Error(ErrorCode::invalid_argument, "voxnet::Classifier: " + why);
}

// Checks the graph before it is loaded, so a wrong model is refused with its shapes.
nn::Graph checked(nn::Graph g) {
  if (g.inputs().size() != 1 || g.outputs().size() != 1)
    fail("the network must have one input and one output, it has " + std::to_string(g.inputs().size()) + " and " +
         std::to_string(g.outputs().size()));
  const Shape& in = g.shape(g.inputs()[0]);
  if (in.size() != 5 || in[1] != 1 || in[2] != in[3] || in[3] != in[4])
    fail("the input must be [N, 1, S, S, S], it is " + to_string(in));
  const Shape& out = g.shape(g.outputs()[0].first);
  if (out.size() != 2) fail("the output must be [N, K] class scores, it is " + to_string(out));
  if (!g.batch_separable()) fail("the network mixes samples of a batch, so it cannot classify any number of patches");
  return g;
}

}  // namespace

Classifier::Classifier(Context& ctx, nn::Graph graph) : ctx_(&ctx), network_(ctx, checked(std::move(graph))) {
  const nn::Graph& g = network_.graph();
  patch_ = g.shape(g.inputs()[0])[2];
  classes_ = g.shape(g.outputs()[0].first)[1];
  input_ = g.values()[g.inputs()[0]].name;
  output_ = g.outputs()[0].second;
}

std::uint64_t Classifier::activation_bytes(std::size_t batch) const { return network_.plan(batch).peak_bytes; }

nn::HostTensor Classifier::classify(const nn::HostTensor& inputs) {
  const Shape want = {0, 1, patch_, patch_, patch_};
  const Shape& s = inputs.shape;
  if (s.size() != 5 || s[0] == 0 || s[1] != 1 || s[2] != patch_ || s[3] != patch_ || s[4] != patch_)
    fail("inputs " + to_string(s) + " must be [N, 1, " + std::to_string(patch_) + ", " + std::to_string(patch_) + ", " +
         std::to_string(patch_) + "] with N >= 1");
  return network_.run({inputs}).at(0);
}

Tensor Classifier::classify_on_device(ops::OccupancyModel model, const Tensor& grid, const Tensor& passes,
                                      Tensor probabilities) {
  const Shape& s = grid.shape();
  if (s.size() != 4 || s[0] == 0 || s[1] != patch_ || s[2] != patch_ || s[3] != patch_)
    fail("grid " + grid.describe() + " must be [N, " + std::to_string(patch_) + ", " + std::to_string(patch_) + ", " +
         std::to_string(patch_) + "] with N >= 1");
  if (probabilities.buffer().valid() && probabilities.shape() != Shape{s[0], classes_})
    fail("probabilities " + probabilities.describe() + " must be [" + std::to_string(s[0]) + ", " +
         std::to_string(classes_) + "]");
  // The queue is in order: this batch's input is written after the last run has read it.
  if (prepared_.shape() != s) prepared_ = ctx_->tensor(DType::f32, s);
  ops::occupancy_input(*ctx_, model, grid, passes, prepared_);
  std::map<std::string, Tensor> outputs{{output_, probabilities}};
  network_.run({{input_, prepared_.reshape({s[0], 1, patch_, patch_, patch_})}}, outputs);
  return outputs.at(output_);
}

nn::HostTensor Classifier::classify(ops::OccupancyModel model, const Tensor& grid, const Tensor& passes) {
  const Tensor p = classify_on_device(model, grid, passes);
  return {p.shape(), p.download<float>()};
}

}  // namespace umwelt::voxnet
