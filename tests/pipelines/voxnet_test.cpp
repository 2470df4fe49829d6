// VoxNet, VoxNet-LZ1 and VoxNet-LZ2 end to end on every backend: the ONNX models
// and PyTorch references written by tools/voxnet.py (tools/README.md), imported
// by host/onnx, run by voxnet::Classifier.
//
// Tolerance: the probabilities against PyTorch run in f64 on the same weights,
// |p - p64| <= 2e-5 + 1e-3 p64. The f32 logits carry the accumulation error of
// conv/FC sums of up to 13 824 products (LZ1's FC), i.e. <= (T + 2) eps sum|w x|
// per layer (docs/KERNELS.md) but about sqrt(T) eps in practice; a softmax
// passes a logit error d on as at most p (1 - p) 2d. The test data keep logits
// within a few units, so 2e-5 absolute is ~300x the typical error and still
// catches a wrong layer, a swapped axis or a mis-imported attribute, which move
// probabilities by 1e-2 or more.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "support/backends.hpp"
#include "support/compare.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/voxnet/classifier.hpp"

namespace umwelt::test {
namespace {

const std::string kDir = UMWELT_VOXNET_DIR;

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

// Largest violation of the tolerance (<= 0 passes) and the largest difference.
struct Agreement {
  double worst = -1, max_diff = 0;
};
Agreement agree(const std::vector<float>& got, const std::vector<double>& want) {
  Agreement a;
  for (std::size_t i = 0; i < got.size() && i < want.size(); ++i) {
    const double d = std::fabs(double(got[i]) - want[i]);
    a.max_diff = std::max(a.max_diff, d);
    a.worst = std::max(a.worst, d - (2e-5 + 1e-3 * std::fabs(want[i])));
    if (std::isnan(got[i])) a.worst = 1;
  }
  return a;
}

class VoxNet : public BackendTest {};

TEST_P(VoxNet, ImportedModelsMatchPyTorchAtBatch1And7) {
  struct Case {
    const char* model;
    int opset;
    std::vector<int> batches;
    std::size_t classes;
  };
  // opset 13 at batch 1 and 7; opset 9 (pre-13 Softmax, legacy attributes) at batch 7.
  const Case cases[] = {{"voxnet", 13, {1, 7}, 10}, {"voxnet", 9, {7}, 10}, {"lz1", 13, {1, 7}, 2},
                        {"lz1", 9, {7}, 2},         {"lz2", 13, {1, 7}, 2}, {"lz2", 9, {7}, 2}};
  for (const Case& c : cases) {
    const std::string name = std::string(c.model) + ".opset" + std::to_string(c.opset);
    onnx::Model m = onnx::load_model(kDir + "/" + name + ".onnx");
    voxnet::Classifier classifier(ctx(), std::move(m.graph));
    EXPECT_EQ(classifier.patch_size(), 32u) << name;
    EXPECT_EQ(classifier.classes(), c.classes) << name;
    for (int b : c.batches) {
      const std::string suffix = ".b" + std::to_string(b) + ".npy";
      const nn::HostTensor x = read(std::string(c.model) + ".input" + suffix);
      const nn::HostTensor y = classifier.classify(x);
      ASSERT_EQ(y.shape, (Shape{std::size_t(b), c.classes})) << name;
      const Agreement a = agree(y.data, read_f64(std::string(c.model) + ".output_f64" + suffix));
      EXPECT_LE(a.worst, 0.0) << name << " batch " << b << ": max |p - p_f64| = " << a.max_diff;
      std::printf("[ voxnet   ] %s %s batch %d: max |p - p_f64| = %.3g\n", GetParam().name.c_str(), name.c_str(), b,
                  a.max_diff);
      // Probabilities: each row sums to 1.
      for (int n = 0; n < b; ++n) {
        double s = 0;
        for (std::size_t k = 0; k < c.classes; ++k) s += y.data[n * c.classes + k];
        EXPECT_NEAR(s, 1.0, 1e-5) << name << " sample " << n;
      }
    }
  }
}

TEST_P(VoxNet, ClassifiesOccupancyGridsPreparedOnTheDevice) {
  onnx::Model m = onnx::load_model(kDir + "/voxnet.opset13.onnx");
  voxnet::Classifier classifier(ctx(), std::move(m.graph));
  // Hit and pass counts of 3 patches; the density input is (h - p) / (h + p + 2).
  const std::size_t n = 3, s = 32, count = n * s * s * s;
  std::vector<std::uint32_t> hits(count), passes(count);
  std::vector<float> prepared(count);
  std::uint32_t state = 12345;
  for (std::size_t i = 0; i < count; ++i) {
    state = state * 1664525u + 1013904223u;
    hits[i] = (state >> 8) % 4;
    passes[i] = (state >> 16) % 6;
    prepared[i] = (float(hits[i]) - float(passes[i])) / (float(hits[i]) + float(passes[i]) + 2.f);
  }
  Tensor th = ctx().tensor(DType::u32, {n, s, s, s}), tp = ctx().tensor(DType::u32, {n, s, s, s});
  th.upload(hits);
  tp.upload(passes);
  const nn::HostTensor from_grids = classifier.classify(ops::OccupancyModel::density, th, tp);
  const nn::HostTensor from_host = classifier.classify({{n, 1, s, s, s}, prepared});
  ASSERT_EQ(from_grids.shape, (Shape{n, 10}));
  for (std::size_t i = 0; i < from_host.data.size(); ++i)
    EXPECT_NEAR(from_grids.data[i], from_host.data[i], 1e-5) << i;

  // On the device end to end: the same bits as the host round trip of the
  // device-prepared input (download, then the host run).
  Tensor input = ctx().tensor(DType::f32, {n, s, s, s});
  ops::occupancy_input(ctx(), ops::OccupancyModel::density, th, tp, input);
  const nn::HostTensor round_trip = classifier.classify({{n, 1, s, s, s}, input.download<float>()});
  const Tensor on_device = classifier.classify_on_device(ops::OccupancyModel::density, th, tp);
  EXPECT_EQ(on_device.shape(), (Shape{n, 10}));
  EXPECT_TRUE(all_same(on_device.download<float>(), round_trip.data));
  EXPECT_TRUE(all_same(from_grids.data, round_trip.data));
  // Into the caller's tensor; a wrong one is refused by name.
  Tensor mine = ctx().tensor(DType::f32, {n, 10});
  const Tensor got = classifier.classify_on_device(ops::OccupancyModel::density, th, tp, mine);
  EXPECT_TRUE(all_same(mine.download<float>(), round_trip.data));
  ops::fill(ctx(), mine, 7.0);  // the same memory: what is written through one is read through the other
  EXPECT_EQ(got.download<float>().back(), 7.f);
  try {
    classifier.classify_on_device(ops::OccupancyModel::density, th, tp, ctx().tensor(DType::f32, {n, 2}));
    ADD_FAILURE() << "a [3, 2] output was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("probabilities"), std::string::npos) << e.what();
  }
  // A second batch of another size through the same classifier.
  const Tensor two = classifier.classify_on_device(ops::OccupancyModel::density, th.slice(0, 1, 3), tp.slice(0, 1, 3));
  const std::vector<float> two_host = two.download<float>();
  EXPECT_TRUE(all_same(two_host, std::vector<float>(round_trip.data.begin() + 10, round_trip.data.end())));
}

TEST_P(VoxNet, RefusesWhatIsNotAPatchClassifier) {
  // A 2-D convolution from ONNX's test data: input [N, C, H, W].
  onnx::Model m = onnx::load_model("/usr/share/libonnx-testdata/data/pytorch-converted/test_Conv2d/model.onnx");
  try {
    voxnet::Classifier c(ctx(), std::move(m.graph));
    ADD_FAILURE() << "a 2-D model was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
    EXPECT_NE(std::string(e.what()).find("[N, 1, S, S, S]"), std::string::npos) << e.what();
  }
  onnx::Model v = onnx::load_model(kDir + "/voxnet.opset13.onnx");
  voxnet::Classifier c(ctx(), std::move(v.graph));
  EXPECT_THROW(c.classify(nn::HostTensor{{2, 1, 16, 16, 16}, std::vector<float>(2 * 16 * 16 * 16)}), Error);
}

UMWELT_INSTANTIATE_BACKENDS(VoxNet);

}  // namespace
}  // namespace umwelt::test
