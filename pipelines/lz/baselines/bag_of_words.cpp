// Baseline 3: a bag of words of per-voxel point features (thesis 4.4.2; the
// features are listed in docs/LZ.md, "Baselines").
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "geometry.hpp"
#include "seeded_rng.hpp"
#include "umwelt/error.hpp"
#include "umwelt/lz_baselines/baselines.hpp"

namespace umwelt::lz_baselines {
namespace {

constexpr int kN = kGridSize;

struct Voxel {
  int x, y, z;
  detail::Moments m;
  double range_sum = 0, range_sq = 0;
};

int voxel_coord(float v) {
  const float c = std::floor(v / kResolution);
  return c >= 0 && c < float(kN) ? int(c) : -1;
}

// The moments of the voxels within `radius` (in voxels) of v, over the occupied ones.
detail::Moments neighbourhood(const std::vector<Voxel>& voxels, const std::vector<int>& slot, const Voxel& v,
                              int radius) {
  detail::Moments m;
  for (int z = std::max(v.z - radius, 0); z <= std::min(v.z + radius, kN - 1); ++z)
    for (int y = std::max(v.y - radius, 0); y <= std::min(v.y + radius, kN - 1); ++y)
      for (int x = std::max(v.x - radius, 0); x <= std::min(v.x + radius, kN - 1); ++x) {
        const int s = slot[(z * kN + y) * kN + x];
        if (s >= 0) m.add(voxels[std::size_t(s)].m);
      }
  return m;
}

}  // namespace

std::vector<float> voxel_features(const Point* points, std::size_t count) {
  std::vector<int> slot(kVoxels, -1);
  std::vector<Voxel> voxels;
  std::vector<float> column_min(kN * kN, std::numeric_limits<float>::infinity());
  std::vector<float> column_max(kN * kN, -std::numeric_limits<float>::infinity());
  float patch_min = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < count; ++i) {
    const Point& p = points[i];
    const int x = voxel_coord(p.x), y = voxel_coord(p.y), z = voxel_coord(p.z);
    if (x < 0 || y < 0 || z < 0) continue;  // outside the window
    int& s = slot[std::size_t((z * kN + y) * kN + x)];
    if (s < 0) {
      s = int(voxels.size());
      voxels.push_back(Voxel{x, y, z, {}, 0, 0});
    }
    Voxel& v = voxels[std::size_t(s)];
    v.m.add(p.x, p.y, p.z);
    v.range_sum += p.range;
    v.range_sq += double(p.range) * p.range;
    column_min[std::size_t(y * kN + x)] = std::min(column_min[std::size_t(y * kN + x)], p.z);
    column_max[std::size_t(y * kN + x)] = std::max(column_max[std::size_t(y * kN + x)], p.z);
    patch_min = std::min(patch_min, p.z);
  }
  std::vector<float> f(voxels.size() * kVoxelFeatures);
  for (std::size_t k = 0; k < voxels.size(); ++k) {
    const Voxel& v = voxels[k];
    float* o = &f[k * kVoxelFeatures];
    // Spectral (Lalonde et al.), over the 3x3x3 neighbourhood, relative to l1 so that
    // they describe the shape, not the point density.
    const detail::SymmetricEigen e = detail::eigen_symmetric(neighbourhood(voxels, slot, v, 1).covariance());
    const double l1 = std::max(e.l[0], 0.0), l2 = std::clamp(e.l[1], 0.0, l1), l3 = std::clamp(e.l[2], 0.0, l2);
    if (l1 > 1e-12) {
      o[0] = float(l3 / l1);         // scatter
      o[1] = float((l1 - l2) / l1);  // linearity
      o[2] = float((l2 - l3) / l1);  // surfaceness
    } else {
      o[0] = o[1] = o[2] = 0;
    }
    // Directional (Shapovalov et al.): how vertical the normal and the tangent are at
    // 0.15 m, and the normal again at 0.25 m (the 5x5x5 neighbourhood).
    o[3] = float(std::abs(e.v[2][2]));
    o[4] = float(std::abs(e.v[0][2]));
    o[5] = float(std::abs(detail::eigen_symmetric(neighbourhood(voxels, slot, v, 2).covariance()).v[2][2]));
    // Shape (Shapovalov et al.): heights of the voxel's points above the patch's lowest
    // point and above the lowest point of its 3x3 columns, and those columns' extent.
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (int y = std::max(v.y - 1, 0); y <= std::min(v.y + 1, kN - 1); ++y)
      for (int x = std::max(v.x - 1, 0); x <= std::min(v.x + 1, kN - 1); ++x) {
        lo = std::min(lo, column_min[std::size_t(y * kN + x)]);
        hi = std::max(hi, column_max[std::size_t(y * kN + x)]);
      }
    const float cz = float(v.m.centroid()[2]);
    o[6] = cz - patch_min;
    o[7] = cz - lo;
    o[8] = hi - lo;
    // Range variance (Macedo et al.): mixed ranges within a voxel mark porous or edge voxels.
    const double mean_r = v.range_sum / v.m.w;
    o[9] = float(std::max(v.range_sq / v.m.w - mean_r * mean_r, 0.0));
  }
  return f;
}

