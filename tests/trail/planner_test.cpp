// The reactive arc planner (thesis 5.3.4) on hand-built label maps: what it should pick
// follows from the maps' geometry, not from the planner's code.
#include "umwelt/trail/planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "umwelt/error.hpp"

using namespace umwelt;
using namespace umwelt::trail;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::uint32_t kSmooth = 0, kGrass = 1, kRough = 2, kObstacle = 4, kLowVeg = 5;

struct Map {
  std::vector<std::uint32_t> labels;
  LabelGridView view;
};

// nx x ny cells of `res` m from (x0, y0); each cell labelled by `label_at` at its centre.
Map make_map(std::uint32_t nx, std::uint32_t ny, double res, double x0, double y0,
             const std::function<std::uint32_t(double, double)>& label_at) {
  Map m;
  m.labels.resize(std::size_t(nx) * ny);
  for (std::uint32_t j = 0; j < ny; ++j)
    for (std::uint32_t i = 0; i < nx; ++i) m.labels[std::size_t(j) * nx + i] = label_at(x0 + (i + 0.5) * res, y0 + (j + 0.5) * res);
  m.view = {m.labels, nx, ny, res, x0, y0};
  return m;
}

// The map: 400 x 400 cells of 0.25 m, centred on the origin.
Map big_map(const std::function<std::uint32_t(double, double)>& label_at) { return make_map(400, 400, 0.25, -50, -50, label_at); }

// A trail whose centre line is a circle through the origin heading +x, turning at
// `yaw_rate_deg` at 2.5 m/s (radius v / w); 1.6 m half width; grass around it.
std::function<std::uint32_t(double, double)> curving_trail(double yaw_rate_deg) {
  return [=](double x, double y) -> std::uint32_t {
    if (x < -1) return kGrass;
    const double w = yaw_rate_deg * kPi / 180, r = 2.5 / std::abs(w), cy = w > 0 ? r : -r;
    return std::abs(std::hypot(x, y - cy) - r) <= 1.6 ? kSmooth : kGrass;
  };
}

std::string message_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "did not throw";
  return "";
}

}  // namespace

TEST(TrailPlanner, TheLibraryIsTheClosedFormCircles) {
  const ArcPlanner p;
  ASSERT_EQ(p.library().size(), 31u);  // -15..15 deg/s at 1 deg/s
  ASSERT_EQ(p.samples_per_copy(), 80u);  // 20 m at 0.25 m
  EXPECT_EQ(p.yaw_rates_deg().front(), -15.0);
  EXPECT_EQ(p.yaw_rates_deg()[15], 0.0);
  EXPECT_EQ(p.yaw_rates_deg().back(), 15.0);
  for (const auto& arc : p.library()) ASSERT_EQ(arc.size(), 7u * 80u);
  // The +10 deg/s arc's centre copy (copy 3 of 7): x = sin(w t) v / w, y = (1 - cos(w t)) v / w.
  const double v = 2.5, w = 10 * kPi / 180, r = v / w;
  const auto& arc = p.library()[25];
  for (std::size_t k = 0; k < 80; ++k) {
    const double t = 0.25 * double(k + 1) / v;
    EXPECT_NEAR(arc[3 * 80 + k][0], std::sin(w * t) * v / w, 1e-9) << k;
    EXPECT_NEAR(arc[3 * 80 + k][1], (1 - std::cos(w * t)) * v / w, 1e-9) << k;
    // The outer copy (0: 0.6 m to the right) runs on the circle of radius r + 0.6 about the
    // turn's centre (0, r), the inner one (6) on r - 0.6, both at the same angle.
    EXPECT_NEAR(std::hypot(arc[0 * 80 + k][0], arc[0 * 80 + k][1] - r), r + 0.6, 1e-9) << k;
    EXPECT_NEAR(std::hypot(arc[6 * 80 + k][0], arc[6 * 80 + k][1] - r), r - 0.6, 1e-9) << k;
    EXPECT_NEAR(std::atan2(arc[0 * 80 + k][0], r - arc[0 * 80 + k][1]), w * t, 1e-9) << k;
  }
  // The arc ends 20 m along: after 8 s, 80 degrees of turn.
  EXPECT_NEAR(std::atan2(arc[3 * 80 + 79][0], r - arc[3 * 80 + 79][1]) * 180 / kPi, 80, 1e-9);
  // The straight arc: copies at -0.6, -0.4, ..., 0.6 m, samples every 0.25 m.
  const auto& straight = p.library()[15];
  for (std::size_t j = 0; j < 7; ++j)
    for (std::size_t k = 0; k < 80; ++k) {
      EXPECT_NEAR(straight[j * 80 + k][0], 0.25 * double(k + 1), 1e-12);
      EXPECT_NEAR(straight[j * 80 + k][1], -0.6 + 0.2 * double(j), 1e-12);
    }
  // A negative rate is the mirror image, exactly: its copy j (offset d_j to its left) mirrors
  // copy 6 - j of the positive rate.
  for (std::size_t i = 0; i < arc.size(); ++i) {
    const std::size_t mirrored = (6 - i / 80) * 80 + i % 80;
    EXPECT_EQ(p.library()[5][i][0], arc[mirrored][0]);
    EXPECT_EQ(p.library()[5][i][1], -arc[mirrored][1]);
  }
  // The -10 deg/s arc turns right: its copy 0 (0.6 m to its right) is the inner one.
  EXPECT_NEAR(std::hypot(p.library()[5][79][0], p.library()[5][79][1] + r), r - 0.6, 1e-9);
}

