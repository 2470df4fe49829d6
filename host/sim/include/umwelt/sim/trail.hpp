#pragma once
// The off-road trail scenario of thesis ch. 5: an ATV on a winding trail (smooth
// and rough sections, puddles) through grass, shrubs and trees, with rocks and
// logs; a 64-beam spinning lidar and a forward pinhole RGB camera, with a
// per-pixel label image in the classes of Table 5.4 (YCOR).
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/io/point_cloud.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/sim/scene.hpp"

namespace umwelt::sim {

// Table 5.4's classes, in its order.
enum TrailLabel : std::uint32_t {
  smooth_trail = 0, grass, rough_trail, puddle, trail_obstacle, low_veg, high_veg, sky, trail_label_count
};
inline constexpr std::array<const char*, trail_label_count> kTrailLabelNames = {
    "smooth_trail", "grass", "rough_trail", "puddle", "obstacle", "low_vegetation", "high_vegetation", "sky"};
// Picture colours (BGR) for the label pictures.
inline constexpr std::array<std::array<std::uint8_t, 3>, trail_label_count> kTrailLabelColours = {{
    {{150, 170, 190}}, {{60, 200, 90}}, {{50, 90, 140}}, {{200, 120, 40}},
    {{0, 200, 255}},   {{80, 150, 40}}, {{20, 90, 20}},  {{235, 200, 140}},
}};

struct TrailConfig {
  double speed = 2.0;             // m/s along the trail
  double frame_seconds = 0.1;     // one lidar revolution (10 Hz)
  double trail_half_width = 1.6;  // m
  double rough_fraction = 0.4;    // of 15 m trail sections
  double puddles_per_100m = 6;
  double trees_per_hectare = 220, shrubs_per_hectare = 500, obstacles_per_100m = 8;
  // lidar
  int beams = 64;
  double elevation_min_deg = -24.8, elevation_max_deg = 2.0;
  int azimuth_steps = 1024;
  double lidar_height = 1.9;      // m above the ground
  double lidar_range_max = 100, lidar_range_noise = 0.02;  // m (sigma)
  // camera: pinhole, forward, pitched down; lighting varies per frame
  int image_width = 640, image_height = 480;
  double camera_hfov_deg = 70, camera_pitch_deg = 8, camera_height = 1.5;
  double light_min = 0.6, light_max = 1.2;
};

struct TrailFrame {
  io::PointCloud cloud;   // one lidar revolution
  io::Pose pose;          // the lidar's pose at the frame start
  std::vector<std::uint8_t> rgb;     // image_height x image_width x 3 (BGR)
  std::vector<std::uint8_t> labels;  // image_height x image_width label ids
};

class UMWELT_API TrailSim {
 public:
  TrailSim(const TrailConfig& config, std::uint64_t seed, int frames);
  // Frame `index`: the lidar revolution; with `render`, the camera image at its start.
  // The vehicle follows the trail's centre: this is sense(pose_at(index * frame_seconds), index).
  TrailFrame frame(int index, bool render = true);
  // The driving API: frame `index` (its time index * frame_seconds and its noise) sensed from
  // any lidar pose. Only x, y and the heading are used: the pose must be a rotation about z
  // (qx = qy = 0, unit quaternion); z follows the ground (terrain height + lidar_height), as
  // in pose_at. During the revolution the vehicle moves along its heading at config().speed,
  // as frame() does. The returned frame's pose is the lidar pose with that z and t. A pose
  // with NaN/inf, tilted or off the scene's terrain, or a negative index: invalid_argument.
  TrailFrame sense(const io::Pose& lidar_pose, int index, bool render = true);
  // Renders only the camera image (and labels) at time t into `frame`.
  void render(double t, TrailFrame& frame);
  io::Pose pose_at(double t) const;  // the lidar's pose
  io::Pose start_pose() const { return pose_at(0); }  // the trail's beginning (x = 0)
  // The lidar pose at world (x, y) heading `yaw` (radians, 0 = +x): z follows the ground,
  // t = 0. Non-finite input or a point off the terrain: invalid_argument.
  io::Pose pose_from(double x, double y, double yaw) const;
  // The terrain's surface class at (x, y) (the nearest terrain sample): smooth_trail,
  // rough_trail, puddle or grass; what the camera labels where it sees bare ground.
  std::uint32_t surface_at(double x, double y) const;
  bool on_trail(double x, double y) const;  // |y - the trail's centre at x| <= trail_half_width
  // The trail's two edges at x: {centre - trail_half_width, centre + trail_half_width} (the
  // lines a drive picture draws).
  std::array<double, 2> trail_edges(double x) const;
  // The x where the scene (terrain, vegetation) ends; the trail starts at x = 0, so this is
  // how far a drive can go. The sensors look ahead (lidar up to lidar_range_max, the
  // planner's arcs 20 m): a drive should stop that far before it.
  double trail_length() const;
  Scene& scene() { return *scene_; }
  const TrailConfig& config() const { return cfg_; }

 private:
  double centre_y(double x) const;
  void check_on_terrain(double x, double y, const char* what) const;
  void render_at(const io::Pose& lidar_pose, double t, TrailFrame& frame);
  TrailConfig cfg_;
  std::uint64_t seed_;
  std::unique_ptr<Scene> scene_;
};

UMWELT_API io::Calibration trail_calibration(const TrailConfig& config);

}  // namespace umwelt::sim
