// The thesis's 2D segmentation networks (ENet, dark-fcn, cnns-fcn, ScoutNet) end to
// end on every backend: the ONNX models and PyTorch references written by
// tools/segnets.py, imported by host/onnx and run by the network executor.
//
// Tolerance: the logits against PyTorch run in f64 on the same weights,
// |y - y64| <= 2e-4 rms(y64) + 1e-3 |y64| for at least 99.9 % of them. PyTorch's own
// f32 run is within ~1e-5 rms of its f64 run (tools/segnets.py prints it): the
// bound leaves room for another summation order over 20-90 layers (ENet: 4608-term
// 3x3 sums). Which element of a pooling window is the maximum is not continuous:
// where two lie within f32 rounding of each other, any correct f32 run may pick
// either (seen once: ENet 360 x 480, one window of 43 200, moving 0.02 % of the
// logits by up to 5 % of their rms), hence the 0.1 % allowance. A wrong layer, index
// or attribute moves most of the logits by a sizeable part of their rms.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "support/backends.hpp"
#include "support/compare.hpp"
#include "umwelt/image.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::test {
namespace {

const std::string kDir = UMWELT_SEGNETS_DIR;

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

class SegNets : public BackendTest {
 protected:
  void check(const std::string& model, const Shape& input, const Shape& output) {
    const auto start = std::chrono::steady_clock::now();
    onnx::Model m = onnx::load_model(kDir + "/" + model + ".opset13.onnx");
    nn::Network net(ctx(), std::move(m.graph));
    const nn::HostTensor x = read(model + ".input.npy");
    ASSERT_EQ(x.shape, input) << model;
    const auto y = net.run({x});
    ASSERT_EQ(y.size(), 1u);
    ASSERT_EQ(y[0].shape, output) << model;
    const auto want = read_f64(model + ".output_f64.npy");
    ASSERT_EQ(want.size(), y[0].data.size());
    double rms = 0;
    for (double w : want) rms += w * w;
    rms = std::sqrt(rms / double(want.size()));
    double max_diff = 0;
    std::size_t argmax_same = 0, pixels = 0, outside = 0;
    const std::size_t k = output[1], plane = output[2] * output[3];
    for (std::size_t i = 0; i < want.size(); ++i) {
      const double d = std::fabs(double(y[0].data[i]) - want[i]);
      max_diff = std::max(max_diff, std::isnan(d) ? INFINITY : d);
      outside += !(d <= 2e-4 * rms + 1e-3 * std::fabs(want[i]));
    }
    // The label image: the argmax over classes of every pixel.
    for (std::size_t n = 0; n < output[0]; ++n)
      for (std::size_t p = 0; p < plane; ++p, ++pixels) {
        std::size_t a = 0, b = 0;
        for (std::size_t c = 1; c < k; ++c) {
          const std::size_t i = (n * k + c) * plane + p;
          if (y[0].data[i] > y[0].data[(n * k + a) * plane + p]) a = c;
          if (want[i] > want[(n * k + b) * plane + p]) b = c;
        }
        argmax_same += a == b;
      }
    EXPECT_LE(double(outside), 1e-3 * double(want.size()))
        << model << ": " << outside << " of " << want.size() << " logits outside the bound; max |y - y_f64| = " << max_diff
        << " (rms " << rms << ")";
    EXPECT_GE(double(argmax_same), 0.999 * double(pixels)) << model << ": labels differ from PyTorch's";
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("[ segnets  ] %s %s: max |y - y_f64| = %.3g (rms %.3g), %zu outside the bound, labels equal at %.4f %% "
                "of pixels, %.1f s\n",
                GetParam().name.c_str(), model.c_str(), max_diff, rms, outside,
                100.0 * double(argmax_same) / double(pixels), s);
  }
};

// One test per model, named as tools/segnets.py names it (ctest runs each on its own).
TEST_P(SegNets, darkfcn) { check("darkfcn", {1, 3, 300, 300}, {1, 8, 300, 300}); }
TEST_P(SegNets, darkfcn448) { check("darkfcn448", {1, 3, 448, 448}, {1, 8, 448, 448}); }
TEST_P(SegNets, cnnsfcn) { check("cnnsfcn", {1, 3, 227, 227}, {1, 8, 109, 109}); }
TEST_P(SegNets, enet) { check("enet", {1, 3, 512, 512}, {1, 4, 512, 512}); }
TEST_P(SegNets, enet360) { check("enet360", {1, 3, 360, 480}, {1, 4, 360, 480}); }
TEST_P(SegNets, scoutnet) { check("scoutnet", {4, 3, 448, 448}, {4, 2, 28, 28}); }  // four patches of 896^2

}  // namespace

UMWELT_INSTANTIATE_BACKENDS(SegNets);

}  // namespace umwelt::test
