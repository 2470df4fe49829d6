// The trail segmentation networks trained by tools/trail_train.py (CTest fixture
// trail_trained, the `ci` profile), imported by host/onnx and run on every backend:
//  - the network input made by ops::image_input from the validation frame's PNG, following
//    the model's metadata (input_order, input_mean, input_std, input_resize), equals the
//    input PyTorch trained and evaluated on (tools/trail_train.py network_input);
//  - the logits against PyTorch's in f64 on the same weights, within docs/SEGMENTATION.md's
//    bound: |y - y64| <= 2e-4 rms(y64) + 1e-3 |y64| for >= 99.9 % of them, and the argmax
//    labels equal at >= 99.9 % of the pixels.
// Input tolerance: 1e-4 in normalised units (0.006 of a pixel level): both sides
// interpolate the same 8-bit values with the same weights in f32; a wrong channel order,
// mean, std or resize mode is off by >= 0.1 at most pixels.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/backends.hpp"
#include "umwelt/image.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::test {
namespace {

const std::string kDir = UMWELT_TRAIL_MODEL_DIR;

nn::HostTensor read(const std::string& file) {
  const io::NpyArray a = io::read_npy(kDir + "/" + file);
  return {a.shape, io::to_f32(a)};
}

std::vector<double> read_f64(const std::string& file) {
  const io::NpyArray a = io::read_npy(kDir + "/" + file);
  EXPECT_EQ(a.type, io::NpyType::f64) << file;
  std::vector<double> v(a.bytes.size() / sizeof(double));
  std::memcpy(v.data(), a.bytes.data(), a.bytes.size());
  return v;
}

std::vector<float> floats(const std::string& text) {
  std::vector<float> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(std::stof(item));
  return v;
}

bool exists(const std::string& file) { return std::ifstream(kDir + "/" + file).good(); }

class TrailTrained : public BackendTest {
 protected:
  void check(const std::string& name) {
    if (!exists(name + ".onnx")) GTEST_SKIP() << "no trained " << name << " in " << kDir << " (not in the profile)";
    onnx::Model m = onnx::load_model(kDir + "/" + name + ".onnx");
    const auto& meta = m.metadata;
    for (const char* key : {"labels", "input_order", "input_mean", "input_std", "input_resize", "output", "output_box"})
      ASSERT_TRUE(meta.count(key)) << name << ": metadata has no " << key;
    EXPECT_EQ(meta.at("labels"),
              "smooth_trail,grass,rough_trail,puddle,obstacle,low_vegetation,high_vegetation,sky");
    EXPECT_EQ(meta.at("input_order"), "rgb");
    EXPECT_EQ(meta.at("input_resize"), "linear");
    EXPECT_EQ(meta.at("output"), "logits");
    const std::vector<float> mean = floats(meta.at("input_mean")), stdev = floats(meta.at("input_std")),
                             box = floats(meta.at("output_box"));
    ASSERT_EQ(mean.size(), 3u);
    ASSERT_EQ(stdev.size(), 3u);
    ASSERT_EQ(box.size(), 4u);
    EXPECT_TRUE(0 <= box[0] && box[0] < box[2] && box[2] <= 1 && 0 <= box[1] && box[1] < box[3] && box[3] <= 1)
        << meta.at("output_box");

    const nn::HostTensor x = read(name + ".reference.input.npy");
    ASSERT_EQ(x.shape.size(), 4u);
    ASSERT_EQ(x.shape[1], 3u);
    const std::size_t frames = x.shape[0], h = x.shape[2], w = x.shape[3];
    nn::Network net(ctx(), std::move(m.graph));

    // The input from the PNGs by the metadata's convention, on the device.
    double max_in = 0;
    for (std::size_t n = 0; n < frames; ++n) {
      const cv::Mat bgr = cv::imread(kDir + "/" + name + ".reference." + std::to_string(n) + ".png", cv::IMREAD_COLOR);
      ASSERT_FALSE(bgr.empty()) << name << " reference frame " << n;
      ASSERT_TRUE(bgr.isContinuous());
      ops::ImageLayout layout{static_cast<std::uint32_t>(bgr.cols), static_cast<std::uint32_t>(bgr.rows), 3};
      std::vector<std::uint32_t> words(ops::image_words(layout), 0u);
      std::memcpy(words.data(), bgr.data, bgr.total() * bgr.elemSize());
      ops::ImageInputOptions io;
      io.source_channel = {2, 1, 0};  // input_order rgb from OpenCV's BGR
      for (std::size_t c = 0; c < 3; ++c) {
        io.mean[c] = mean[c];
        io.scale[c] = 1.f / stdev[c];
      }
      io.resize = ops::ImageResize::linear;
      Tensor src = ctx().tensor(DType::u32, {words.size()}), input = ctx().tensor(DType::f32, {1, 3, h, w});
      src.upload(words);
      ops::image_input(ctx(), src, layout, input, io);
      const std::vector<float> got = input.download<float>();
      for (std::size_t i = 0; i < got.size(); ++i) {
        const double d = std::fabs(double(got[i]) - double(x.data[n * got.size() + i]));
        max_in = std::max(max_in, std::isnan(d) ? INFINITY : d);
      }
    }
    EXPECT_LE(max_in, 1e-4) << name << ": ops::image_input does not make the input PyTorch trained on";

    // The logits of the reference input (batch 1, as exported) against PyTorch in f64.
    const std::vector<double> want = read_f64(name + ".reference.output_f64.npy");
    const std::size_t plane_in = 3 * h * w;
    std::vector<float> y;
    Shape out_shape;
    for (std::size_t n = 0; n < frames; ++n) {
      nn::HostTensor one{{1, 3, h, w}, std::vector<float>(x.data.begin() + n * plane_in,
                                                           x.data.begin() + (n + 1) * plane_in)};
      const auto r = net.run({one});
      ASSERT_EQ(r.size(), 1u);
      out_shape = r[0].shape;
      y.insert(y.end(), r[0].data.begin(), r[0].data.end());
    }
    ASSERT_EQ(out_shape.size(), 4u);
    ASSERT_EQ(out_shape[1], 8u) << name;
    ASSERT_EQ(y.size(), want.size()) << name;
    double rms = 0;
    for (double v : want) rms += v * v;
    rms = std::sqrt(rms / double(want.size()));
    double max_diff = 0;
    std::size_t outside = 0, same = 0, pixels = 0;
    for (std::size_t i = 0; i < want.size(); ++i) {
      const double d = std::fabs(double(y[i]) - want[i]);
      max_diff = std::max(max_diff, std::isnan(d) ? INFINITY : d);
      outside += !(d <= 2e-4 * rms + 1e-3 * std::fabs(want[i]));
    }
    const std::size_t k = 8, plane = out_shape[2] * out_shape[3];
    for (std::size_t n = 0; n < frames; ++n)
      for (std::size_t p = 0; p < plane; ++p, ++pixels) {
        std::size_t a = 0, b = 0;
        for (std::size_t c = 1; c < k; ++c) {
          const std::size_t i = (n * k + c) * plane + p;
          if (y[i] > y[(n * k + a) * plane + p]) a = c;
          if (want[i] > want[(n * k + b) * plane + p]) b = c;
        }
        same += a == b;
      }
    EXPECT_LE(double(outside), 1e-3 * double(want.size()))
        << name << ": " << outside << " of " << want.size() << " logits outside the bound; max |y - y_f64| = "
        << max_diff << " (rms " << rms << ")";
    EXPECT_GE(double(same), 0.999 * double(pixels)) << name << ": labels differ from PyTorch's";
    std::printf("[ trail    ] %s trained %s: input max diff %.3g; logits max |y - y_f64| = %.3g (rms %.3g), %zu "
                "outside the bound, labels equal at %.4f %% of %zu pixels\n",
                GetParam().name.c_str(), name.c_str(), max_in, max_diff, rms, outside,
                100.0 * double(same) / double(pixels), pixels);
  }
};

TEST_P(TrailTrained, darkfcn) { check("darkfcn"); }
TEST_P(TrailTrained, cnnsfcn) { check("cnnsfcn"); }

}  // namespace

UMWELT_INSTANTIATE_BACKENDS(TrailTrained);

}  // namespace umwelt::test
