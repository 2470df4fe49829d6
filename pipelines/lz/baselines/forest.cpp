// The random forest of baselines 2 and 3 (cv::ml::RTrees), and baseline 2 itself:
// the forest on the raw occupancy voxels.
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>
#include <sstream>

#include "seeded_rng.hpp"
#include "umwelt/error.hpp"
#include "umwelt/file.hpp"
#include "umwelt/lz_baselines/baselines.hpp"

namespace umwelt::lz_baselines {

struct Forest::Impl {
  ForestParams params;
  cv::Ptr<cv::ml::RTrees> trees;
};

Forest::Forest(ForestParams params) : impl_(std::make_unique<Impl>()) { impl_->params = params; }
Forest::~Forest() = default;
Forest::Forest(Forest&&) noexcept = default;
Forest& Forest::operator=(Forest&&) noexcept = default;

bool Forest::trained() const { return impl_->trees && impl_->trees->isTrained(); }

void Forest::train(const std::vector<float>& samples, std::size_t features, const std::vector<float>& labels) {
  if (features == 0 || samples.size() != labels.size() * features)
    throw Error(ErrorCode::invalid_argument, "forest: " + std::to_string(samples.size()) + " values are not " +
                                                 std::to_string(labels.size()) + " samples of " +
                                                 std::to_string(features) + " features");
  bool seen[2] = {false, false};
  cv::Mat responses(int(labels.size()), 1, CV_32S);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const int y = labels[i] == 1.f ? 1 : 0;
    seen[y] = true;
    responses.at<int>(int(i)) = y;
  }
  if (!seen[0] || !seen[1])
    throw Error(ErrorCode::invalid_argument, "forest: the training patches must hold both safe and unsafe ones");
  auto t = cv::ml::RTrees::create();
  // "No maximum depth": OpenCV caps a tree's depth at 25, deeper than the trees a
  // few thousand patches grow in practice; nodes split down to min_samples_split.
  t->setMaxDepth(25);
  t->setMinSampleCount(impl_->params.min_samples_split);
  t->setRegressionAccuracy(0);
  t->setUseSurrogates(false);
  t->setCalculateVarImportance(false);
  t->setActiveVarCount(0);  // sqrt(features) per split, as scikit-learn's default
  t->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, impl_->params.trees, 0));
  const cv::Mat x(int(labels.size()), int(features), CV_32F, const_cast<float*>(samples.data()));
  try {
    const detail::SeededOpenCvRng seeded(0x666f72657374ull);  // the same bootstrap samples every run
    t->train(cv::ml::TrainData::create(x, cv::ml::ROW_SAMPLE, responses));
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::invalid_argument, std::string("forest: OpenCV could not train it: ") + e.what());
  }
  impl_->trees = t;
}

std::vector<float> Forest::score(const std::vector<float>& samples, std::size_t features) const {
  if (!trained()) throw Error(ErrorCode::invalid_argument, "forest: score() before train() or load()");
  if (int(features) != impl_->trees->getVarCount())
    throw Error(ErrorCode::invalid_argument, "forest: samples of " + std::to_string(features) +
                                                 " features, the forest was trained on " +
                                                 std::to_string(impl_->trees->getVarCount()));
  const std::size_t n = samples.size() / features;
  std::vector<float> s(n, 0.f);
  if (n == 0) return s;
  const cv::Mat x(int(n), int(features), CV_32F, const_cast<float*>(samples.data()));
  cv::Mat votes;  // row 0: the class labels; row 1 + i: sample i's votes per class
  impl_->trees->getVotes(x, votes, 0);
  int safe_col = -1;
  for (int c = 0; c < votes.cols; ++c)
    if (votes.at<int>(0, c) == 1) safe_col = c;
  for (std::size_t i = 0; i < n; ++i) {
    int total = 0;
    for (int c = 0; c < votes.cols; ++c) total += votes.at<int>(int(i) + 1, c);
    if (safe_col >= 0 && total > 0) s[i] = float(votes.at<int>(int(i) + 1, safe_col)) / float(total);
  }
  return s;
}

void Forest::save(const std::string& path) const {
  if (!trained()) throw Error(ErrorCode::invalid_argument, path + ": no trained forest to save");
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "opencv_ml_rtrees" << "{";
  impl_->trees->write(fs);
  fs << "}";
  write_file(path, fs.releaseAndGetString());
}

void Forest::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::io, path + ": cannot read the forest (missing or unreadable)");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  cv::Ptr<cv::ml::RTrees> t = cv::ml::RTrees::create();
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw Error(ErrorCode::invalid_argument, path + ": not an OpenCV file storage (YAML/XML)");
    t->read(fs.getFirstTopLevelNode());
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::invalid_argument, path + ": not a saved forest (" + e.err + ")");
  }
  if (!t->isTrained() || t->getRoots().empty())
    throw Error(ErrorCode::invalid_argument, path + ": holds no trained forest");
  impl_->trees = t;
}

DatasetParts VoxelForest::parts(const std::string& model) const { return {true, false, model}; }

void VoxelForest::train(const Dataset& train) {
  if (train.input.size() != train.patches * kVoxels)
    throw Error(ErrorCode::invalid_argument, train.dir + ": the forest needs the inputs (input_<model>.npy)");
  forest_.train(train.input, kVoxels, train.labels);
}

std::vector<float> VoxelForest::score(const Dataset& data) const {
  if (data.input.size() != data.patches * kVoxels)
    throw Error(ErrorCode::invalid_argument, data.dir + ": the forest needs the inputs (input_<model>.npy)");
  return forest_.score(data.input, kVoxels);
}

}  // namespace umwelt::lz_baselines
