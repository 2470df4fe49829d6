#include "umwelt/trail/semantic_map.hpp"

#include <cmath>
#include <string>

#include "umwelt/error.hpp"
#include "umwelt/ops.hpp"

namespace umwelt::trail {
namespace {

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::invalid_argument, "trail::SemanticMap: " + why); }

std::vector<maps::ChannelSpec> label_channels(std::uint32_t classes) {
  return {{"class_sums", DType::f32, 0u, classes},
          {"label_count", DType::u32, 0u},
          {"label", DType::u32, ops::kLabelUnknown}};
}

const SemanticMapOptions& checked(const SemanticMapOptions& o) {
  if (o.classes < 2 || o.classes > ops::kLabelMaxClasses)
    fail("classes must be 2.." + std::to_string(ops::kLabelMaxClasses) + ", not " + std::to_string(o.classes));
  return o;
}

}  // namespace

std::array<double, 12> world_from_camera(const CameraRig& rig, const Pose& p) {
  const auto& m = rig.camera_from_lidar;
  for (double v : m)
    if (!std::isfinite(v)) fail("camera_from_lidar has a value that is not finite");
  if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1) fail("camera_from_lidar's last row is not 0 0 0 1");
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += m[4 * i + k] * m[4 * j + k];
      if (std::abs(d - (i == j ? 1.0 : 0.0)) > 1e-6) fail("camera_from_lidar's rotation is not orthonormal");
    }
  const double q[4] = {p.qx, p.qy, p.qz, p.qw};
  double n = 0;
  for (double v : q) n += v * v;
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !std::isfinite(n) ||
      std::abs(n - 1) > 1e-3)
    fail("the pose is not finite or its quaternion is not a unit quaternion");
  n = std::sqrt(n);
  const double x = q[0] / n, y = q[1] / n, z = q[2] / n, w = q[3] / n;
  const double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
                       2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                       2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
  // lidar_from_camera = [Rc^T | -Rc^T tc]; world_from_camera = world_from_lidar * lidar_from_camera.
  double lc[12];
  for (int i = 0; i < 3; ++i) {
    double t = 0;
    for (int k = 0; k < 3; ++k) {
      lc[4 * i + k] = m[4 * k + i];
      t -= m[4 * k + i] * m[4 * k + 3];
    }
    lc[4 * i + 3] = t;
  }
  const double pt[3] = {p.x, p.y, p.z};
  std::array<double, 12> out{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = j == 3 ? pt[i] : 0;
      for (int k = 0; k < 3; ++k) s += r[3 * i + k] * lc[4 * k + j];
      out[4 * i + j] = s;
    }
  return out;
}

SemanticMap::SemanticMap(Context& ctx, const maps::WorldPoint& center, const SemanticMapOptions& o)
    : ctx_(&ctx),
      opt_(checked(o)),
      map_(ctx, center, o.resolution, o.cells, o.cells, std::nullopt, label_channels(o.classes)) {
  frame_ = ctx.tensor(DType::i32, {std::size_t{o.classes} + 1, geometry().storage_size()});
  stats_ = ctx.tensor(DType::u32, {ops::kLabelProjectionStats});
  ops::label_frame_clear(ctx, frame_);
}

maps::ElevationMap::ScanStats SemanticMap::insert_scan(std::span<const double> points, std::span<const double> origins) {
  return map_.insert_scan(points, origins, opt_.lidar);
}

