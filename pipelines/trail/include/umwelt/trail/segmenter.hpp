#pragma once
// Per-pixel class log-probabilities of a camera frame on the device: the 8-bit
// image goes up once, ops::image_input resizes and normalises it to the
// network's input, the FCN (dark-fcn, cnns-fcn: an nn::Graph from ONNX) gives
// class scores, and a log-softmax over the channels gives what the label
// projection adds up (thesis 5.3.2-5.3.3).
#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/image.hpp"
#include "umwelt/nn.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::trail {

// What the network was trained on (tools/trail_train.py writes it into the ONNX
// metadata; docs/SEGMENTATION.md).
struct SegmenterInput {
  ops::ImageInputOptions image;  // channel order, mean, scale, resize
  // The part of the full image the output covers, as fractions of its width and
  // height (x0, y0, x1, y1): the whole image unless the network crops.
  std::array<double, 4> output_box{0, 0, 1, 1};
};

// Reads `input_order` (rgb | bgr), `input_mean`, `input_std` (three numbers in
// 0..255 pixel units), `input_resize` (linear | nearest) and `output_box` (four
// fractions) from ONNX metadata props; absent keys keep the defaults (RGB, 0..1
// scaling, linear, the whole image). A malformed value is an error naming the key.
UMWELT_API SegmenterInput segmenter_input_from_metadata(const std::map<std::string, std::string>& metadata);

class UMWELT_API Segmenter {
 public:
  // The graph must take one [1, 3, H, W] image and give one [1, K, h, w] of class
  // scores with K == classes; anything else is refused, naming the shapes.
  Segmenter(Context& ctx, nn::Graph graph, std::uint32_t classes, const SegmenterInput& input = {});

  // A BGR image (height x width x 3 bytes, rows contiguous) to log-probabilities
  // f32 [1, K, h, w] on the device (valid until the next run). Queued, not waited on.
  const Tensor& run(std::span<const std::uint8_t> bgr, std::uint32_t width, std::uint32_t height);
  // The output's box in pixels of a width x height image (x0, y0, x1, y1).
  std::array<double, 4> box(std::uint32_t width, std::uint32_t height) const;

  const Shape& input_shape() const { return in_shape_; }
  const Shape& output_shape() const { return out_shape_; }
  nn::Network& network() { return net_; }

 private:
  Context* ctx_;
  SegmenterInput input_;
  Shape in_shape_, out_shape_;
  std::string in_name_, out_name_;
  nn::Network net_;
  Tensor words_, input_tensor_, logp_;
  std::map<std::string, Tensor> outputs_;
  ops::ImageLayout layout_{};
};

}  // namespace umwelt::trail