BagOfWords::BagOfWords(BagOfWordsParams params) : params_(params), forest_(params.forest) {}

DatasetParts BagOfWords::parts(const std::string& model) const { return {false, true, model}; }

namespace {

void check_points(const Dataset& d) {
  if (d.point_begin.size() != d.patches + 1)
    throw Error(ErrorCode::invalid_argument, d.dir + ": the bag of words needs the points (points.npy)");
}

}  // namespace

namespace {
// Every patch's histogram, one row each: what the forest trains on and scores.
std::vector<float> histograms(const BagOfWords& bow, const Dataset& data) {
  std::vector<float> rows;
  for (std::size_t i = 0; i < data.patches; ++i) {
    const std::vector<float> h =
        bow.histogram(data.points.data() + data.point_begin[i], data.point_begin[i + 1] - data.point_begin[i]);
    rows.insert(rows.end(), h.begin(), h.end());
  }
  return rows;
}
}  // namespace

void BagOfWords::train(const Dataset& train) {
  check_points(train);
  // The codebook's samples: the features of every codebook_patches_every-th patch.
  std::vector<float> samples;
  for (std::size_t i = 0; i < train.patches; i += std::size_t(std::max(params_.codebook_patches_every, 1))) {
    const std::vector<float> f = voxel_features(train.points.data() + train.point_begin[i],
                                                train.point_begin[i + 1] - train.point_begin[i]);
    samples.insert(samples.end(), f.begin(), f.end());
  }
  std::size_t n = samples.size() / kVoxelFeatures;
  if (n > std::size_t(params_.max_codebook_samples)) {  // evenly spaced, deterministic
    std::vector<float> kept;
    const std::size_t keep = std::size_t(params_.max_codebook_samples);
    for (std::size_t j = 0; j < keep; ++j) {
      const std::size_t r = j * n / keep;
      kept.insert(kept.end(), samples.begin() + long(r * kVoxelFeatures), samples.begin() + long((r + 1) * kVoxelFeatures));
    }
    samples.swap(kept);
    n = keep;
  }
  if (n < 2)
    throw Error(ErrorCode::invalid_argument,
                train.dir + ": the codebook's patches hold " + std::to_string(n) + " voxels with points (need 2)");
  // Standardise each feature (heights in m, ratios in [0, 1], variances in m^2).
  mean_.assign(kVoxelFeatures, 0);
  scale_.assign(kVoxelFeatures, 1);
  for (int c = 0; c < kVoxelFeatures; ++c) {
    double s = 0, ss = 0;
    for (std::size_t r = 0; r < n; ++r) {
      const double x = samples[r * kVoxelFeatures + std::size_t(c)];
      s += x, ss += x * x;
    }
    const double m = s / double(n), sd = std::sqrt(std::max(ss / double(n) - m * m, 0.0));
    mean_[std::size_t(c)] = float(m);
    scale_[std::size_t(c)] = sd > 1e-9 ? float(1 / sd) : 1.f;
  }
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < std::size_t(kVoxelFeatures); ++c)
      samples[r * kVoxelFeatures + c] = (samples[r * kVoxelFeatures + c] - mean_[c]) * scale_[c];

  word_count_ = int(std::min<std::size_t>(std::size_t(params_.words), n));
  cv::Mat data(int(n), kVoxelFeatures, CV_32F, samples.data()), assignment, centres;
  {
    const detail::SeededOpenCvRng seeded(0x6c7a626f77ull);  // the same codebook every run
    cv::kmeans(data, word_count_, assignment,
               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-4), 1, cv::KMEANS_PP_CENTERS,
               centres);
  }
  words_.assign(centres.ptr<float>(0), centres.ptr<float>(0) + std::size_t(word_count_) * kVoxelFeatures);
  // sigma: the median distance of a sample to its nearest word.
  std::vector<float> nearest(n);
  for (std::size_t r = 0; r < n; ++r) {
    float best = std::numeric_limits<float>::infinity();
    for (int w = 0; w < word_count_; ++w) {
      float d = 0;
      for (int c = 0; c < kVoxelFeatures; ++c) {
        const float t = samples[r * kVoxelFeatures + std::size_t(c)] - words_[std::size_t(w * kVoxelFeatures + c)];
        d += t * t;
      }
      best = std::min(best, d);
    }
    nearest[r] = std::sqrt(best);
  }
  std::nth_element(nearest.begin(), nearest.begin() + long(n / 2), nearest.end());
  sigma_ = std::max(nearest[n / 2], 1e-3f);

  forest_.train(histograms(*this, train), std::size_t(word_count_), train.labels);
}

