#pragma once
// The three baselines of thesis 4.4.2, on the same patches as the networks
// (docs/LZ.md, "Baselines"). Each scores a patch: higher = safer.
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/lz_baselines/dataset.hpp"

namespace umwelt::lz_baselines {

class UMWELT_API Baseline {
 public:
  virtual ~Baseline();
  virtual std::string name() const = 0;
  // What of a dataset the method reads.
  virtual DatasetParts parts(const std::string& model) const = 0;
  virtual void train(const Dataset& train) = 0;
  // One score per patch of `data`; throws if the method needs training and has none.
  virtual std::vector<float> score(const Dataset& data) const = 0;
};

// 1. The robust plane fit: IRLS (weighted total least squares, Cauchy weights), score
// = -(sum of the point-to-plane residuals, each clipped at 0.1 m). Needs no training.
class UMWELT_API PlaneFit final : public Baseline {
 public:
  std::string name() const override { return "plane"; }
  DatasetParts parts(const std::string& model) const override;
  void train(const Dataset&) override {}
  std::vector<float> score(const Dataset& data) const override;
  // The score of one patch's points.
  static float score_points(const Point* points, std::size_t count);
};

struct ForestParams {
  int trees = 20;
  // Nodes with fewer samples are not split: 2 splits as long as a split helps
  // (the thesis's "no maximum depth", scikit-learn's default).
  int min_samples_split = 2;
};

// The forest both learned baselines use: cv::ml::RTrees behind a small interface
// (OpenCV stays private). score = the share of trees voting safe.
class UMWELT_API Forest {
 public:
  explicit Forest(ForestParams params = {});
  ~Forest();
  Forest(Forest&&) noexcept;
  Forest& operator=(Forest&&) noexcept;
  // samples: rows x features, row-major; labels: 0 or 1 per row (both present).
  void train(const std::vector<float>& samples, std::size_t features, const std::vector<float>& labels);
  std::vector<float> score(const std::vector<float>& samples, std::size_t features) const;
  bool trained() const;
  // OpenCV's own file format (YAML); written all or nothing. load() throws
  // umwelt::Error naming the file when it is missing or holds no trained forest.
  void save(const std::string& path) const;
  void load(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// 2. A random forest on the 32768 raw occupancy values of input_<model>.npy.
class UMWELT_API VoxelForest final : public Baseline {
 public:
  explicit VoxelForest(ForestParams params = {}) : forest_(params) {}
  std::string name() const override { return "forest"; }
  DatasetParts parts(const std::string& model) const override;
  void train(const Dataset& train) override;
  std::vector<float> score(const Dataset& data) const override;
  void save(const std::string& path) const { forest_.save(path); }
  void load(const std::string& path) { forest_.load(path); }

 private:
  Forest forest_;
};

// The per-voxel features of the bag of words, in this order (docs/LZ.md).
inline constexpr int kVoxelFeatures = 10;
// The features of every voxel of a patch that holds points; row-major [voxels x 10].
UMWELT_API std::vector<float> voxel_features(const Point* points, std::size_t count);

struct BagOfWordsParams {
  int words = 512;
  int codebook_patches_every = 4;    // a quarter of the training patches build the codebook
  int max_codebook_samples = 40000;  // feature vectors k-means sees at most (evenly taken)
  int soft_neighbours = 4;           // each vector votes for its k nearest words
  ForestParams forest;
};

// 3. Bag of words: per-voxel features, a k-means codebook, soft quantisation and a
// random forest on the normalised histograms.
class UMWELT_API BagOfWords final : public Baseline {
 public:
  explicit BagOfWords(BagOfWordsParams params = {});
  std::string name() const override { return "bow"; }
  DatasetParts parts(const std::string& model) const override;
  void train(const Dataset& train) override;
  std::vector<float> score(const Dataset& data) const override;
  // The normalised histogram of one patch (after train()).
  std::vector<float> histogram(const Point* points, std::size_t count) const;

 private:
  BagOfWordsParams params_;
  std::vector<float> mean_, scale_;  // feature standardisation, from the codebook's samples
  std::vector<float> words_;         // [words x 10], standardised
  int word_count_ = 0;
  float sigma_ = 1;  // the Gaussian width of the soft votes
  Forest forest_;
};

// "plane", "forest" or "bow"; anything else throws umwelt::Error.
UMWELT_API std::unique_ptr<Baseline> make_baseline(const std::string& name);

}  // namespace umwelt::lz_baselines
