// The baselines of thesis 4.4.2 and their evaluation (pipelines/lz/baselines) on
// tiny generated datasets in the docs/LZ.md format: flat ground, half the patches
// with a box on it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>

#include "umwelt/error.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/lz_baselines/baselines.hpp"
#include "umwelt/lz_baselines/evaluation.hpp"

namespace lzb = umwelt::lz_baselines;
namespace fs = std::filesystem;

namespace {

std::string scratch(const std::string& name) {
  const fs::path p = fs::path(UMWELT_LZ_SCRATCH) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

// One patch's points: ground at 0.4 m (the window's nominal ground), tilted by up to
// 3 degrees, with 5 mm noise; an unsafe patch also has a box of 0.3-0.5 m on it.
std::vector<lzb::Point> toy_patch(bool safe, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0, 1);
  std::normal_distribution<float> noise(0, 0.005f);
  const float gx = 0.05f * (u(rng) - 0.5f), gy = 0.05f * (u(rng) - 0.5f);
  std::vector<lzb::Point> p;
  auto add = [&](float x, float y, float z) { p.push_back({x, y, z + noise(rng), 20 + 0.01f * noise(rng)}); };
  for (float x = 0.05f; x < 1.55f; x += 0.04f)
    for (float y = 0.05f; y < 1.55f; y += 0.04f) add(x, y, 0.4f + gx * (x - 0.8f) + gy * (y - 0.8f));
  if (!safe) {
    const float side = 0.3f + 0.2f * u(rng), h = 0.3f + 0.2f * u(rng);
    const float x0 = 0.3f + 0.6f * u(rng), y0 = 0.3f + 0.6f * u(rng), z0 = 0.4f;
    for (float a = 0; a <= side; a += 0.04f)
      for (float b = 0; b <= side; b += 0.04f) add(x0 + a, y0 + b, z0 + h);  // top
    for (float a = 0; a <= side; a += 0.04f)
      for (float z = 0.02f; z < h; z += 0.04f) {  // the four sides
        add(x0 + a, y0, z0 + z);
        add(x0 + a, y0 + side, z0 + z);
        add(x0, y0 + a, z0 + z);
        add(x0 + side, y0 + a, z0 + z);
      }
  }
  return p;
}

// A dataset folder of n patches (every second unsafe), the input voxelised from the
// points (1 where a voxel holds a point).
void write_toy_dataset(const std::string& dir, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<float> labels, input(std::size_t(n) * lzb::kVoxels, 0.f), points;
  for (int i = 0; i < n; ++i) {
    const bool safe = i % 2 == 0;
    labels.push_back(safe ? 1.f : 0.f);
    for (const lzb::Point& q : toy_patch(safe, rng)) {
      points.insert(points.end(), {float(i), q.x, q.y, q.z, q.range});
      const int x = int(q.x / lzb::kResolution), y = int(q.y / lzb::kResolution), z = int(q.z / lzb::kResolution);
      if (x >= 0 && x < 32 && y >= 0 && y < 32 && z >= 0 && z < 32)
        input[std::size_t(i) * lzb::kVoxels + std::size_t((z * 32 + y) * 32 + x)] = 1.f;
    }
  }
  umwelt::io::write_npy(dir + "/labels.npy", {std::size_t(n)}, labels);
  umwelt::io::write_npy(dir + "/input_density.npy", {std::size_t(n), 1, 32, 32, 32}, input);
  umwelt::io::write_npy(dir + "/points.npy", {points.size() / 5, 5}, points);
}

// The toy datasets, written once for the whole suite.
struct Toy {
  std::string train, validation;
  Toy() {
    train = scratch("toy-train");
    validation = scratch("toy-validation");
    write_toy_dataset(train, 60, 1);
    write_toy_dataset(validation, 40, 2);
  }
};
const Toy& toy() {
  static const Toy t;
  return t;
}

// The independent check: count the pairs.
double pair_count_auc(const std::vector<float>& s, const std::vector<float>& y) {
  double wins = 0, pairs = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = 0; j < s.size(); ++j)
      if (y[i] == 1 && y[j] == 0) {
        pairs += 1;
        wins += s[i] > s[j] ? 1 : s[i] == s[j] ? 0.5 : 0;
      }
  return wins / pairs;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const umwelt::Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(LzAuc, HandComputedCases) {
  EXPECT_DOUBLE_EQ(lzb::auc({0.9f, 0.8f, 0.7f, 0.6f}, {1, 1, 0, 0}), 1.0);
  EXPECT_DOUBLE_EQ(lzb::auc({0.9f, 0.8f, 0.7f, 0.6f}, {0, 0, 1, 1}), 0.0);
  EXPECT_DOUBLE_EQ(lzb::auc({0.5f, 0.5f}, {1, 0}), 0.5);  // a tie counts half
  // Safe {3, 2} against unsafe {2, 1}: 1 + 1 + 1/2 + 1 of 4 pairs.
  EXPECT_DOUBLE_EQ(lzb::auc({3, 2, 2, 1}, {1, 0, 1, 0}), 0.875);
  // All tied: chance.
  EXPECT_DOUBLE_EQ(lzb::auc({1, 1, 1, 1, 1}, {1, 0, 0, 1, 0}), 0.5);
  const auto curve = lzb::roc({3, 2, 2, 1}, {1, 0, 1, 0});
  ASSERT_EQ(curve.size(), 4u);  // (0,0), after 3, after the tied 2s, after 1
  EXPECT_DOUBLE_EQ(curve[1].tpr, 0.5);
  EXPECT_DOUBLE_EQ(curve[1].fpr, 0.0);
  EXPECT_DOUBLE_EQ(curve[2].tpr, 1.0);
  EXPECT_DOUBLE_EQ(curve[2].fpr, 0.5);  // the tie: one diagonal step
  EXPECT_DOUBLE_EQ(curve[3].fpr, 1.0);
}

TEST(LzAuc, MatchesThePairCountAndTheCurvesArea) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> level(0, 9);  // scores in tenths: many ties
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<float> s, y;
    for (int i = 0; i < 150 + trial * 10; ++i) {
      y.push_back(float(i % 3 != 0));
      s.push_back(0.1f * float(level(rng) + (y.back() == 1 ? 2 : 0)));
    }
    const double a = lzb::auc(s, y);
    EXPECT_NEAR(a, pair_count_auc(s, y), 1e-12);
    const auto curve = lzb::roc(s, y);
    double area = 0;
    for (std::size_t k = 1; k < curve.size(); ++k)
      area += (curve[k].fpr - curve[k - 1].fpr) * (curve[k].tpr + curve[k - 1].tpr) / 2;
    EXPECT_NEAR(area, a, 1e-12);
    EXPECT_EQ(curve.front().fpr, 0.0);
    EXPECT_EQ(curve.back().tpr, 1.0);
    EXPECT_EQ(curve.back().fpr, 1.0);
    EXPECT_GT(a, 0.6);
  }
}

