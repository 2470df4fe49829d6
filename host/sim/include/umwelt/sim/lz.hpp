#pragma once
// Landing-zone scenes of thesis ch. 4.4: 2 m patches (4.4.1) of a noisy ground mesh
// with Poisson-placed grass blades, in half of them an obstacle of the catalogue of
// 4.4.2 (rocks, tires, cinder blocks, a box), scanned by a nodding line lidar until a
// point density is reached and labelled safe or unsafe; and a 10 x 10 m landing area
// (Fig. 4.15) scanned from an approaching helicopter, with its ground truth.
#include <cstdint>
#include <string>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/io/point_cloud.hpp"
#include "umwelt/io/recording.hpp"

namespace umwelt::sim {

class Scene;
struct Vec3;

// One setting of Table 4.1 plus the obstacle.
struct LzPatchParams {
  double blades_per_m2 = 800;
  double resolution_deg = 0.1;  // angle between pulses of a scan line (and between lines)
  double blade_width = 0.005;   // m
  double blade_height = 0.2;    // m, mean
  double sensor_x = -5;         // m, the sensor's x (the patch is centred on the origin)
  double sensor_height = 4;     // m
  enum Obstacle { none, box, rock, tire, cinder_block } obstacle = none;
  // Index into lz_obstacle_models() (its kind must be `obstacle`); -1 with a box or a
  // rock: the original obstacles sized by LzConfig (box_size, rock_min, rock_max).
  int obstacle_model = -1;
};

// One obstacle model of the catalogue (thesis 4.4.2: 11 rocks, a tire, cinder
// blocks, all 15-40 cm high and under 50 cm across; training and validation share
// no model). Placed with its base at the ground's height under its centre.
struct LzObstacleModel {
  LzPatchParams::Obstacle kind;
  std::string name;   // "rock_00" .. "rock_10", "tire_a", "tire_b", "block_a", "block_b", "box"
  double height;      // m: top above the base
  double across;      // m: diameter of the circle about the centre that holds the footprint
  bool validation;    // in the validation set (else training)
};
UMWELT_API const std::vector<LzObstacleModel>& lz_obstacle_models();
UMWELT_API const char* lz_obstacle_kind_name(LzPatchParams::Obstacle kind);  // "none", "box", "rock", ...
// Adds model `model` to the scene with its base centre at `base` turned by `yaw` (rad)
// about z, labelled `obstacle`.
UMWELT_API void add_lz_obstacle(Scene& scene, int model, const Vec3& base, double yaw);

enum class LzSplit { all, train, validation };
UMWELT_API const char* lz_split_name(LzSplit split);  // "all", "train", "validation"
// The indices of the models of a split (all: every model).
UMWELT_API std::vector<int> lz_split_models(LzSplit split);

struct LzConfig {
  double patch_size = 2.0;          // m, square
  double target_density = 3000;     // points per square metre over the patch
  double ground_amplitude = 0.05;   // m: Perlin-like ground height in +/- this
  double range_noise_sigma = 0.025; // m
  double walk_sigma = 0.02;         // m per sqrt(s): the sensor pose's random walk
  double pulse_rate = 100000;       // Hz
  double height_spread = 0.3;       // blade height sigma as a fraction of the mean
  double inclination_sigma_deg = 15;
  double box_size = 0.15;           // m (the original box, obstacle_model -1)
  double rock_min = 0.15, rock_max = 0.40;  // m, heights of the original rocks (obstacle_model -1)
  // m: the obstacle's centre is uniform in +- this about the patch centre in x and y;
  // 0: 0.3 m inside the patch's edges. A network window smaller than the patch needs it
  // (lz::DatasetOptions: the obstacle must stay inside the window at every yaw).
  double obstacle_reach = 0;
};

struct UMWELT_API LzPatch {
  io::PointCloud cloud;
  std::vector<io::Pose> poses;  // one per scan line
  LzPatchParams params;
  bool safe = true;
  double obstacle_yaw = 0;  // rad
  // "unsafe;rock;model=rock_03;blades=...;..." (the recording's frame tag); model=none
  // when safe, model=box or model=rock for the original obstacles.
  std::string tag() const;
};

// Scans one patch; the time stamps start at t0.
UMWELT_API LzPatch simulate_lz_patch(const LzConfig& config, const LzPatchParams& params, std::uint64_t seed,
                                     double t0 = 0);

// Patch i of the Table 4.1 sweep: every parameter combination (18 x 4 x 3 x 3 x 2 x 2
// = 2592) visited in a scattered order, two patches per combination, the second with
// an obstacle: a model of the split, chosen by the seed.
UMWELT_API LzPatchParams lz_sweep(std::size_t i, std::uint64_t seed, LzSplit split = LzSplit::all);

UMWELT_API io::Calibration lz_calibration(const LzConfig& config);

// ---- The landing area (thesis Fig. 4.15): size x size m in 1 m patches --------------

struct LzAreaConfig {
  double size = 10;               // m, the square area
  int scans = 60;                 // nod sweeps (one frame each)
  int obstacles = 5;              // catalogue models placed in the area
  double points_per_scan = 3000;  // about this many points per scan fall on the area
  // The grass: one Table 4.1 setting (a moderate blade density keeps the scene small).
  double blades_per_m2 = 800;
  double resolution_deg = 0.1;
  double blade_width = 0.005;
  double blade_height = 0.2;
  // The approach, from the area's centre: horizontal distance and altitude at the first
  // scan's start and at the last scan's end, the helicopter flying straight along +x.
  double start_distance = 30, start_altitude = 20;
  double end_distance = 10, end_altitude = 8;
  double scan_period = 0.5;  // s between the starts of successive scans
  LzConfig patch;            // ground, noise, pose walk, pulse rate and blade spread as the patches
};

struct LzAreaObstacle {
  double x, y, ground_z, height, across, yaw;  // m, m, m, m, m, rad
  int model;                                   // index into lz_obstacle_models()
};

// The ground truth of an area: which 1 m patches an obstacle meets.
struct UMWELT_API LzAreaTruth {
  double x0 = 0, y0 = 0, size = 0, patch = 1.0;  // the area [x0, x0+size) x [y0, y0+size)
  std::vector<LzAreaObstacle> obstacles;
  int patches() const;  // per side: floor(size / patch)
  // No obstacle's footprint (the disc of diameter `across` about its centre) meets
  // patch (i, j) = [x0 + i*patch, x0 + (i+1)*patch) x [y0 + j*patch, ...).
  bool patch_safe(int i, int j) const;
};

struct UMWELT_API LzArea {
  std::vector<io::PointCloud> scans;  // one per nod sweep, only the points on the area
  std::vector<io::Pose> poses;        // one per scan line, all scans
  std::vector<LzAreaObstacle> obstacles;
  double x0 = 0, y0 = 0, size = 0;  // the area [x0, x0+size) x [y0, y0+size)
  LzAreaTruth truth(double patch = 1.0) const;
  bool patch_safe(int i, int j, double patch = 1.0) const { return truth(patch).patch_safe(i, j); }
};

// The area centred on the origin, obstacles from the split's models.
UMWELT_API LzArea simulate_lz_area(const LzAreaConfig& config, std::uint64_t seed,
                                   LzSplit split = LzSplit::validation);
UMWELT_API io::Calibration lz_area_calibration(const LzAreaConfig& config);

// DIR/obstacles.csv (`model,name,x,y,ground_z,height,across,yaw`, yaw in rad) and
// DIR/area.json (`{"x0", "y0", "size", "patch"}`).
UMWELT_API void write_lz_area_truth(const std::string& dir, const LzAreaTruth& truth);
// Reads them back; a missing or malformed file is an Error naming the file (and line).
UMWELT_API LzAreaTruth read_lz_area_truth(const std::string& dir);
// Top view: points by label, the patch grid, the obstacles' footprints outlined.
UMWELT_API void write_lz_area_png(const std::string& path, const LzArea& area, double patch = 1.0,
                                  int side_px = 600);

}  // namespace umwelt::sim
