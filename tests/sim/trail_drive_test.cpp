// The trail simulator's driving API (issue 14, closed loop): sensing from any pose, the
// ground-following poses, and the terrain queries the drive scores itself with.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "umwelt/error.hpp"
#include "umwelt/sim/trail.hpp"

using namespace umwelt;
using namespace umwelt::sim;

namespace {

constexpr double kPi = 3.14159265358979323846;

TrailConfig small_config() {
  TrailConfig c;
  c.image_width = 160, c.image_height = 120, c.azimuth_steps = 128;  // the properties need no more
  return c;
}

double yaw_of(const io::Pose& p) { return 2 * std::atan2(p.qz, p.qw); }

}  // namespace

TEST(SimTrailDrive, SensingFromTheTrailPoseIsTheFrame) {
  const TrailConfig c = small_config();
  TrailSim s(c, 7, 4);
  const TrailFrame f = s.frame(3);
  const TrailFrame g = s.sense(s.pose_at(3 * c.frame_seconds), 3);
  EXPECT_EQ(g.pose, f.pose);
  ASSERT_GT(f.cloud.size(), 0u);
  EXPECT_EQ(g.cloud.x, f.cloud.x);
  EXPECT_EQ(g.cloud.y, f.cloud.y);
  EXPECT_EQ(g.cloud.z, f.cloud.z);
  EXPECT_EQ(g.cloud.label, f.cloud.label);
  EXPECT_EQ(g.rgb, f.rgb);
  EXPECT_EQ(g.labels, f.labels);
  // Without the image: the same revolution, no pixels.
  const TrailFrame h = s.sense(s.pose_at(3 * c.frame_seconds), 3, false);
  EXPECT_EQ(h.cloud.x, f.cloud.x);
  EXPECT_TRUE(h.rgb.empty());
}

TEST(SimTrailDrive, StartAndPoseFromFollowTheGround) {
  const TrailConfig c = small_config();
  TrailSim s(c, 7, 4);
  EXPECT_EQ(s.start_pose(), s.pose_at(0));
  EXPECT_EQ(s.start_pose().x, 0.0);
  EXPECT_TRUE(s.on_trail(s.start_pose().x, s.start_pose().y));
  const io::Pose p = s.pose_from(3.5, -2.25, 0.7);
  EXPECT_EQ(p.x, 3.5);
  EXPECT_EQ(p.y, -2.25);
  EXPECT_NEAR(p.z, s.scene().terrain.height(3.5, -2.25) + c.lidar_height, 1e-12);
  EXPECT_NEAR(yaw_of(p), 0.7, 1e-12);
  EXPECT_NEAR(p.qx * p.qx + p.qy * p.qy + p.qz * p.qz + p.qw * p.qw, 1.0, 1e-12);
  // The trail's own pose from pose_from: the same place, height and heading.
  const io::Pose t = s.pose_at(0.3), u = s.pose_from(t.x, t.y, yaw_of(t));
  EXPECT_EQ(u.z, t.z);
  EXPECT_NEAR(yaw_of(u), yaw_of(t), 1e-12);
  // The scene reaches well past the drive the constructor was asked for (4 frames at 2 m/s).
  EXPECT_GT(s.trail_length(), 100.0);
  EXPECT_NO_THROW(s.pose_from(s.trail_length() - 1, 0, 0));
  EXPECT_THROW(s.pose_from(s.trail_length() + 1, 0, 0), Error);
}

TEST(SimTrailDrive, ARotatedPoseSeesOtherData) {
  const TrailConfig c = small_config();
  TrailSim s(c, 7, 4);
  const io::Pose p = s.pose_at(0.2);
  const io::Pose q = s.pose_from(p.x, p.y, yaw_of(p) + kPi / 2);
  const TrailFrame a = s.sense(p, 2), b = s.sense(q, 2);
  EXPECT_EQ(b.pose.x, a.pose.x);
  EXPECT_EQ(b.pose.z, a.pose.z);
  EXPECT_NE(b.cloud.x, a.cloud.x);
  EXPECT_NE(b.labels, a.labels);
  // Looking along the trail the bottom centre pixel sees trail; turned 90 degrees it sees the
  // trail's side (the trail is 3.2 m wide, the camera sees the ground ~2 m ahead): the label
  // images differ a lot, not by noise.
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.labels.size(); ++k) differ += a.labels[k] != b.labels[k];
  EXPECT_GT(differ, a.labels.size() / 10);
  // The lidar sweep starts at the heading, so the same spot gives its points in another order.
  EXPECT_NE(a.cloud.label, b.cloud.label);
}