TEST(TrailPlanner, AStraightTrailAheadGoesStraight) {
  const ArcPlanner p;
  const Map m = big_map([](double, double y) { return std::abs(y) <= 1.6 ? kSmooth : kGrass; });
  const Plan plan = p.plan(m.view, 0.1, 0.05, 0);
  EXPECT_EQ(plan.yaw_rate_deg, 0.0);
  EXPECT_EQ(plan.score, 7 * 80.0);  // every sample on trail
  ASSERT_EQ(plan.arcs.size(), 31u);
  for (const ArcScore& a : plan.arcs) {
    if (a.yaw_rate_deg != 0) {
      EXPECT_LT(a.score, plan.score) << a.yaw_rate_deg;
    }
    EXPECT_GE(a.score, 0.1 * 7 * 80 - 1e-9);  // nothing is worse than grass everywhere
  }
  // The same trail at 30 degrees, the vehicle heading along it.
  const double a = 30 * kPi / 180;
  const Map r = big_map([=](double x, double y) { return std::abs(-std::sin(a) * x + std::cos(a) * y) <= 1.6 ? kSmooth : kGrass; });
  EXPECT_LE(std::abs(p.plan(r.view, 0, 0, a).yaw_rate_deg), 1.0);
  // Rough trail and puddle-free grass: rough trail rewards 1 as well.
  const Map rough = big_map([](double, double y) { return std::abs(y) <= 1.6 ? kRough : kGrass; });
  EXPECT_EQ(p.plan(rough.view, 0.1, 0.05, 0).score, 7 * 80.0);
}

TEST(TrailPlanner, ACurvingTrailTurnsTheWayItCurves) {
  const ArcPlanner p;
  for (const double rate : {4.0, 8.0, 12.0}) {
    const Plan left = p.plan(big_map(curving_trail(rate)).view, 0, 0, 0);
    const Plan right = p.plan(big_map(curving_trail(-rate)).view, 0, 0, 0);
    EXPECT_NEAR(left.yaw_rate_deg, rate, 1.0) << rate;
    EXPECT_NEAR(right.yaw_rate_deg, -rate, 1.0) << rate;
  }
}

