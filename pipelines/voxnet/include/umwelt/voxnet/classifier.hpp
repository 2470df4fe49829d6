#pragma once
// VoxNet-style classification of occupancy patches (thesis 4.3-4.4): a network
// from [N, 1, S, S, S] occupancy input to [N, K] class probabilities, loaded
// once onto a Context and run on any number of patches. The network comes as
// an nn::Graph (e.g. from host/onnx); this class checks that it has the shape
// of a patch classifier and prepares the input from occupancy grids.
#include <cstddef>
#include <string>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/nn.hpp"
#include "umwelt/ops.hpp"

namespace umwelt::voxnet {

class UMWELT_API Classifier {
 public:
  // Throws Error(invalid_argument) unless `graph` has one input [B, 1, S, S, S]
  // and one output [B, K], and runs at any batch size.
  Classifier(Context& ctx, nn::Graph graph);

  std::size_t patch_size() const { return patch_; }  // S
  std::size_t classes() const { return classes_; }   // K

  // Probabilities [N, K] for network inputs [N, 1, S, S, S] (values already
  // prepared, e.g. (mu - 0.5) * 2). Runs in sub-batches when N patches do not
  // fit the device at once.
  nn::HostTensor classify(const nn::HostTensor& inputs);

  // The same from occupancy grids on the device: `grid` (and `passes` for the
  // density model) are [N, S, S, S] views, e.g. patches sliced from a map; the
  // input is prepared on the device by ops::occupancy_input and fed to the network
  // there. Returns the probabilities [N, K] as a device tensor of the context:
  // written into `probabilities` when it is given (contiguous f32 [N, K]), else a
  // new one. Returns once the work is queued (a download waits for it).
  Tensor classify_on_device(ops::OccupancyModel model, const Tensor& grid, const Tensor& passes = {},
                            Tensor probabilities = {});
  // classify_on_device, then the [N, K] probabilities downloaded.
  nn::HostTensor classify(ops::OccupancyModel model, const Tensor& grid, const Tensor& passes = {});

  // Device bytes: weights, and the activation arena for a batch of `batch`.
  std::uint64_t weight_bytes() const { return network_.constant_bytes(); }
  std::uint64_t activation_bytes(std::size_t batch) const;
  nn::Network& network() { return network_; }

 private:
  Context* ctx_;
  nn::Network network_;
  std::size_t patch_ = 0, classes_ = 0;
  std::string input_, output_;  // the network's input and output names
  Tensor prepared_;             // the network input, kept for the next batch of the same size
};

}  // namespace umwelt::voxnet