TEST(LzAuc, RefusesOneClassAndMismatchedSizes) {
  EXPECT_NE(error_of([] { lzb::auc({1, 2}, {1, 1}); }).find("both safe (1) and unsafe (0)"), std::string::npos);
  EXPECT_NE(error_of([] { lzb::auc({1, 2, 3}, {1, 0}); }).find("3 scores but 2 labels"), std::string::npos);
  EXPECT_NE(error_of([] { lzb::auc({1, 2}, {1, 0.5f}); }).find("not 0 or 1"), std::string::npos);
}

TEST(LzPlaneFit, RanksFlatGroundAboveABox) {
  std::mt19937 rng(3);
  const auto flat = toy_patch(true, rng), box = toy_patch(false, rng);
  const float f = lzb::PlaneFit::score_points(flat.data(), flat.size());
  const float b = lzb::PlaneFit::score_points(box.data(), box.size());
  EXPECT_GT(f, b);
  // The fit is robust: the box's points cost at most 0.1 m each, the ground's little.
  EXPECT_GT(f, -0.01f * float(flat.size()));
  EXPECT_LT(b, f - 0.05f * float(box.size() - flat.size()));
  EXPECT_EQ(lzb::PlaneFit::score_points(box.data(), box.size()), b);  // deterministic
  // A steeply tilted plane (30 degrees) is still a plane: near zero residuals.
  std::vector<lzb::Point> tilted = flat;
  for (auto& p : tilted) p.z += 0.577f * p.x;
  EXPECT_GT(lzb::PlaneFit::score_points(tilted.data(), tilted.size()), -0.01f * float(flat.size()));
  // On the toy validation set the plane separates too.
  const lzb::Dataset v = lzb::read_dataset(toy().validation, {false, true, "density"});
  lzb::PlaneFit plane;
  EXPECT_GT(lzb::auc(plane.score(v), v.labels), 0.9);
}

