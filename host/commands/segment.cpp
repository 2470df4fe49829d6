// `umwelt segment MODEL.onnx IMAGE [--out DIR] [--labels a,b,...] [--backend B]
// [--mean M0,M1,M2] [--std S0,S1,S2] [--nearest]`: semantic segmentation of one
// camera image. The image's bytes go to the device once; ops::image_input makes
// the network's input there (RGB order, resized to the model's input, normalised),
// the network runs, and an argmax over the classes (ops::reduce_axis) leaves only
// the label image to download. Writes DIR/labels.png (label ids) and
// DIR/segmentation.png (the image beside its labels, coloured per class).
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "commands/commands.hpp"
#include "commands/options.hpp"
#include "umwelt/file.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/sim/picture.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::cli {
namespace {
namespace fs = std::filesystem;

constexpr const char* kSegmentUsage =
    "usage: umwelt segment MODEL.onnx IMAGE [--out DIR] [--labels NAME,NAME,...] [--backend auto|cpu|opencl|vulkan]\n"
    "                      [--mean M0,M1,M2] [--std S0,S1,S2] [--nearest]\n"
    "  MODEL maps an RGB image [1, 3, H, W] to class scores [1, K, h, w]. The image (PNG, JPEG, ...) is\n"
    "  resized to H x W; each channel becomes (pixel - mean) / std, pixels in 0..255 (default: ImageNet's\n"
    "  statistics). Class names: --labels, else the model's metadata `labels` (comma separated), else ids.\n"
    "  Writes DIR/labels.png (8-bit label ids) and DIR/segmentation.png (DIR: the image's folder by default).\n";

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> parts;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) parts.push_back(item);
  return parts;
}

std::array<float, 3> three_reals(const std::string& option, const std::string& text, double lo) {
  const auto parts = split(text);
  if (parts.size() != 3)
    throw Error(ErrorCode::invalid_argument, option + " `" + text + "`: expected three comma-separated numbers");
  std::array<float, 3> v{};
  for (std::size_t i = 0; i < 3; ++i) v[i] = static_cast<float>(parse_real(option, parts[i], lo, 1e6));
  return v;
}

// A distinct colour per class (BGR): hues spread by the golden angle.
std::vector<std::array<std::uint8_t, 3>> palette(std::size_t classes) {
  std::vector<std::array<std::uint8_t, 3>> p;
  for (std::size_t k = 0; k < classes; ++k) {
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(double((k * 137) % 180), 200.0, k % 2 ? 170.0 : 240.0)), bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const auto c = bgr.at<cv::Vec3b>(0, 0);
    p.push_back({c[0], c[1], c[2]});
  }
  return p;
}

}  // namespace