ops::PinholeCamera SemanticMap::camera(const CameraRig& rig, const std::array<double, 12>& wc,
                                       const std::array<double, 4>& box, const Shape& pixels) const {
  if (!(rig.fx > 0) || !(rig.fy > 0) || !std::isfinite(rig.fx) || !std::isfinite(rig.fy) || !std::isfinite(rig.cx) ||
      !std::isfinite(rig.cy))
    fail("the camera's intrinsics must be finite with fx, fy > 0");
  if (!(box[2] > box[0]) || !(box[3] > box[1]) || !std::isfinite(box[0] + box[1] + box[2] + box[3]))
    fail("the image box must be finite and not empty");
  for (double v : wc)
    if (!std::isfinite(v)) fail("world_from_camera has a value that is not finite");
  const double w = static_cast<double>(pixels[pixels.size() - 1]), h = static_cast<double>(pixels[pixels.size() - 2]);
  const double sx = (box[2] - box[0]) / w, sy = (box[3] - box[1]) / h;  // full-image pixels per projected pixel
  ops::PinholeCamera c;
  c.fx = static_cast<float>(rig.fx / sx), c.fy = static_cast<float>(rig.fy / sy);
  c.cx = static_cast<float>((rig.cx - box[0]) / sx), c.cy = static_cast<float>((rig.cy - box[1]) / sy);
  // Relative to the map's world origin, in double, then float (docs/ARCHITECTURE.md).
  const maps::WorldPoint o = map_.world_origin();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c.world_from_camera[4 * i + j] = static_cast<float>(wc[4 * i + j]);
    c.world_from_camera[4 * i + 3] = static_cast<float>(wc[4 * i + 3] - o[i]);
  }
  // A camera under the lowest surface seen in its own cell would label the ground
  // from below: a calibration error (camera_from_lidar), not something to map.
  const maps::VoxelCoord cell = maps::world_to_voxel({wc[3], wc[7], 0.0}, opt_.resolution);
  const maps::VoxelBox one{{cell[0], cell[1], roi().lo[2]}, {1, 1, 1}};
  if (roi().contains(cell[0], cell[1], roi().lo[2])) {
    const float ground = map_.min_z(one)[0];
    if (std::isfinite(ground) && wc[11] - o[2] <= ground)
      fail("the camera (z " + std::to_string(wc[11]) + " m) is at or below the ground mapped under it (" +
           std::to_string(ground + o[2]) + " m): check camera_from_lidar");
  }
  return c;
}

SemanticMap::ProjectionStats SemanticMap::insert_logp(const Tensor& logp, const CameraRig& rig,
                                                      const std::array<double, 12>& wc,
                                                      const std::array<double, 4>& box) {
  const Shape& s = logp.shape();
  if (s.size() < 3) fail("logp must be [K, h, w] or [1, K, h, w], not " + logp.describe());
  const ops::PinholeCamera c = camera(rig, wc, box, s);
  ops::fill(*ctx_, stats_, 0u);
  ops::label_project(*ctx_, geometry(), map_.grid().channel("max_z"), logp, c, frame_, stats_, opt_.projection);
  return merge();
}

SemanticMap::ProjectionStats SemanticMap::insert_ids(const Tensor& ids, float confidence, const CameraRig& rig,
                                                     const std::array<double, 12>& wc,
                                                     const std::array<double, 4>& box) {
  if (ids.shape().size() != 2) fail("a label image must be [h, w], not " + ids.describe());
  const ops::PinholeCamera c = camera(rig, wc, box, ids.shape());
  ops::fill(*ctx_, stats_, 0u);
  ops::label_project_ids(*ctx_, geometry(), map_.grid().channel("max_z"), ids, opt_.classes, confidence, c, frame_,
                         stats_, opt_.projection);
  return merge();
}

SemanticMap::ProjectionStats SemanticMap::merge() {
  const maps::VoxelGrid& g = map_.grid();
  ops::label_merge(*ctx_, geometry(), frame_, g.channel("class_sums"), g.channel("label_count"), g.channel("label"));
  const auto v = stats_.download<std::uint32_t>();
  ProjectionStats out{};
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = v[i];
  return out;
}

std::vector<std::uint32_t> SemanticMap::labels() const { return map_.grid().read("label", roi()).bits; }
std::vector<std::uint32_t> SemanticMap::counts() const { return map_.grid().read("label_count", roi()).bits; }
std::vector<float> SemanticMap::class_sum(std::uint32_t k) const {
  if (k >= opt_.classes) fail("class " + std::to_string(k) + " of " + std::to_string(opt_.classes));
  return map_.grid().read("class_sums", roi(), k).as_f32();
}

}  // namespace umwelt::trail