TEST(LzForest, LearnsTheToySetAndLoadsBackToTheSameScores) {
  const lzb::Dataset t = lzb::read_dataset(toy().train, {true, false, "density"});
  const lzb::Dataset v = lzb::read_dataset(toy().validation, {true, false, "density"});
  lzb::VoxelForest forest;
  forest.train(t);
  const std::vector<float> s = forest.score(v);
  ASSERT_EQ(s.size(), v.patches);
  EXPECT_GT(lzb::auc(s, v.labels), 0.9);
  for (float x : s) EXPECT_TRUE(x >= 0 && x <= 1);
  const std::string path = scratch("forest") + "/forest.yml";
  forest.save(path);
  lzb::VoxelForest loaded;
  loaded.load(path);
  EXPECT_EQ(loaded.score(v), s);
  lzb::VoxelForest again;
  again.train(t);
  EXPECT_EQ(again.score(v), s);  // the same forest from the same data
  // A missing or broken file names the file.
  EXPECT_NE(error_of([&] { loaded.load(path + ".missing"); }).find("forest.yml.missing: cannot read"), std::string::npos);
  { std::ofstream(path + ".txt") << "not a forest\n"; }
  const std::string broken = error_of([&] { loaded.load(path + ".txt"); });
  EXPECT_NE(broken.find("forest.yml.txt: "), std::string::npos) << broken;
  EXPECT_NE(error_of([] { lzb::VoxelForest().score(lzb::Dataset{}); }).find("before train()"), std::string::npos);
}

TEST(LzBagOfWords, LearnsTheToySet) {
  const lzb::Dataset t = lzb::read_dataset(toy().train, {false, true, "density"});
  const lzb::Dataset v = lzb::read_dataset(toy().validation, {false, true, "density"});
  // Features: a flat patch's voxels are surfaces with vertical normals, low above the ground.
  const auto f = lzb::voxel_features(v.points.data(), v.point_begin[1]);
  ASSERT_GT(f.size(), 0u);
  ASSERT_EQ(f.size() % lzb::kVoxelFeatures, 0u);
  double nz = 0, h = 0;
  for (std::size_t r = 0; r < f.size() / lzb::kVoxelFeatures; ++r) {
    nz += f[r * lzb::kVoxelFeatures + 5];
    h = std::max(h, double(f[r * lzb::kVoxelFeatures + 7]));
  }
  EXPECT_GT(nz / double(f.size() / lzb::kVoxelFeatures), 0.95);
  EXPECT_LT(h, 0.1);
  lzb::BagOfWordsParams params;
  params.words = 64;  // the toy set's codebook samples are few
  lzb::BagOfWords bow(params);
  bow.train(t);
  const std::vector<float> s = bow.score(v);
  EXPECT_GT(lzb::auc(s, v.labels), 0.9);
  const auto hist = bow.histogram(v.points.data(), v.point_begin[1]);
  double sum = 0;
  for (float x : hist) sum += x;
  EXPECT_NEAR(sum, 1.0, 1e-4);
  lzb::BagOfWords again(params);
  again.train(t);
  EXPECT_EQ(again.score(v), s);  // the same codebook and forest every run
}

