// The reactive arc planner (thesis 5.3.4); the library and the score: planner.hpp.
#include "umwelt/trail/planner.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "umwelt/error.hpp"
#include "umwelt/sim/trail.hpp"

namespace umwelt::trail {

namespace {
constexpr double kPi = 3.14159265358979323846;
static_assert(kLabelCount == sim::trail_label_count, "the planner's label ids are Table 5.4's");

[[noreturn]] void bad(const std::string& what) { throw Error(ErrorCode::invalid_argument, "trail planner: " + what); }

void check_finite(double v, const char* name) {
  if (!std::isfinite(v)) bad(std::string(name) + " must be finite (got " + std::to_string(v) + ")");
}
}  // namespace

ArcPlanner::ArcPlanner(PlannerConfig config) : config_(std::move(config)) {
  PlannerConfig& c = config_;
  check_finite(c.speed, "speed");
  check_finite(c.yaw_rate_min_deg, "yaw_rate_min_deg");
  check_finite(c.yaw_rate_max_deg, "yaw_rate_max_deg");
  check_finite(c.yaw_rate_step_deg, "yaw_rate_step_deg");
  check_finite(c.length, "length");
  check_finite(c.vehicle_width, "vehicle_width");
  check_finite(c.sample_step, "sample_step");
  if (c.speed <= 0) bad("speed must be > 0 m/s (got " + std::to_string(c.speed) + ")");
  if (c.yaw_rate_step_deg <= 0) bad("yaw_rate_step_deg must be > 0 (got " + std::to_string(c.yaw_rate_step_deg) + ")");
  if (c.yaw_rate_min_deg > c.yaw_rate_max_deg) bad("yaw_rate_min_deg is above yaw_rate_max_deg");
  if (c.length <= 0) bad("length must be > 0 m (got " + std::to_string(c.length) + ")");
  if (c.sample_step <= 0) bad("sample_step must be > 0 m (got " + std::to_string(c.sample_step) + ")");
  if (c.shifts < 1 || c.shifts > 101) bad("shifts must be 1..101 (got " + std::to_string(c.shifts) + ")");
  if (c.vehicle_width < 0) bad("vehicle_width must be >= 0 m (got " + std::to_string(c.vehicle_width) + ")");
  // The tiny slack keeps the last rate when (max - min) / step is a whole number up to rounding.
  const double arcs = std::floor((c.yaw_rate_max_deg - c.yaw_rate_min_deg) / c.yaw_rate_step_deg + 1e-9) + 1;
  const double samples = std::max(1.0, std::round(c.length / c.sample_step));
  if (arcs > 10000) bad("more than 10000 arcs: yaw_rate_step_deg is too small for the yaw-rate range");
  if (arcs * samples * c.shifts > 1e7) bad("more than 1e7 samples in the library: sample_step too small for length");
  if (c.reward.empty()) {
    c.reward.assign(kLabelCount, 0.f);
    c.reward[sim::smooth_trail] = c.reward[sim::rough_trail] = 1.f;
    c.reward[sim::grass] = 0.1f;
  }
  if (c.reward.size() != kLabelCount)
    bad("reward has " + std::to_string(c.reward.size()) + " entries; it needs one per label id (" +
        std::to_string(kLabelCount) + ") or none");
  for (std::size_t l = 0; l < kLabelCount; ++l)
    if (!std::isfinite(c.reward[l])) bad("reward[" + std::to_string(l) + "] must be finite");

  samples_ = std::size_t(samples);
  const int shifts = c.shifts;
  const double v = c.speed;
  for (int a = 0; a < int(arcs); ++a) {
    const double w_deg = c.yaw_rate_min_deg + a * c.yaw_rate_step_deg;
    yaw_rates_deg_.push_back(w_deg);
    // The arc for |w|, mirrored for w < 0: arcs of opposite rates are exact mirror images.
    const double w = std::abs(w_deg) * kPi / 180, mirror = w_deg < 0 ? -1 : 1;
    std::vector<std::array<double, 2>> points;
    points.reserve(samples_ * std::size_t(shifts));
    for (int j = 0; j < shifts; ++j) {
      // (j - centre) is exactly antisymmetric, so copy j of -w is the mirror image of copy
      // shifts-1-j of w: built as that copy (offset -d) of the |w| arc, then mirrored.
      const double d = mirror * (shifts == 1 ? 0 : (j - (shifts - 1) / 2.0) * (c.vehicle_width / (shifts - 1)));
      for (std::size_t k = 1; k <= samples_; ++k) {
        const double s = c.length * double(k) / double(samples_), th = w * s / v;
        double px = s, py = 0;
        if (w > 0) {
          px = std::sin(th) * v / w;
          const double h = std::sin(th / 2);
          py = 2 * h * h * v / w;  // (1 - cos th) v / w without the cancellation near th = 0
        }
        px -= d * std::sin(th), py += d * std::cos(th);  // along the left normal
        points.push_back({px, mirror * py});
      }
    }
    library_.push_back(std::move(points));
  }
}

Plan ArcPlanner::plan(const LabelGridView& map, double x, double y, double yaw) const {
  check_finite(x, "pose x");
  check_finite(y, "pose y");
  check_finite(yaw, "pose yaw");
  if (map.cells_x == 0 || map.cells_y == 0)
    bad("the label map is empty (" + std::to_string(map.cells_x) + " x " + std::to_string(map.cells_y) + " cells)");
  if (map.labels.size() != std::size_t(map.cells_x) * std::size_t(map.cells_y))
    bad("the label map has " + std::to_string(map.labels.size()) + " labels for " + std::to_string(map.cells_x) + " x " +
        std::to_string(map.cells_y) + " cells");
  check_finite(map.x0, "map x0");
  check_finite(map.y0, "map y0");
  check_finite(map.resolution, "map resolution");
  if (map.resolution <= 0) bad("map resolution must be > 0 m (got " + std::to_string(map.resolution) + ")");

  const double c = std::cos(yaw), s = std::sin(yaw), inv = 1 / map.resolution;
  // The pose in cell units; a sample's cell is floor(origin + rotated point / resolution).
  const double ox = (x - map.x0) * inv, oy = (y - map.y0) * inv;
  const double nx = double(map.cells_x), ny = double(map.cells_y);
  const std::uint32_t* labels = map.labels.data();
  Plan out{0, 0, {}};
  out.arcs.reserve(library_.size());
  bool have = false;
  for (std::size_t a = 0; a < library_.size(); ++a) {
    std::array<std::uint32_t, kLabelCount + 1> count{};  // per label id, then unknown
    for (const auto& p : library_[a]) {
      const double gx = ox + (c * p[0] - s * p[1]) * inv, gy = oy + (s * p[0] + c * p[1]) * inv;
      std::uint32_t label = kUnknownLabel;
      if (gx >= 0 && gx < nx && gy >= 0 && gy < ny)  // also false for NaN: no overflow, no UB
        label = labels[std::size_t(gy) * map.cells_x + std::size_t(gx)];
      if (label < kLabelCount) ++count[label];
      else if (label == kUnknownLabel) ++count[kLabelCount];
      else
        bad("label " + std::to_string(label) + " at cell (" + std::to_string(std::size_t(gx)) + ", " +
            std::to_string(std::size_t(gy)) + ") is neither a Table 5.4 id (0.." + std::to_string(kLabelCount - 1) +
            ") nor unknown (0xFFFFFFFF)");
    }
    double score = 0;
    for (std::size_t l = 0; l < kLabelCount; ++l) score += double(count[l]) * double(config_.reward[l]);
    const double w = yaw_rates_deg_[a];
    out.arcs.push_back({w, score});
    const bool better = !have || score > out.score ||
                        (score == out.score && (std::abs(w) < std::abs(out.yaw_rate_deg) ||
                                                (std::abs(w) == std::abs(out.yaw_rate_deg) && w < out.yaw_rate_deg)));
    if (better) out.yaw_rate_deg = w, out.score = score, have = true;
  }
  return out;
}

}  // namespace umwelt::trail
