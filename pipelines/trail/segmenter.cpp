#include "umwelt/trail/segmenter.hpp"

#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include "umwelt/error.hpp"
#include "umwelt/ops.hpp"

namespace umwelt::trail {
namespace {

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::invalid_argument, "trail::Segmenter: " + why); }

std::vector<double> numbers(const std::string& key, const std::string& text, std::size_t n) {
  std::vector<double> v;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(x))
      fail("metadata `" + key + "`: `" + item + "` is not a finite number");
    v.push_back(x);
  }
  if (v.size() != n) fail("metadata `" + key + "` needs " + std::to_string(n) + " comma-separated numbers");
  return v;
}

std::string shape_text(const Shape& s) {
  std::string t = "[";
  for (std::size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
  return t + "]";
}

}  // namespace

SegmenterInput segmenter_input_from_metadata(const std::map<std::string, std::string>& md) {
  SegmenterInput in;
  if (auto it = md.find("input_order"); it != md.end()) {
    if (it->second == "rgb") in.image.source_channel = {2, 1, 0};
    else if (it->second == "bgr") in.image.source_channel = {0, 1, 2};
    else fail("metadata `input_order` must be rgb or bgr, not `" + it->second + "`");
  }
  if (auto it = md.find("input_mean"); it != md.end()) {
    const auto v = numbers("input_mean", it->second, 3);
    for (std::size_t c = 0; c < 3; ++c) in.image.mean[c] = static_cast<float>(v[c]);
  }
  if (auto it = md.find("input_std"); it != md.end()) {
    const auto v = numbers("input_std", it->second, 3);
    for (std::size_t c = 0; c < 3; ++c) {
      if (!(v[c] > 0)) fail("metadata `input_std` must be positive");
      in.image.scale[c] = static_cast<float>(1.0 / v[c]);
    }
  }
  if (auto it = md.find("input_resize"); it != md.end()) {
    if (it->second == "linear") in.image.resize = ops::ImageResize::linear;
    else if (it->second == "nearest") in.image.resize = ops::ImageResize::nearest;
    else fail("metadata `input_resize` must be linear or nearest, not `" + it->second + "`");
  }
  if (auto it = md.find("output_box"); it != md.end()) {
    const auto v = numbers("output_box", it->second, 4);
    if (!(v[0] >= 0 && v[1] >= 0 && v[2] <= 1 && v[3] <= 1 && v[0] < v[2] && v[1] < v[3]))
      fail("metadata `output_box` must be fractions x0 < x1, y0 < y1 in [0, 1]");
    for (std::size_t i = 0; i < 4; ++i) in.output_box[i] = v[i];
  }
  return in;
}

Segmenter::Segmenter(Context& ctx, nn::Graph graph, std::uint32_t classes, const SegmenterInput& input)
    : ctx_(&ctx), input_(input), net_(ctx, [&]() -> nn::Graph {
        if (graph.inputs().size() != 1 || graph.outputs().size() != 1)
          fail("the network must have one input and one output");
        in_shape_ = graph.shape(graph.inputs()[0]);
        out_shape_ = graph.shape(graph.outputs()[0].first);
        in_name_ = graph.values()[graph.inputs()[0]].name;
        out_name_ = graph.outputs()[0].second;
        if (in_shape_.size() != 4 || in_shape_[0] != 1 || in_shape_[1] != 3)
          fail("input " + shape_text(in_shape_) + " is not one RGB image [1, 3, H, W]");
        if (out_shape_.size() != 4 || out_shape_[0] != 1 || out_shape_[1] != classes)
          fail("output " + shape_text(out_shape_) + " is not class scores [1, " + std::to_string(classes) + ", h, w]");
        return std::move(graph);
      }()) {
  input_tensor_ = ctx.tensor(DType::f32, in_shape_);
  logp_ = ctx.tensor(DType::f32, out_shape_);
}

std::array<double, 4> Segmenter::box(std::uint32_t width, std::uint32_t height) const {
  const auto& b = input_.output_box;
  return {b[0] * width, b[1] * height, b[2] * width, b[3] * height};
}

const Tensor& Segmenter::run(std::span<const std::uint8_t> bgr, std::uint32_t width, std::uint32_t height) {
  if (width == 0 || height == 0 || bgr.size() != std::size_t{width} * height * 3)
    fail("a BGR image of " + std::to_string(width) + " x " + std::to_string(height) + " needs " +
         std::to_string(std::size_t{width} * height * 3) + " bytes, not " + std::to_string(bgr.size()));
  const ops::ImageLayout layout{width, height, 3};
  const std::size_t words = ops::image_words(layout);
  if (words_.numel() != words) words_ = ctx_->tensor(DType::u32, {words});
  std::vector<std::uint32_t> host(words, 0u);
  std::memcpy(host.data(), bgr.data(), bgr.size());
  words_.upload(host);
  ops::image_input(*ctx_, words_, layout, input_tensor_, input_.image);
  net_.run({{in_name_, input_tensor_}}, outputs_);
  ops::softmax(*ctx_, outputs_.at(out_name_), logp_, 1, true);
  return logp_;
}

}  // namespace umwelt::trail
