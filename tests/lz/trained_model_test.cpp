// The landing-zone detectors trained by tools/lz_train.py (CTest fixture lz_trained,
// the `ci` profile), imported by host/onnx and run by voxnet::Classifier on every
// backend, against the probabilities PyTorch computed for the same exported model
// on 8 validation patches (docs/LZ.md, "Training").
//
// Tolerance: |p - p_torch| <= 1e-4. Both sides are f32 with different summation
// orders; a trained logit carries an error of about sqrt(T) eps sum|w x| per layer
// (T <= 4096 terms in LZ2's FC), i.e. ~1e-5 of the logits' few-unit scale, and a
// softmax passes a logit error d on as at most p (1 - p) 2d <= d / 2. The largest
// difference seen is printed; it is far below the bound, while a wrong layer, a
// swapped axis or a mis-read attribute moves probabilities by 1e-2 or more.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "support/backends.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/voxnet/classifier.hpp"

namespace umwelt::test {
namespace {

const std::string kDir = UMWELT_LZ_MODEL_DIR;
constexpr double kTolerance = 1e-4;

nn::HostTensor read(const std::string& file) {
  const io::NpyArray a = io::read_npy(kDir + "/" + file);
  return {a.shape, io::to_f32(a)};
}

bool exists(const std::string& file) { return std::ifstream(kDir + "/" + file).good(); }

// The scores (class-1 probabilities) of the first n rows of a scores.csv.
std::vector<double> first_scores(const std::string& file, std::size_t n) {
  std::ifstream in(kDir + "/" + file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "index,label,score") << file;
  std::vector<double> scores;
  while (scores.size() < n && std::getline(in, line)) scores.push_back(std::stod(line.substr(line.rfind(',') + 1)));
  return scores;
}

// The models the fixture trained (the `ci` profile trains voxnet; a full run all three).
std::vector<std::string> trained_models() {
  std::vector<std::string> names;
  for (const char* name : {"lz1", "lz2", "voxnet"})
    if (exists(std::string(name) + ".onnx")) names.push_back(name);
  return names;
}

class TrainedModel : public BackendTest {};

TEST_P(TrainedModel, MatchesPyTorchOnValidationPatches) {
  const std::vector<std::string> names = trained_models();
  ASSERT_FALSE(names.empty()) << "no trained model in " << kDir;
  for (const std::string& name : names) {
    onnx::Model m = onnx::load_model(kDir + "/" + name + ".onnx");
    voxnet::Classifier classifier(ctx(), std::move(m.graph));
    EXPECT_EQ(classifier.patch_size(), 32u) << name;
    EXPECT_EQ(classifier.classes(), 2u) << name;
    const nn::HostTensor x = read(name + ".reference.input.npy");
    const nn::HostTensor want = read(name + ".reference.output.npy");
    ASSERT_EQ(x.shape, (Shape{8, 1, 32, 32, 32})) << name;
    ASSERT_EQ(want.shape, (Shape{8, 2})) << name;
    const nn::HostTensor got = classifier.classify(x);
    ASSERT_EQ(got.shape, want.shape) << name;
    double max_diff = 0;
    for (std::size_t i = 0; i < got.data.size(); ++i) {
      const double d = std::fabs(double(got.data[i]) - double(want.data[i]));
      max_diff = std::isnan(d) ? INFINITY : std::max(max_diff, d);
      EXPECT_LE(d, kTolerance) << name << " element " << i << ": " << got.data[i] << " vs PyTorch " << want.data[i];
    }
    std::printf("[ lz       ] %s trained %s: max |p - p_torch| = %.3g on 8 validation patches\n",
                GetParam().name.c_str(), name.c_str(), max_diff);
    // The validation scores without voting (the same patches first) are these class-1 probabilities.
    const std::vector<double> scores = first_scores(name + "-novote.scores.csv", 8);
    ASSERT_EQ(scores.size(), 8u) << name;
    for (std::size_t n = 0; n < 8; ++n) {
      EXPECT_NEAR(got.data[2 * n + 1], scores[n], kTolerance) << name << " patch " << n;
      EXPECT_NEAR(got.data[2 * n] + got.data[2 * n + 1], 1.0, 1e-5) << name << " patch " << n;
    }
  }
}

TEST_P(TrainedModel, RefusesWrongInputShapes) {
  // A model whose input is not one channel of a cube ([2, 3, 3, 4, 5], from ONNX's test data).
  onnx::Model conv = onnx::load_model("/usr/share/libonnx-testdata/data/pytorch-converted/test_Conv3d/model.onnx");
  try {
    voxnet::Classifier c(ctx(), std::move(conv.graph));
    ADD_FAILURE() << "a model with input [2, 3, 3, 4, 5] was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
    EXPECT_NE(std::string(e.what()).find("the input must be [N, 1, S, S, S], it is [2,3,3,4,5]"),
              std::string::npos)
        << e.what();
  }
  // Patches of another size than the trained model's 32^3 window.
  const std::vector<std::string> names = trained_models();
  ASSERT_FALSE(names.empty()) << "no trained model in " << kDir;
  onnx::Model m = onnx::load_model(kDir + "/" + names[0] + ".onnx");
  voxnet::Classifier classifier(ctx(), std::move(m.graph));
  try {
    classifier.classify(nn::HostTensor{{2, 1, 16, 16, 16}, std::vector<float>(2 * 16 * 16 * 16)});
    ADD_FAILURE() << "16^3 patches were accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
    EXPECT_NE(std::string(e.what()).find("[N, 1, 32, 32, 32]"), std::string::npos) << e.what();
  }
}

UMWELT_INSTANTIATE_BACKENDS(TrainedModel);

}  // namespace
}  // namespace umwelt::test
