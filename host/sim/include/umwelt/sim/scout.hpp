#pragma once
// The MAV scouting scenario of thesis ch. 6: a DEM-based terrain with roads, cars
// (about 1.5 m high), trees and buildings, seen by a forward camera tilted 15 deg
// down from 10-40 m; per-pixel labels, GPS-INS poses with noise, and the DEM
// written as GeoTIFF with a configurable height error.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/io/dem.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/sim/scene.hpp"

namespace umwelt::sim {

enum ScoutLabel : std::uint32_t { scout_ground = 0, scout_road, car, tree, building, scout_sky, scout_label_count };
inline constexpr std::array<const char*, scout_label_count> kScoutLabelNames = {"ground", "road",     "car",
                                                                                 "tree",   "building", "sky"};
inline constexpr std::array<std::array<std::uint8_t, 3>, scout_label_count> kScoutLabelColours = {{
    {{60, 110, 150}}, {{110, 110, 110}}, {{0, 0, 255}}, {{30, 130, 30}}, {{200, 160, 60}}, {{235, 200, 140}},
}};

struct ScoutConfig {
  double size = 480;              // m, square terrain
  double dem_resolution = 1.0;    // m
  double hills = 10;              // m of relief
  double road_spacing = 120;      // m, a grid of roads
  double cars_per_100m_road = 3;
  double building_probability = 0.35;  // per 40 m tile
  double trees_per_hectare = 40;
  double altitude = 25;           // m above the terrain (10-40)
  double speed = 8;               // m/s along +x
  double frame_seconds = 1;       // one image per frame
  double camera_hfov_deg = 60, camera_tilt_deg = 15;
  int image_width = 640, image_height = 480;
  double gps_sigma = 0.5;         // m, white position noise of the GPS-INS
  double gps_bias_sigma = 0.3;    // m per sqrt(s), a random-walk bias
  double yaw_sigma_deg = 0.3;
  double dem_error_sigma = 0.5;   // m, height error of the written DEM
};

struct ScoutFrame {
  io::Pose truth, measured;           // camera position, heading (level body frame)
  std::vector<std::uint8_t> bgr, labels;
};

class UMWELT_API ScoutSim {
 public:
  ScoutSim(const ScoutConfig& config, std::uint64_t seed);
  ScoutFrame frame(int index, bool render = true);
  io::Pose true_pose(double t) const;
  // The GPS-INS estimates of frames 0..n-1 (noise white + random-walk bias).
  std::vector<io::Pose> measured_poses(int n) const;
  // The bare-earth DEM with the configured height error (georeferenced in UTM 17N
  // with the scene's origin at 580000 E, 4477000 N).
  io::Dem dem() const;
  Scene& scene() { return *scene_; }
  const ScoutConfig& config() const { return cfg_; }

 private:
  ScoutConfig cfg_;
  std::uint64_t seed_;
  std::unique_ptr<Scene> scene_;
};

UMWELT_API io::Calibration scout_calibration(const ScoutConfig& config);

}  // namespace umwelt::sim