// Pixels looking down near the vehicle: the label image agrees with surface_at where the
// pixel's ray meets the ground, and with on_trail away from the trail's edge. The ray comes
// from the recording's calibration (camera_from_lidar, fx, cx, cy) and the lidar pose, and
// meets the terrain by marching its height field: none of the renderer's code.
TEST(SimTrailDrive, SurfaceAndOnTrailAgreeWithTheLabelsUnderTheCamera) {
  const TrailConfig c = small_config();
  TrailSim s(c, 11, 40);
  const io::Calibration cal = trail_calibration(c);
  const auto& m = cal.transforms.at("camera_from_lidar");  // row-major 4x4: [R | -R t]
  const double fx = cal.parameters.at("camera_fx"), cx = cal.parameters.at("camera_cx"),
               cy = cal.parameters.at("camera_cy");
  int checked = 0, agree = 0, trail_checked = 0, trail_agree = 0, grass_checked = 0;
  for (int n = 0; n < 10; ++n) {
    // On the trail, and (odd n) near its left edge, so that grass is under the camera too.
    const int frame = 8 * (n / 2);
    const io::Pose centre_pose = s.pose_at(frame * c.frame_seconds);
    const TrailFrame f =
        n % 2 ? s.sense(s.pose_from(centre_pose.x, centre_pose.y + 1.4, yaw_of(centre_pose)), frame) : s.frame(frame);
    const double yaw = yaw_of(f.pose), cw = std::cos(yaw), sw = std::sin(yaw);
    // The camera centre in the lidar frame: -R^T (-R t) = t.
    std::array<double, 3> centre{};
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) centre[std::size_t(i)] -= m[std::size_t(4 * k + i)] * m[std::size_t(4 * k + 3)];
    for (int v = c.image_height - 12; v < c.image_height; v += 4)
      for (int u = 8; u < c.image_width; u += 16) {
        const std::array<double, 3> ray_cam{(u + 0.5 - cx) / fx, (v + 0.5 - cy) / fx, 1};
        std::array<double, 3> d{};  // R^T ray: the lidar frame
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) d[std::size_t(i)] += m[std::size_t(4 * k + i)] * ray_cam[std::size_t(k)];
        const double ox = f.pose.x + cw * centre[0] - sw * centre[1], oy = f.pose.y + sw * centre[0] + cw * centre[1],
                     oz = f.pose.z + centre[2];
        const double dx = cw * d[0] - sw * d[1], dy = sw * d[0] + cw * d[1], dz = d[2];
        // March 1 cm steps (in ray length per unit of ray_cam) until below the ground.
        double t = 0, hx = 0, hy = 0;
        bool hit = false;
        for (; t < 20; t += 0.01) {
          hx = ox + t * dx, hy = oy + t * dy;
          if (oz + t * dz <= s.scene().terrain.height(hx, hy)) {
            hit = true;
            break;
          }
        }
        ASSERT_TRUE(hit) << "pixel " << u << ", " << v << " looks down";
        const std::uint8_t label = f.labels[std::size_t(v) * std::size_t(c.image_width) + std::size_t(u)];
        if (label == trail_obstacle || label == low_veg || label == high_veg) continue;  // something stands on it
        const std::uint32_t surface = s.surface_at(hx, hy);
        EXPECT_TRUE(surface == smooth_trail || surface == rough_trail || surface == puddle || surface == grass);
        // Near a class boundary the 1 cm march and the nearest terrain sample may disagree.
        bool uniform = true;
        for (const double e : {-0.15, 0.15})
          uniform = uniform && s.surface_at(hx + e, hy) == surface && s.surface_at(hx, hy + e) == surface;
        if (uniform) ++checked, agree += label == surface, grass_checked += surface == grass;
        const bool on = s.on_trail(hx, hy);
        if (on == s.on_trail(hx, hy - 0.3) && on == s.on_trail(hx, hy + 0.3)) {
          ++trail_checked;
          const bool trail_label = label == smooth_trail || label == rough_trail || label == puddle;
          trail_agree += trail_label == on;
        }
      }
  }
  ASSERT_GT(checked, 40);
  EXPECT_GT(grass_checked, 10);  // both kinds of ground: the check could fail either way
  EXPECT_GE(agree, checked * 95 / 100) << agree << " of " << checked;
  ASSERT_GT(trail_checked, 40);
  EXPECT_GE(trail_agree, trail_checked * 95 / 100) << trail_agree << " of " << trail_checked;
  const io::Pose p = s.pose_at(0);
  EXPECT_TRUE(s.on_trail(p.x, p.y));
  EXPECT_FALSE(s.on_trail(p.x, p.y + c.trail_half_width + 0.1));
  EXPECT_EQ(s.surface_at(p.x, p.y + 10), std::uint32_t(grass));
}

TEST(SimTrailDrive, BadPosesAreRefused) {
  const TrailConfig c = small_config();
  TrailSim s(c, 7, 4);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto code_of = [](auto&& call) {
    try {
      call();
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::io;  // did not throw
  };
  EXPECT_EQ(code_of([&] { s.pose_from(nan, 0, 0); }), ErrorCode::invalid_argument);
  EXPECT_EQ(code_of([&] { s.pose_from(0, inf, 0); }), ErrorCode::invalid_argument);
  EXPECT_EQ(code_of([&] { s.pose_from(0, 0, nan); }), ErrorCode::invalid_argument);
  EXPECT_EQ(code_of([&] { s.pose_from(-1e6, 0, 0); }), ErrorCode::invalid_argument);  // off the scene
  EXPECT_EQ(code_of([&] { s.surface_at(nan, 0); }), ErrorCode::invalid_argument);
  io::Pose p = s.start_pose();
  for (double io::Pose::*field : {&io::Pose::x, &io::Pose::y, &io::Pose::z, &io::Pose::qz, &io::Pose::qw}) {
    io::Pose q = p;
    q.*field = nan;
    EXPECT_EQ(code_of([&] { s.sense(q, 0, false); }), ErrorCode::invalid_argument);
  }
  io::Pose tilted = p;
  tilted.qx = 0.1;
  EXPECT_EQ(code_of([&] { s.sense(tilted, 0, false); }), ErrorCode::invalid_argument);
  io::Pose scaled = p;
  scaled.qw *= 2;
  EXPECT_EQ(code_of([&] { s.sense(scaled, 0, false); }), ErrorCode::invalid_argument);
  EXPECT_EQ(code_of([&] { s.sense(p, -1, false); }), ErrorCode::invalid_argument);
  try {
    s.sense(s.pose_from(0, 0, 0), 0, false);
    io::Pose far = p;
    far.x = 1e5;
    s.sense(far, 0, false);
    FAIL() << "a pose off the terrain was sensed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("off the scene's terrain"), std::string::npos) << e.what();
  }
}
