#pragma once
// The decoupled 2.5-D semantic elevation map of thesis 5.3.3: a scrolling
// elevation map (per cell the lowest and highest height lidar supports) that
// also carries, per cell, the running sums of the log-probabilities of every
// camera pixel whose ray met the surface there (Eq. 5.6, naive-Bayes fusion of
// the per-pixel class distributions), how many pixels landed there, and the
// argmax label. Lidar scans build the surface; camera frames label it through
// ops::label_project, walking each pixel's ray over the cells until it meets
// the surface. Everything lives on the device and scrolls together. docs/TRAIL.md.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/label_projection.hpp"
#include "umwelt/maps/elevation_map.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::trail {

// A pinhole camera on the vehicle: intrinsics of its full image, and where it
// sits on the lidar (the vehicle frame the poses give).
struct CameraRig {
  std::uint32_t width = 0, height = 0;  // pixels of the full image
  double fx = 0, fy = 0, cx = 0, cy = 0;
  // A lidar-frame point into the camera frame (x right, y down, z forward), row-major 4x4.
  std::array<double, 16> camera_from_lidar{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

// A vehicle (lidar) pose in world metres, rotation as a unit quaternion.
struct Pose {
  double x = 0, y = 0, z = 0, qx = 0, qy = 0, qz = 0, qw = 1;
};

// The camera's world pose for a lidar pose: world_from_lidar * inverse(camera_from_lidar),
// row-major 3x4 [R | t] (camera axes in world coordinates, camera centre). Throws
// when the rig's transform is not rigid or a value is not finite.
UMWELT_API std::array<double, 12> world_from_camera(const CameraRig& rig, const Pose& pose);

struct SemanticMapOptions {
  float resolution = 0.25f;            // m per cell
  std::uint32_t cells = 400;           // cells per side (400 x 0.25 m = 100 m)
  std::uint32_t classes = 8;           // K: Table 5.4's
  ops::ElevationRayOptions lidar{1.f, 80.f};
  ops::LabelProjectionOptions projection;  // max depth, pixel sub-grid
};

class UMWELT_API SemanticMap {
 public:
  // A map of options.cells^2 cells centred on `center` (world metres).
  SemanticMap(Context& ctx, const maps::WorldPoint& center, const SemanticMapOptions& options = {});

  const SemanticMapOptions& options() const { return opt_; }
  maps::ElevationMap& elevation() { return map_; }
  const maps::ElevationMap& elevation() const { return map_; }
  const GridGeometry& geometry() const { return map_.geometry(); }
  maps::VoxelBox roi() const { return map_.roi(); }

  // Keeps `position` near the centre cell; the class sums scroll with the heights.
  bool scroll_to(const maps::WorldPoint& position, std::uint32_t slack = 0) { return map_.scroll_to(position, slack); }

  // One lidar scan (x, y, z triples of world metres; origins one per point or one).
  maps::ElevationMap::ScanStats insert_scan(std::span<const double> points, std::span<const double> origins);

  using ProjectionStats = std::array<std::uint32_t, ops::kLabelProjectionStats>;
  // One camera frame's per-pixel log-probabilities, f32 [K, h, w] (or [1, K, h, w]) on this
  // context, covering the image box [box[0], box[2]) x [box[1], box[3]) of the full
  // image in pixels (the whole image: {0, 0, width, height}): a network's output for
  // the frame resized to its input. world_from_camera as world_from_camera() gives it.
  ProjectionStats insert_logp(const Tensor& logp, const CameraRig& rig, const std::array<double, 12>& world_from_camera,
                              const std::array<double, 4>& box);
  // The same with a label image (u32 [h, w] on this context, ids < K; others are
  // bad pixels): `confidence` on the pixel's label, the rest spread evenly.
  ProjectionStats insert_ids(const Tensor& ids, float confidence, const CameraRig& rig,
                             const std::array<double, 12>& world_from_camera, const std::array<double, 4>& box);

  // Host copies over the ROI (x fastest): the label of every cell
  // (ops::kLabelUnknown where no pixel ever landed), the pixel counts, heights.
  std::vector<std::uint32_t> labels() const;
  std::vector<std::uint32_t> counts() const;
  std::vector<float> max_z() const { return map_.max_z(roi()); }
  std::vector<float> min_z() const { return map_.min_z(roi()); }
  // One class's running sum of log-probabilities over the ROI.
  std::vector<float> class_sum(std::uint32_t k) const;

 private:
  ProjectionStats merge();
  ops::PinholeCamera camera(const CameraRig& rig, const std::array<double, 12>& world_from_camera,
                            const std::array<double, 4>& box, const Shape& pixels) const;
  Context* ctx_;
  SemanticMapOptions opt_;
  maps::ElevationMap map_;
  Tensor frame_, stats_;
};

}  // namespace umwelt::trail
