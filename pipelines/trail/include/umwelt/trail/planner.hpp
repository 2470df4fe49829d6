#pragma once
// The reactive arc planner of thesis 5.3.4: a library of constant-speed, constant-yaw-rate
// arcs (9 km/h, -15..15 deg/s at 1 deg/s, 20 m), each scored over the semantic label map
// by the rewards of the classes under it, with `shifts` laterally shifted copies covering
// the vehicle's width; the best arc is chosen every frame. Host C++ only: 31 arcs x 7
// copies x 80 samples is ~17 000 map lookups.
//
// The library, in the vehicle frame (x forward, y left; yaw rates counter-clockwise, so a
// positive rate turns left): arc a has yaw rate w_a = yaw_rate_min + a * yaw_rate_step
// (a = 0.. while w_a <= yaw_rate_max), N = round(length / sample_step) samples at arc
// lengths s_k = k * length / N (k = 1..N: one step ahead of the vehicle to the arc's end),
// on the circle x = sin(w t) v / w, y = (1 - cos(w t)) v / w with t = s / v (the straight
// line y = 0 for w = 0). Copy j (j = 0..shifts-1) is the arc's parallel curve at lateral
// offset d_j = (j - (shifts - 1) / 2) * vehicle_width / (shifts - 1) along the arc's left
// normal (-sin(w t), cos(w t)): where that point across the vehicle's width travels, so
// the copies cover the footprint's swept area even on the tightest arc (120 degrees of turn).
//
// The score of an arc: the sum, over every copy and every sample, of the reward of the
// label of the map cell the sample falls in (a sample off the map or on an unknown cell:
// reward 0). It is computed as sum over label ids l (ascending) of n_l * reward[l], with
// n_l the number of the arc's samples on label l, so two arcs over the same labels
// (mirror images) score bit for bit the same. The copies are summed rather than taking
// the worst copy: the sum is the reward of the area the vehicle sweeps, so an arc whose
// footprint stays more on the trail scores more even when one edge grazes grass, and it
// rarely ties; the worst copy alone would ignore how the other six fare and tie often.
// The best arc has the highest score; ties go to the smaller |yaw rate|, then the lower
// rate: deterministic, and straight ahead on an empty (all unknown) map.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "umwelt/export.hpp"

namespace umwelt::trail {

inline constexpr std::uint32_t kUnknownLabel = 0xFFFFFFFFu;  // a cell never observed
inline constexpr std::uint32_t kLabelCount = 8;              // Table 5.4 (umwelt/sim/trail.hpp)

// A label map view: labels row-major, x fastest, cells_x * cells_y, cell `resolution` metres,
// cell (0, 0)'s low corner at world (x0, y0). Label ids: Table 5.4 (umwelt/sim/trail.hpp order:
// 0 smooth_trail, 1 grass, 2 rough_trail, 3 puddle, 4 obstacle, 5 low_veg, 6 high_veg, 7 sky);
// kUnknownLabel = never observed. Any other id is refused (invalid_argument) when an arc meets it.
struct LabelGridView {
  std::span<const std::uint32_t> labels;
  std::uint32_t cells_x = 0, cells_y = 0;
  double resolution = 0.25, x0 = 0, y0 = 0;
};

struct PlannerConfig {
  double speed = 2.5;  // m/s (9 km/h)
  double yaw_rate_min_deg = -15, yaw_rate_max_deg = 15, yaw_rate_step_deg = 1;  // deg/s
  double length = 20;  // m along each arc
  // Seven copies across the vehicle's width: offsets -0.6, -0.4, ..., 0.6 m for 1.2 m
  // (one copy: the centre line only).
  int shifts = 7;
  double vehicle_width = 1.2;  // m
  double sample_step = 0.25;   // m between samples along an arc: the map's cell size
  // Per label id (kLabelCount entries); empty: 1 smooth and rough trail, 0.1 grass, 0 else.
  // Unknown cells always reward 0.
  std::vector<float> reward;
};

struct ArcScore {
  double yaw_rate_deg;
  double score;
};
struct Plan {
  double yaw_rate_deg;        // the chosen arc's
  double score;               // its score
  std::vector<ArcScore> arcs; // every arc, in library order (ascending yaw rate)
};

class UMWELT_API ArcPlanner {
 public:
  // Validates the config (invalid_argument naming the field) and precomputes the library.
  explicit ArcPlanner(PlannerConfig config = {});
  // The best arc from the vehicle pose (world metres, yaw in radians from +x, counter-
  // clockwise). A non-finite pose, an empty or inconsistent map view: invalid_argument.
  Plan plan(const LabelGridView& map, double x, double y, double yaw) const;
  // Per arc (library order) its sample points in the vehicle frame, copy-major: copy j's
  // sample k (both from 0) is at [j * samples_per_copy() + k].
  const std::vector<std::vector<std::array<double, 2>>>& library() const { return library_; }
  const std::vector<double>& yaw_rates_deg() const { return yaw_rates_deg_; }
  std::size_t samples_per_copy() const { return samples_; }
  const PlannerConfig& config() const { return config_; }  // reward filled in

 private:
  PlannerConfig config_;
  std::vector<double> yaw_rates_deg_;
  std::size_t samples_ = 0;
  std::vector<std::vector<std::array<double, 2>>> library_;
};

}  // namespace umwelt::trail