TEST(TrailPlanner, AnObstacleAheadMakesItTurn) {
  const ArcPlanner p;
  // An open trail with a 2 m x 2 m rock 6-8 m ahead: the straight arc loses the samples on
  // it; the gentlest arcs that pass it on either side tie, and the lower (right) one wins.
  const Map rock = big_map([](double x, double y) { return x >= 6 && x <= 8 && std::abs(y) <= 1 ? kObstacle : kSmooth; });
  const Plan plan = p.plan(rock.view, 0, 0, 0);
  EXPECT_LT(plan.yaw_rate_deg, 0);
  EXPECT_EQ(plan.score, 7 * 80.0);  // it clears the rock
  EXPECT_LT(plan.arcs[15].score, plan.score);
  EXPECT_EQ(plan.arcs[15 + std::size_t(-plan.yaw_rate_deg)].score, plan.score);  // the mirror arc ties
  for (const ArcScore& a : plan.arcs)
    if (std::abs(a.yaw_rate_deg) < std::abs(plan.yaw_rate_deg)) {
      EXPECT_LT(a.score, plan.score) << a.yaw_rate_deg;
    }
  // The rock a little left of the centre line: it turns right; a little right: left.
  const Map left_rock = big_map([](double x, double y) { return x >= 6 && x <= 8 && y >= -0.5 && y <= 1.5 ? kObstacle : kSmooth; });
  const Map right_rock = big_map([](double x, double y) { return x >= 6 && x <= 8 && y >= -1.5 && y <= 0.5 ? kObstacle : kSmooth; });
  EXPECT_LT(p.plan(left_rock.view, 0, 0, 0).yaw_rate_deg, 0);
  EXPECT_GT(p.plan(right_rock.view, 0, 0, 0).yaw_rate_deg, 0);
  // A wall of low vegetation across open trail, with a gap on the left.
  const Map gap = big_map([](double x, double y) { return x >= 10 && x <= 11 && !(y >= 1.5 && y <= 4) ? kLowVeg : kSmooth; });
  EXPECT_GT(p.plan(gap.view, 0, 0, 0).yaw_rate_deg, 0);
}

TEST(TrailPlanner, AMirroredMapGivesTheNegatedRate) {
  const ArcPlanner p;
  // 161 cells across, the vehicle on the centre of the middle row (80): row j mirrors to 160 - j.
  const double res = 0.25, y0 = -80.5 * res;
  std::uint32_t seed = 12345;
  auto noise = [&seed]() { return (seed = seed * 1664525u + 1013904223u) >> 8; };
  Map m = make_map(160, 161, res, -5, y0, curving_trail(6));
  for (auto& l : m.labels)  // clutter, so that arcs rarely tie
    if (noise() % 7 == 0) l = std::uint32_t(noise() % 8);
  Map mirrored = m;
  for (std::uint32_t j = 0; j < 161; ++j)
    for (std::uint32_t i = 0; i < 160; ++i) mirrored.labels[std::size_t(j) * 160 + i] = m.labels[std::size_t(160 - j) * 160 + i];
  mirrored.view.labels = mirrored.labels;
  const Plan a = p.plan(m.view, 0, 0, 0), b = p.plan(mirrored.view, 0, 0, 0);
  EXPECT_GT(a.yaw_rate_deg, 0);
  EXPECT_EQ(b.yaw_rate_deg, -a.yaw_rate_deg);
  EXPECT_EQ(b.score, a.score);
  for (std::size_t k = 0; k < 31; ++k) EXPECT_EQ(b.arcs[k].score, a.arcs[30 - k].score) << a.arcs[30 - k].yaw_rate_deg;
  // And it repeats bit for bit.
  const Plan again = p.plan(m.view, 0, 0, 0);
  for (std::size_t k = 0; k < 31; ++k) EXPECT_EQ(again.arcs[k].score, a.arcs[k].score);
}

TEST(TrailPlanner, AnUnknownMapGoesStraightWithScoreZero) {
  const ArcPlanner p;
  const Map unknown = big_map([](double, double) { return kUnknownLabel; });
  const Plan plan = p.plan(unknown.view, 3, -2, 1.0);
  EXPECT_EQ(plan.yaw_rate_deg, 0.0);
  EXPECT_EQ(plan.score, 0.0);
  for (const ArcScore& a : plan.arcs) EXPECT_EQ(a.score, 0.0);
  // Off the map counts as unknown: a vehicle 1 km away sees only unknown cells.
  const Map trail = big_map([](double, double) { return kSmooth; });
  EXPECT_EQ(p.plan(trail.view, 1000, 0, 0).score, 0.0);
  EXPECT_EQ(p.plan(trail.view, 1000, 0, 0).yaw_rate_deg, 0.0);
  EXPECT_EQ(p.plan(trail.view, -1e300, 1e300, 0).score, 0.0);  // far off: no overflow
  // Half the straight arc on the map: the vehicle 10 m before its low edge.
  EXPECT_EQ(p.plan(trail.view, -60.1, 0.1, 0).arcs[15].score, 7 * 40.0);
}

