// The trail pipeline (thesis 5.3) on every backend with the simulator's oracle
// labels: driving the first frames of a simulated trail, the cells it labels
// as ground classes agree with the terrain's true surface, the trail ahead is
// labelled trail, the planner finds a rewarding arc, and a bad frame (an image
// of another size, a NaN pose) is refused without touching the map.
#include <cmath>
#include <vector>

#include "support/backends.hpp"
#include "umwelt/sim/trail.hpp"
#include "umwelt/trail/pipeline.hpp"

namespace umwelt::test {
namespace {

trail::CameraRig rig_of(const sim::TrailConfig& cfg) {
  const io::Calibration cal = sim::trail_calibration(cfg);
  trail::CameraRig rig;
  rig.width = std::uint32_t(cfg.image_width), rig.height = std::uint32_t(cfg.image_height);
  rig.fx = cal.parameters.at("camera_fx"), rig.fy = cal.parameters.at("camera_fy");
  rig.cx = cal.parameters.at("camera_cx"), rig.cy = cal.parameters.at("camera_cy");
  rig.camera_from_lidar = cal.transforms.at("camera_from_lidar");
  return rig;
}

trail::Pose to_trail(const io::Pose& p) { return {p.x, p.y, p.z, p.qx, p.qy, p.qz, p.qw}; }

struct Rays {
  std::vector<double> points, origins;
};
Rays rays_of(const io::PointCloud& c) {
  Rays r;
  for (std::size_t i = 0; i < c.size(); ++i) {
    r.points.insert(r.points.end(), {double(c.x[i]), double(c.y[i]), double(c.z[i])});
    r.origins.insert(r.origins.end(), {double(c.origin_x[i]), double(c.origin_y[i]), double(c.origin_z[i])});
  }
  return r;
}

// A smaller camera and lidar than the default so that lavapipe keeps up.
sim::TrailConfig small_config() {
  sim::TrailConfig cfg;
  cfg.image_width = 160, cfg.image_height = 120;
  cfg.azimuth_steps = 256, cfg.beams = 32;
  return cfg;
}

class TrailPipelines : public BackendTest {};

// Four frames of seed 5's trail through a pipeline on `ctx`, with the oracle labels.
struct Drive {
  std::vector<std::uint32_t> labels, counts;
  std::vector<std::vector<float>> sums;  // per class
  maps::VoxelBox roi{};
  trail::FrameReport last;
};
Drive drive_oracle(Context& ctx, const sim::TrailConfig& cfg, sim::TrailSim& sim, const trail::PipelineOptions& o) {
  const io::Pose p0 = sim.start_pose();
  trail::Pipeline pipe(ctx, rig_of(cfg), {p0.x, p0.y, p0.z}, o);
  EXPECT_FALSE(pipe.segments());
  Drive d;
  for (int k = 0; k < 12; k += 3) {
    const sim::TrailFrame f = sim.frame(k);
    const Rays r = rays_of(f.cloud);
    trail::Frame frame;
    frame.pose = to_trail(f.pose);
    frame.yaw = 2 * std::atan2(f.pose.qz, f.pose.qw);
    frame.points = r.points, frame.origins = r.origins;
    frame.labels = f.labels;
    d.last = pipe.process(frame);
    EXPECT_TRUE(d.last.labelled);
    EXPECT_GT(d.last.projection[0], std::uint32_t(cfg.image_width * cfg.image_height / 3));
  }
  d.labels = pipe.map().labels(), d.counts = pipe.map().counts(), d.roi = pipe.map().roi();
  for (std::uint32_t k = 0; k < o.map.classes; ++k) d.sums.push_back(pipe.map().class_sum(k));
  return d;
}

TEST_P(TrailPipelines, OracleLabelsMapTheTrailAndThePlannerFollowsIt) {
  const sim::TrailConfig cfg = small_config();
  sim::TrailSim sim(cfg, 5, 12);
  trail::PipelineOptions o;
  o.map.cells = 200;  // 50 m
  const Drive d = drive_oracle(ctx(), cfg, sim, o);
  const trail::FrameReport& last = d.last;
  const auto& labels = d.labels;
  const maps::VoxelBox roi = d.roi;
  const double res = o.map.resolution;
  // Ground-class cells against the terrain's true surface class.
  std::size_t ground = 0, agree = 0, trail_cells = 0, trail_labelled_trail = 0;
  for (std::uint32_t j = 0; j < roi.size[1]; ++j)
    for (std::uint32_t i = 0; i < roi.size[0]; ++i) {
      const std::uint32_t l = labels[std::size_t(j) * roi.size[0] + i];
      const double x = (double(roi.lo[0]) + i + 0.5) * res, y = (double(roi.lo[1]) + j + 0.5) * res;
      const bool trail_label = l == sim::smooth_trail || l == sim::rough_trail || l == sim::puddle;
      if (trail_label || l == sim::grass) {
        ++ground;
        agree += sim.surface_at(x, y) == l;
      }
      if (l != ops::kLabelUnknown && sim.on_trail(x, y)) {
        ++trail_cells;
        trail_labelled_trail += trail_label;
      }
    }
  ASSERT_GT(ground, 500u);
  EXPECT_GT(double(agree) / double(ground), 0.8) << agree << " of " << ground;
  ASSERT_GT(trail_cells, 100u);
  EXPECT_GT(double(trail_labelled_trail) / double(trail_cells), 0.7);
  EXPECT_GT(last.plan.score, 0.0);
  EXPECT_EQ(last.plan.arcs.size(), 31u);
}

// The same frames on this backend and on cpu: the same map, bit for bit (the label
// family sums fixed-point integers, and the elevation update is exact).
TEST_P(TrailPipelines, EveryBackendBuildsTheSameMap) {
  const DeviceParam cpu = all_devices().front();
  if (GetParam().backend == cpu.backend) GTEST_SKIP() << "the reference itself";
  const sim::TrailConfig cfg = small_config();
  sim::TrailSim sim(cfg, 5, 12);
  trail::PipelineOptions o;
  o.map.cells = 200;
  const Drive here = drive_oracle(ctx(), cfg, sim, o), ref = drive_oracle(context_for(cpu), cfg, sim, o);
  EXPECT_EQ(here.labels, ref.labels);
  EXPECT_EQ(here.counts, ref.counts);
  for (std::size_t k = 0; k < ref.sums.size(); ++k) EXPECT_EQ(here.sums[k], ref.sums[k]) << "class " << k;
  EXPECT_EQ(here.last.plan.yaw_rate_deg, ref.last.plan.yaw_rate_deg);
  EXPECT_EQ(here.last.plan.score, ref.last.plan.score);
}

TEST_P(TrailPipelines, BadFramesChangeNothing) {
  const sim::TrailConfig cfg = small_config();
  sim::TrailSim sim(cfg, 6, 2);
  const io::Pose p0 = sim.start_pose();
  trail::PipelineOptions o;
  o.map.cells = 120;
  trail::Pipeline pipe(ctx(), rig_of(cfg), {p0.x, p0.y, p0.z}, o);
  const sim::TrailFrame f = sim.frame(0);
  const Rays r = rays_of(f.cloud);
  trail::Frame frame;
  frame.pose = to_trail(f.pose);
  frame.points = r.points, frame.origins = r.origins;
  frame.labels = f.labels;
  pipe.process(frame);
  const auto before = pipe.map().labels();
  const auto heights = pipe.map().max_z();
  std::vector<std::uint8_t> small(f.labels.begin(), f.labels.begin() + 100);
  trail::Frame wrong = frame;
  wrong.labels = small;
  EXPECT_THROW(pipe.process(wrong), Error);
  trail::Frame nan_pose = frame;
  nan_pose.pose.x = NAN;
  EXPECT_THROW(pipe.process(nan_pose), Error);
  trail::Frame nan_yaw = frame;
  nan_yaw.yaw = INFINITY;
  EXPECT_THROW(pipe.process(nan_yaw), Error);
  EXPECT_EQ(pipe.map().labels(), before);
  EXPECT_EQ(pipe.map().max_z(), heights);
}

UMWELT_INSTANTIATE_BACKENDS(TrailPipelines);

}  // namespace
}  // namespace umwelt::test