int segment(const std::vector<std::string>& args) {
  std::string model_path, image_path, out, backend, labels_arg;
  std::array<float, 3> mean{123.675f, 116.28f, 103.53f}, stdev{58.395f, 57.12f, 57.375f};
  bool nearest = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw Error(ErrorCode::invalid_argument, a + " needs a value\n" + kSegmentUsage);
      return args[++i];
    };
    if (a == "--out") out = value();
    else if (a == "--backend") backend = value();
    else if (a == "--labels") labels_arg = value();
    else if (a == "--mean") mean = three_reals("--mean", value(), -1e6);
    else if (a == "--std") stdev = three_reals("--std", value(), 1e-6);
    else if (a == "--nearest") nearest = true;
    else if (a == "--help") { std::fputs(kSegmentUsage, stdout); return 0; }
    else if (a.rfind("--", 0) != 0 && model_path.empty()) model_path = a;
    else if (a.rfind("--", 0) != 0 && image_path.empty()) image_path = a;
    else {
      std::fprintf(stderr, "umwelt segment: unexpected argument `%s`\n%s", a.c_str(), kSegmentUsage);
      return 2;
    }
  }
  if (model_path.empty() || image_path.empty()) {
    std::fputs(kSegmentUsage, stderr);
    return 2;
  }
  if (out.empty()) out = fs::path(image_path).parent_path().empty() ? "." : fs::path(image_path).parent_path().string();
  check_writable_folder(out);

  const cv::Mat image = cv::imread(image_path, cv::IMREAD_COLOR);
  if (image.empty())
    throw Error(ErrorCode::invalid_argument, image_path + ": not an image OpenCV can read (missing, or not PNG/JPEG/...)");
  onnx::Model model = onnx::load_model(model_path);
  const nn::Graph& g = model.graph;
  if (g.inputs().size() != 1 || g.outputs().size() != 1)
    throw Error(ErrorCode::invalid_argument, model_path + ": `umwelt segment` needs a model of one input and one output");
  const Shape in_shape = g.shape(g.inputs()[0]), out_shape = g.shape(g.outputs()[0].first);
  if (in_shape.size() != 4 || in_shape[0] != 1 || in_shape[1] != 3)
    throw Error(ErrorCode::invalid_argument, model_path + ": input " + to_string(in_shape) + " is not one RGB image [1, 3, H, W]");
  if (out_shape.size() != 4 || out_shape[0] != 1 || out_shape[1] < 1 || out_shape[1] > 255)
    throw Error(ErrorCode::invalid_argument,
                model_path + ": output " + to_string(out_shape) + " is not class scores [1, K, h, w] with 1 <= K <= 255");
  const std::size_t classes = out_shape[1], oh = out_shape[2], ow = out_shape[3];
  std::vector<std::string> names = split(labels_arg.empty() && model.metadata.count("labels") ? model.metadata.at("labels") : labels_arg);
  if (!labels_arg.empty() && names.size() != classes)
    throw Error(ErrorCode::invalid_argument, "--labels names " + std::to_string(names.size()) + " classes; the model has " +
                                                 std::to_string(classes));
  if (names.size() != classes) {
    names.clear();
    for (std::size_t k = 0; k < classes; ++k) names.push_back("class " + std::to_string(k));
  }

  ContextOptions co;
  co.backend = backend;
  Context ctx(co);
  nn::Network net(ctx, std::move(model.graph));
  std::printf("model %s: %zu layers, %llu bytes of weights, input %s, output %s, on %s `%s`\n", model_path.c_str(),
              net.graph().layers().size(), static_cast<unsigned long long>(net.constant_bytes()),
              to_string(in_shape).c_str(), to_string(out_shape).c_str(), std::string(to_string(ctx.backend())).c_str(),
              ctx.device().name.c_str());

  // The image's rows, contiguous, as little-endian u32 words.
  const cv::Mat bgr = image.isContinuous() ? image : image.clone();
  ops::ImageLayout layout{static_cast<std::uint32_t>(bgr.cols), static_cast<std::uint32_t>(bgr.rows), 3};
  std::vector<std::uint32_t> words(ops::image_words(layout), 0u);
  std::memcpy(words.data(), bgr.data, bgr.total() * bgr.elemSize());
  ops::ImageInputOptions io;
  io.source_channel = {2, 1, 0};  // OpenCV's BGR to the network's RGB
  io.mean = mean;
  for (std::size_t c = 0; c < 3; ++c) io.scale[c] = 1.f / stdev[c];
  io.resize = nearest ? ops::ImageResize::nearest : ops::ImageResize::linear;

  // Everything that follows runs twice: the first run builds what the backend
  // builds on first use, the second is the one timed.
  Tensor src = ctx.tensor(DType::u32, {words.size()}), input = ctx.tensor(DType::f32, in_shape);
  Tensor labels = ctx.tensor(DType::u32, {oh * ow});
  std::map<std::string, Tensor> outputs;
  std::vector<std::uint32_t> ids;
  double ms = 0;
  for (int run = 0; run < 2; ++run) {
    const auto start = std::chrono::steady_clock::now();
    src.upload(words);
    ops::image_input(ctx, src, layout, input, io);
    net.run({{model.input_names[0], input}}, outputs);
    const Tensor& scores = outputs.at(model.output_names[0]);
    ops::reduce_axis(ctx, ops::ReduceOp::argmax, scores.reshape({classes, oh * ow}), 0, labels);
    ids = labels.download<std::uint32_t>();
    ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }
  std::printf("image %s: %d x %d -> input %zu x %zu -> labels %zu x %zu; %.2f ms (upload, input, network, argmax, download)\n",
              image_path.c_str(), bgr.cols, bgr.rows, in_shape[3], in_shape[2], ow, oh, ms);

  std::vector<std::size_t> count(classes, 0);
  std::vector<std::uint8_t> label_bytes(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    label_bytes[i] = static_cast<std::uint8_t>(ids[i]);
    ++count[ids[i] < classes ? ids[i] : 0];
  }
  for (std::size_t k = 0; k < classes; ++k)
    std::printf("  %-20s %6.2f %% of pixels\n", names[k].c_str(), 100.0 * double(count[k]) / double(ids.size()));
  cv::Mat shown;
  cv::resize(bgr, shown, cv::Size(static_cast<int>(ow), static_cast<int>(oh)), 0, 0, cv::INTER_AREA);
  const std::vector<std::uint8_t> shown_bytes(shown.data, shown.data + shown.total() * shown.elemSize());
  const std::string labels_png = (fs::path(out) / "labels.png").string();
  const std::string picture_png = (fs::path(out) / "segmentation.png").string();
  sim::write_png(labels_png, label_bytes, static_cast<int>(ow), static_cast<int>(oh), 1);
  sim::write_image_and_labels_png(picture_png, shown_bytes, label_bytes, static_cast<int>(ow), static_cast<int>(oh),
                                  palette(classes));
  std::printf("wrote %s and %s\n", labels_png.c_str(), picture_png.c_str());
  return 0;
}

}  // namespace umwelt::cli