TEST(LzEvaluate, WritesAReadablePictureAndMatchingAucs) {
  const std::string dir = scratch("evaluate");
  lzb::Scores a{"plane", {0, 1, 2, 3, 4, 5}, {1, 0, 1, 0, 1, 0}, {0.9f, 0.1f, 0.8f, 0.85f, 0.2f, 0.3f}};
  lzb::Scores b{"lz2", {0, 1, 2, 3, 4, 5}, {1, 0, 1, 0, 1, 0}, {0.9f, 0.1f, 0.8f, 0.2f, 0.7f, 0.7f}};
  lzb::write_scores(dir + "/plane.scores.csv", a);
  lzb::write_scores(dir + "/lz2.scores.csv", b);
  { std::ofstream(dir + "/notes.txt") << "not a score file\n"; }
  const auto table = lzb::evaluate_folder(dir);
  ASSERT_EQ(table.size(), 2u);
  EXPECT_EQ(table[0].method, "plane");  // the thesis's order: baselines first
  EXPECT_EQ(table[1].method, "lz2");
  EXPECT_NEAR(table[0].auc, lzb::auc(a.scores, a.labels), 1e-12);
  EXPECT_NEAR(table[1].auc, 8.5 / 9, 1e-12);
  const cv::Mat png = cv::imread(dir + "/roc.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 640);
  EXPECT_EQ(png.rows, 640);
  EXPECT_GT(cv::countNonZero(png.reshape(1) < 128), 1000);  // axes, text and curves drawn
  std::ifstream csv(dir + "/auc.csv");
  std::string header, l1, l2;
  std::getline(csv, header);
  std::getline(csv, l1);
  std::getline(csv, l2);
  EXPECT_EQ(header, "method,auc,patches,safe");
  char want[128];
  std::snprintf(want, sizeof want, "plane,%.6f,6,3", table[0].auc);
  EXPECT_EQ(l1, want);
  std::snprintf(want, sizeof want, "lz2,%.6f,6,3", 8.5 / 9);
  EXPECT_EQ(l2, want);
  // Written scores read back exactly.
  const lzb::Scores back = lzb::read_scores(dir + "/lz2.scores.csv");
  EXPECT_EQ(back.method, "lz2");
  EXPECT_EQ(back.scores, b.scores);
  EXPECT_EQ(back.labels, b.labels);
}

TEST(LzBadInput, NamesTheFileAndTheCause) {
  const std::string dir = scratch("bad");
  auto msg = [&] { return error_of([&] { lzb::read_dataset(dir); }); };
  EXPECT_NE(msg().find("labels.npy: missing"), std::string::npos) << msg();
  umwelt::io::write_npy(dir + "/labels.npy", {3}, {1, 0, 1});
  EXPECT_NE(msg().find("input_density.npy: missing"), std::string::npos) << msg();
  umwelt::io::write_npy(dir + "/input_density.npy", {4, 1, 32, 32, 32}, std::vector<float>(4 * lzb::kVoxels));
  EXPECT_NE(msg().find("input_density.npy: 4 patches, but labels.npy has 3"), std::string::npos) << msg();
  umwelt::io::write_npy(dir + "/input_density.npy", {3, 1, 16, 32, 32}, std::vector<float>(3 * lzb::kVoxels / 2));
  EXPECT_NE(msg().find("input_density.npy: shape [3, 1, 16, 32, 32] is not [N, 1, 32, 32, 32] (32768 voxels"),
            std::string::npos)
      << msg();
  umwelt::io::write_npy(dir + "/input_density.npy", {3, 1, 32, 32, 32}, std::vector<float>(3 * lzb::kVoxels));
  EXPECT_NE(msg().find("points.npy: missing"), std::string::npos) << msg();
  umwelt::io::write_npy(dir + "/points.npy", {2, 5}, {0, 0.1f, 0.1f, 0.4f, 20, 3, 0.1f, 0.1f, 0.4f, 20});
  EXPECT_NE(msg().find("points.npy: row 1: patch index 3.000000 is not one of 0..3-1"), std::string::npos) << msg();
  umwelt::io::write_npy(dir + "/points.npy", {2, 4}, std::vector<float>(8));
  EXPECT_NE(msg().find("points.npy: shape [2, 4] is not [M, 5]"), std::string::npos) << msg();
  umwelt::io::write_npy(dir + "/points.npy", {2, 5}, {0, 0.1f, 0.1f, 0.4f, 20, 2, 0.1f, 0.1f, 0.4f, 20});
  const lzb::Dataset ok = lzb::read_dataset(dir);
  EXPECT_EQ(ok.patches, 3u);
  EXPECT_EQ(ok.point_begin, (std::vector<std::size_t>{0, 1, 1, 2}));
  umwelt::io::write_npy(dir + "/labels.npy", {3}, {1, 0, 2});
  EXPECT_NE(msg().find("labels.npy: label 2 is 2.000000, not 0 or 1"), std::string::npos) << msg();

  // Score files: a bad line names the file and the line.
  const std::string csv = dir + "/m.scores.csv";
  { std::ofstream(csv) << "index,label,score\n0,1,0.5\n1,0,oops\n"; }
  std::string e = error_of([&] { lzb::read_scores(csv); });
  EXPECT_NE(e.find("m.scores.csv: line 3: the score is not a finite number (got `1,0,oops`"), std::string::npos) << e;
  { std::ofstream(csv) << "index,label,score\n0,7,0.5\n"; }
  e = error_of([&] { lzb::evaluate_folder(dir); });
  EXPECT_NE(e.find("m.scores.csv: line 2: the label is not 0 or 1"), std::string::npos) << e;
  { std::ofstream(csv) << "idx,label,score\n"; }
  e = error_of([&] { lzb::read_scores(csv); });
  EXPECT_NE(e.find("m.scores.csv: line 1: the header is not"), std::string::npos) << e;
  e = error_of([&] { lzb::read_scores(dir + "/none.scores.csv"); });
  EXPECT_NE(e.find("none.scores.csv: cannot read"), std::string::npos) << e;
  e = error_of([] { lzb::make_baseline("svm"); });
  EXPECT_NE(e.find("unknown baseline `svm`"), std::string::npos) << e;
}