std::vector<float> BagOfWords::histogram(const Point* points, std::size_t count) const {
  if (word_count_ == 0) throw Error(ErrorCode::invalid_argument, "bag of words: histogram() before train()");
  std::vector<float> f = voxel_features(points, count);
  const std::size_t n = f.size() / kVoxelFeatures;
  std::vector<float> h(std::size_t(word_count_), 0.f);
  if (n == 0) return h;
  const int k = std::clamp(params_.soft_neighbours, 1, word_count_);
  std::vector<std::pair<float, int>> d(static_cast<std::size_t>(word_count_));
  for (std::size_t r = 0; r < n; ++r) {
    float* x = &f[r * kVoxelFeatures];
    for (std::size_t c = 0; c < std::size_t(kVoxelFeatures); ++c) x[c] = (x[c] - mean_[c]) * scale_[c];
    for (int w = 0; w < word_count_; ++w) {
      float s = 0;
      for (int c = 0; c < kVoxelFeatures; ++c) {
        const float t = x[c] - words_[std::size_t(w * kVoxelFeatures + c)];
        s += t * t;
      }
      d[std::size_t(w)] = {s, w};
    }
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    // Gaussian weights of the k nearest words, relative to the nearest (no underflow),
    // normalised so that each voxel casts one vote in all.
    float wsum = 0, wk[64];
    const int kk = std::min(k, 64);
    for (int j = 0; j < kk; ++j) {
      wk[j] = std::exp(-(d[std::size_t(j)].first - d[0].first) / (2 * sigma_ * sigma_));
      wsum += wk[j];
    }
    for (int j = 0; j < kk; ++j) h[std::size_t(d[std::size_t(j)].second)] += wk[j] / wsum;
  }
  for (float& v : h) v /= float(n);  // the histogram sums to 1
  return h;
}

std::vector<float> BagOfWords::score(const Dataset& data) const {
  check_points(data);
  return forest_.score(histograms(*this, data), std::size_t(word_count_));
}

std::unique_ptr<Baseline> make_baseline(const std::string& name) {
  if (name == "plane") return std::make_unique<PlaneFit>();
  if (name == "forest") return std::make_unique<VoxelForest>();
  if (name == "bow") return std::make_unique<BagOfWords>();
  throw Error(ErrorCode::invalid_argument, "unknown baseline `" + name + "` (plane, forest or bow)");
}

}  // namespace umwelt::lz_baselines
