#pragma once
// The aerial suburban scenario of thesis ch. 3: a helicopter's nodding line
// lidar over terrain with roads, houses, trees, shrubs, meadows, cars, people,
// utility poles and wires, every point labelled with Table 3.2's classes.
#include <cstdint>
#include <memory>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/io/point_cloud.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/sim/scene.hpp"

namespace umwelt::sim {

struct AerialConfig {
  // scene (the terrain and objects do not depend on how many scans are flown)
  double width = 160;            // m across the flight line
  double slope = 0.04;           // terrain rise per metre along the flight
  double hills = 3.0;            // m, large-scale relief
  double roughness = 0.4;        // m, small-scale relief
  double trees_per_hectare = 95;
  double house_probability = 0.8;  // per side of the road per 40 m of road
  double pitched_fraction = 0.6;   // houses with gabled roofs (the rest are flat)
  double meadow_fraction = 0.7;    // chance per 40 m tile and side of a meadow patch
  double shrubs_per_hectare = 120;
  double cars_per_tile = 1.0, people_per_tile = 1.0;
  double pole_spacing = 40;        // m; wires hang between consecutive poles
  // sensor and flight
  double altitude = 40;            // m above the terrain's mean plane (20-90)
  double speed = 10;               // m/s along +x
  double scan_seconds = 1;
  double pulse_rate = 15000;       // pulses per second
  double lines_per_second = 80;
  double fov_deg = 60;             // across-track, centred on the flight's left-right axis
  double nod_min_deg = 0, nod_max_deg = 30;  // off nadir, forwards; triangle wave
  double nod_period = 2;           // s
  double range_min = 10, range_max = 200;
  double range_noise = 0.01;       // m, uniform in +/- this
  PulseOptions pulse;
};

class UMWELT_API AerialSim {
 public:
  // Builds the scene for `scans` scans of the flight (the covered length only).
  AerialSim(const AerialConfig& config, std::uint64_t seed, int scans);
  // Scan `index` (0-based): one frame of the recording. Each scan has its own
  // random stream, so any scan can be made alone and gives the same points.
  io::PointCloud scan(int index, std::vector<io::Pose>* poses = nullptr);
  Scene& scene() { return *scene_; }
  const AerialConfig& config() const { return cfg_; }
  // Sensor pose (position, yaw) at time t.
  io::Pose pose_at(double t) const;
  // Pulses cast by the last scan (each gives 0..max_returns points).
  std::size_t last_pulses() const { return last_pulses_; }

 private:
  AerialConfig cfg_;
  std::uint64_t seed_;
  std::unique_ptr<Scene> scene_;
  std::size_t last_pulses_ = 0;
};

// The fraction of 0.25 m (or `voxel`) voxels whose majority label is each class,
// over the points of `clouds` (the statistic of thesis Table 3.2).
UMWELT_API std::vector<double> voxel_label_fractions(const std::vector<io::PointCloud>& clouds, double voxel = 0.25);

// The calibration record of the aerial sensor (written into calibration.json).
UMWELT_API io::Calibration aerial_calibration(const AerialConfig& config);

}  // namespace umwelt::sim
