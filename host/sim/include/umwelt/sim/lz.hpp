#pragma once
// Landing-zone patches of thesis ch. 4.4.1: a noisy ground mesh with Poisson-placed
// grass blades, in half of the patches a box or a rock, scanned by a nodding line
// lidar until a point density is reached; each patch is labelled safe or unsafe.
#include <cstdint>
#include <string>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/io/point_cloud.hpp"
#include "umwelt/io/recording.hpp"

namespace umwelt::sim {

// One setting of Table 4.1 plus the obstacle.
struct LzPatchParams {
  double blades_per_m2 = 800;
  double resolution_deg = 0.1;  // angle between pulses of a scan line (and between lines)
  double blade_width = 0.005;   // m
  double blade_height = 0.2;    // m, mean
  double sensor_x = -5;         // m, the sensor's x (the patch is centred on the origin)
  double sensor_height = 4;     // m
  enum Obstacle { none, box, rock } obstacle = none;
};

struct LzConfig {
  double patch_size = 2.0;          // m, square
  double target_density = 3000;     // points per square metre over the patch
  double ground_amplitude = 0.05;   // m: Perlin-like ground height in +/- this
  double range_noise_sigma = 0.025; // m
  double walk_sigma = 0.02;         // m per sqrt(s): the sensor pose's random walk
  double pulse_rate = 100000;       // Hz
  double height_spread = 0.3;       // blade height sigma as a fraction of the mean
  double inclination_sigma_deg = 15;
  double box_size = 0.15;           // m
  double rock_min = 0.15, rock_max = 0.40;  // m, rock heights
};

struct UMWELT_API LzPatch {
  io::PointCloud cloud;
  std::vector<io::Pose> poses;  // one per scan line
  LzPatchParams params;
  bool safe = true;
  std::string tag() const;  // "safe;none;blades=...;..." (the recording's frame tag)
};

// Scans one patch; the time stamps start at t0.
UMWELT_API LzPatch simulate_lz_patch(const LzConfig& config, const LzPatchParams& params, std::uint64_t seed,
                                     double t0 = 0);

// Patch i of the Table 4.1 sweep: every parameter combination (18 x 4 x 3 x 3 x 2 x 2
// = 2592) visited in a scattered order, two patches per combination, the second with
// an obstacle (box or rock, chosen by the seed).
UMWELT_API LzPatchParams lz_sweep(std::size_t i, std::uint64_t seed);

UMWELT_API io::Calibration lz_calibration(const LzConfig& config);

}  // namespace umwelt::sim