TEST(TrailPlanner, RewardsAreConfigurable) {
  PlannerConfig c;
  c.reward = {0, 1, 0, 0, 0, 0, 0, 0};  // grass only
  const ArcPlanner p(c);
  // A straight trail with grass to its left: the grass lover turns left off it.
  const Map m = big_map([](double, double y) { return y > 1.6 ? kGrass : (y >= -1.6 ? kSmooth : kLowVeg); });
  EXPECT_GT(p.plan(m.view, 0, 0, 0).yaw_rate_deg, 0);
  EXPECT_EQ(ArcPlanner().plan(m.view, 0, 0, 0).yaw_rate_deg, 0.0);
  // One copy only, 10 m long, 0.5 m steps: 20 samples per arc.
  PlannerConfig narrow;
  narrow.shifts = 1, narrow.length = 10, narrow.sample_step = 0.5;
  const ArcPlanner q(narrow);
  ASSERT_EQ(q.library()[0].size(), 20u);
  EXPECT_EQ(q.plan(m.view, 0, 0, 0).score, 20.0);
}

TEST(TrailPlanner, BadInputIsRefused) {
  const ArcPlanner p;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Map m = big_map([](double, double) { return kSmooth; });
  EXPECT_NE(message_of([&] { p.plan(m.view, nan, 0, 0); }).find("pose x"), std::string::npos);
  EXPECT_NE(message_of([&] { p.plan(m.view, 0, nan, 0); }).find("pose y"), std::string::npos);
  EXPECT_NE(message_of([&] { p.plan(m.view, 0, 0, std::numeric_limits<double>::infinity()); }).find("pose yaw"),
            std::string::npos);
  LabelGridView empty;
  EXPECT_NE(message_of([&] { p.plan(empty, 0, 0, 0); }).find("empty"), std::string::npos);
  LabelGridView wrong = m.view;
  wrong.cells_x = 399;
  EXPECT_NE(message_of([&] { p.plan(wrong, 0, 0, 0); }).find("160000 labels for 399 x 400"), std::string::npos);
  LabelGridView zero_res = m.view;
  zero_res.resolution = 0;
  EXPECT_NE(message_of([&] { p.plan(zero_res, 0, 0, 0); }).find("resolution"), std::string::npos);
  LabelGridView nan_origin = m.view;
  nan_origin.x0 = nan;
  EXPECT_NE(message_of([&] { p.plan(nan_origin, 0, 0, 0); }).find("x0"), std::string::npos);
  Map bad_label = m;
  bad_label.labels[std::size_t(200) * 400 + 220] = 9;  // 5 m ahead of the origin
  bad_label.view.labels = bad_label.labels;
  EXPECT_NE(message_of([&] { p.plan(bad_label.view, 0, 0, 0); }).find("label 9 at cell (220, 200)"), std::string::npos);

  auto config_error = [](auto edit) {
    PlannerConfig c;
    edit(c);
    return message_of([&] { ArcPlanner q(c); });
  };
  EXPECT_NE(config_error([](PlannerConfig& c) { c.speed = 0; }).find("speed"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.speed = std::numeric_limits<double>::quiet_NaN(); }).find("speed"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.yaw_rate_step_deg = 0; }).find("yaw_rate_step_deg"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.yaw_rate_min_deg = 20; }).find("yaw_rate_min_deg"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.yaw_rate_step_deg = 1e-6; }).find("arcs"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.length = -1; }).find("length"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.sample_step = 0; }).find("sample_step"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.sample_step = 1e-5; }).find("samples"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.shifts = 0; }).find("shifts"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.vehicle_width = -1; }).find("vehicle_width"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) { c.reward = {1, 2, 3}; }).find("reward has 3 entries"), std::string::npos);
  EXPECT_NE(config_error([](PlannerConfig& c) {
              c.reward.assign(8, 0.f);
              c.reward[2] = std::numeric_limits<float>::quiet_NaN();
            }).find("reward[2]"),
            std::string::npos);
}
