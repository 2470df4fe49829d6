// The trail pipeline of thesis 5.3 on the command line (trail::Pipeline):
//   `umwelt map trail RECORDING`   maps a recorded drive (lidar + camera) and
//                                  plans on it, frame by frame;
//   `umwelt drive trail`           closes the loop in the simulator: each frame
//                                  the sensors are simulated at the vehicle's
//                                  pose, the pipeline maps and plans, and the
//                                  chosen yaw rate moves the vehicle.
// Both write a picture of the semantic map (cells in their label's colour,
// shaded by height; unknown cells dark) with the path, and print the per-step
// timing. docs/TRAIL.md.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands/commands.hpp"
#include "commands/frame_rays.hpp"
#include "commands/options.hpp"
#include "umwelt/file.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/sim/config.hpp"
#include "umwelt/sim/trail.hpp"
#include "umwelt/trail/pipeline.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::cli {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

constexpr const char* kMapTrailUsage =
    "usage: umwelt map trail RECORDING [--model MODEL.onnx] [--out DIR] [--backend B] [--stride N]\n"
    "                        [--max-depth M] [--confidence P] [--arc-length L]\n"
    "  maps a trail drive frame by frame: lidar into the 2.5-D elevation map, each camera image\n"
    "  segmented by MODEL (else the recording's label images, the oracle) and projected onto it,\n"
    "  the reactive planner run on the result; writes DIR/trail_map.png and DIR/trail_plan.csv\n"
    "  (default DIR: the recording's folder)\n";

constexpr const char* kDriveUsage =
    "usage: umwelt drive trail [--seed N] [--runs R] [--seconds S] [--model MODEL.onnx] [--out DIR]\n"
    "                          [--backend B] [--frames] [--config FILE.json] [--stride N] [--max-depth M]\n"
    "                          [--confidence P] [--arc-length L]\n"
    "  drives the simulated ATV with the trail pipeline in the loop from the trail's start for S\n"
    "  seconds (default 20), R runs from seed N on (default 1 from 1); labels from MODEL, else the\n"
    "  simulator's label images (the oracle). Writes DIR/drive_<seed>.png (map, path, trail),\n"
    "  DIR/drive_<seed>.csv, with --frames DIR/frames_<seed>/NNNNNN.png, and prints per run the\n"
    "  distance driven before leaving the trail and the share of time on trail surfaces\n";

[[noreturn]] void bad(const char* usage, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, why + "\n" + usage);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double yaw_of(const trail::Pose& p) {
  return std::atan2(2 * (p.qw * p.qz + p.qx * p.qy), 1 - 2 * (p.qy * p.qy + p.qz * p.qz));
}

trail::Pose to_trail(const io::Pose& p) { return {p.x, p.y, p.z, p.qx, p.qy, p.qz, p.qw}; }

// The rig from a recording's calibration (the trail simulator writes these keys).
trail::CameraRig rig_from(const io::Calibration& cal, const std::string& what) {
  auto get = [&](const char* key) {
    const auto it = cal.parameters.find(key);
    if (it == cal.parameters.end())
      throw Error(ErrorCode::invalid_argument, what + ": the calibration has no `" + key + "` (a camera is needed)");
    return it->second;
  };
  trail::CameraRig rig;
  const double w = get("camera_width"), h = get("camera_height_px");
  if (!(w >= 1 && w <= 16384 && h >= 1 && h <= 16384 && w == std::floor(w) && h == std::floor(h)))
    throw Error(ErrorCode::invalid_argument, what + ": camera_width / camera_height_px must be whole numbers 1..16384");
  rig.width = static_cast<std::uint32_t>(w), rig.height = static_cast<std::uint32_t>(h);
  rig.fx = get("camera_fx"), rig.fy = get("camera_fy"), rig.cx = get("camera_cx"), rig.cy = get("camera_cy");
  const auto t = cal.transforms.find("camera_from_lidar");
  if (t == cal.transforms.end())
    throw Error(ErrorCode::invalid_argument, what + ": the calibration has no `camera_from_lidar` transform");
  rig.camera_from_lidar = t->second;
  return rig;
}

// The pose at time t: position interpolated linearly, rotation by normalised
// linear interpolation of the quaternions; none when no pose lies within
// max_gap seconds of t on both sides (or on the one side at the ends).
std::optional<trail::Pose> pose_at(const std::vector<io::Pose>& poses, double t, double max_gap) {
  if (poses.empty()) return std::nullopt;
  const auto it = std::lower_bound(poses.begin(), poses.end(), t, [](const io::Pose& p, double v) { return p.t < v; });
  if (it != poses.end() && it->t == t) return to_trail(*it);
  if (it == poses.begin() || it == poses.end()) {
    const io::Pose& p = it == poses.end() ? poses.back() : *it;
    if (std::abs(p.t - t) > max_gap) return std::nullopt;
    return to_trail(p);
  }
  const io::Pose &a = *(it - 1), &b = *it;
  if (t - a.t > max_gap || b.t - t > max_gap) return std::nullopt;
  const double u = (t - a.t) / (b.t - a.t);
  const double s = a.qx * b.qx + a.qy * b.qy + a.qz * b.qz + a.qw * b.qw < 0 ? -1 : 1;
  trail::Pose p{a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), a.z + u * (b.z - a.z),
                (1 - u) * a.qx + u * s * b.qx, (1 - u) * a.qy + u * s * b.qy, (1 - u) * a.qz + u * s * b.qz,
                (1 - u) * a.qw + u * s * b.qw};
  const double n = std::sqrt(p.qx * p.qx + p.qy * p.qy + p.qz * p.qz + p.qw * p.qw);
  if (!(n > 0)) return std::nullopt;
  p.qx /= n, p.qy /= n, p.qz /= n, p.qw /= n;
  return p;
}

// The semantic map from above, 2 pixels per cell, north up: each known cell in
// its label's colour shaded by its height (unknown: dark grey), then the path
// (white) and, when given, the trail's edges (thin black) and the last plan's arc.
struct PathPoint {
  double x, y;
};
cv::Mat draw_map(const trail::SemanticMap& map, const std::vector<PathPoint>& path,
                 const std::vector<std::vector<PathPoint>>& edges) {
  const maps::VoxelBox roi = map.roi();
  const int nx = int(roi.size[0]), ny = int(roi.size[1]), px = 2;
  const auto labels = map.labels();
  const auto top = map.max_z();
  float zlo = INFINITY, zhi = -INFINITY;
  for (float z : top)
    if (std::isfinite(z)) zlo = std::min(zlo, z), zhi = std::max(zhi, z);
  cv::Mat img(ny * px, nx * px, CV_8UC3, cv::Scalar(40, 40, 40));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::size_t k = std::size_t(j) * std::size_t(nx) + std::size_t(i);
      cv::Scalar c(40, 40, 40);
      const double shade = std::isfinite(top[k]) && zhi > zlo ? 0.6 + 0.4 * (top[k] - zlo) / (zhi - zlo) : 0.8;
      if (labels[k] < sim::trail_label_count) {
        const auto& col = sim::kTrailLabelColours[labels[k]];
        c = cv::Scalar(col[0] * shade, col[1] * shade, col[2] * shade);
      } else if (std::isfinite(top[k])) {
        c = cv::Scalar(110 * shade, 110 * shade, 110 * shade);  // seen by lidar, never labelled
      }
      cv::rectangle(img, cv::Rect(i * px, (ny - 1 - j) * px, px, px), c, cv::FILLED);
    }
  const double r = map.options().resolution;
  auto to_px = [&](const PathPoint& p) {
    return cv::Point(int(std::lround((p.x / r - roi.lo[0]) * px)), int(std::lround((ny - (p.y / r - roi.lo[1])) * px)));
  };
  for (const auto& e : edges)
    for (std::size_t i = 1; i < e.size(); ++i) cv::line(img, to_px(e[i - 1]), to_px(e[i]), cv::Scalar(0, 0, 0), 1);
  for (std::size_t i = 1; i < path.size(); ++i) cv::line(img, to_px(path[i - 1]), to_px(path[i]), cv::Scalar(255, 255, 255), 2);
  return img;
}

void write_png(const std::string& path, const cv::Mat& img) {
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", img, png)) throw Error(ErrorCode::io, path + ": PNG encoding failed");
  OutputFile f(path);
  f.write(png.data(), png.size());
  f.commit();
}

struct Steps {
  std::vector<double> elevation, segmentation, projection, planning, total;
  void add(const trail::FrameReport& r) {
    elevation.push_back(r.elevation_ms), planning.push_back(r.planning_ms), total.push_back(r.total_ms);
    if (r.labelled) segmentation.push_back(r.segmentation_ms), projection.push_back(r.projection_ms);
  }
  void print(const Context& ctx) const {
    std::printf("per frame on %s `%s` (median ms): elevation %.2f, segmentation %.2f, label projection %.2f, "
                "planning %.2f, total %.2f (%.1f Hz)\n",
                std::string(to_string(ctx.backend())).c_str(), ctx.device().name.c_str(), median(elevation),
                median(segmentation), median(projection), median(planning), median(total),
                median(total) > 0 ? 1000 / median(total) : 0.0);
  }
};

struct Common {
  std::string model, out, backend;
  trail::PipelineOptions options;
};

// Options both commands take; returns false when `a` is not one of them.
bool common_option(const char* usage, const std::vector<std::string>& args, std::size_t& i, Common& c) {
  const std::string& a = args[i];
  auto value = [&]() -> const std::string& {
    if (i + 1 >= args.size()) bad(usage, a + " needs a value");
    return args[++i];
  };
  if (a == "--model") c.model = value();
  else if (a == "--out") c.out = value();
  else if (a == "--backend") c.backend = value();
  else if (a == "--stride") c.options.map.projection.stride = std::uint32_t(parse_count(a, value(), 1, 64));
  else if (a == "--max-depth") c.options.map.projection.max_depth = float(parse_real(a, value(), 1, 1000));
  else if (a == "--confidence") c.options.oracle_confidence = float(parse_real(a, value(), 0.2, 0.999));
  else if (a == "--arc-length") c.options.planner.length = parse_real(a, value(), 1, 100);
  else return false;
  return true;
}

struct Network {
  std::optional<nn::Graph> graph;
  trail::SegmenterInput input;
};
Network load_network(const std::string& path) {
  Network n;
  if (path.empty()) return n;
  onnx::Model m = onnx::load_model(path);
  n.input = trail::segmenter_input_from_metadata(m.metadata);
  n.graph = std::move(m.graph);
  return n;
}

}  // namespace

int map_trail(const std::vector<std::string>& args) {
  Common c;
  std::string dir;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (common_option(kMapTrailUsage, args, i, c)) continue;
    if (args[i] == "-h" || args[i] == "--help") {
      std::fputs(kMapTrailUsage, stdout);
      return 0;
    }
    if (!args[i].empty() && args[i][0] == '-') bad(kMapTrailUsage, "unknown option " + args[i]);
    if (!dir.empty()) bad(kMapTrailUsage, "one recording only");
    dir = args[i];
  }
  if (dir.empty()) bad(kMapTrailUsage, "no recording given");
  const io::Recording rec = io::read_recording(dir);
  if (rec.images.empty()) throw Error(ErrorCode::invalid_argument, dir + ": the recording has no camera images (images.csv)");
  if (rec.poses.empty()) throw Error(ErrorCode::invalid_argument, dir + ": the recording has no poses");
  const trail::CameraRig rig = rig_from(rec.calibration, dir);
  if (c.out.empty()) c.out = dir;
  fs::create_directories(c.out);
  Network net = load_network(c.model);

  ContextOptions co;
  co.backend = c.backend;
  Context ctx(co);
  const io::Pose& p0 = rec.poses.front();
  trail::Pipeline pipe(ctx, rig, {p0.x, p0.y, p0.z}, c.options, std::move(net.graph), net.input);
  std::printf("map trail %s: %zu frames, %zu images of %u x %u, labels from %s, on %s `%s`\n", dir.c_str(),
              rec.frames.size(), rec.images.size(), rig.width, rig.height,
              c.model.empty() ? "the recording's label images (oracle)" : c.model.c_str(),
              std::string(to_string(ctx.backend())).c_str(), ctx.device().name.c_str());

  Steps steps;
  std::vector<PathPoint> path;
  std::string csv = "frame,t,x,y,yaw_deg,yaw_rate_deg,score,pixels_projected,pixels_no_surface,pixels_bad\n";
  std::size_t images_used = 0, no_pose = 0, unreadable = 0, dropped_points = 0;
  for (std::size_t i = 0; i < rec.frames.size(); ++i) {
    const io::FrameInfo& fi = rec.frames[i];
    const io::PointCloud cloud = io::read_frame(rec, i);
    dropped_points += cloud.dropped_nonfinite;
    const FrameRays rays = frame_rays(cloud, dir + " frame " + std::to_string(i));
    // This frame's image: the first taken during the frame.
    const io::ImageInfo* image = nullptr;
    for (const io::ImageInfo& im : rec.images)
      if (im.t >= fi.t_start && im.t <= fi.t_end) {
        image = &im;
        break;
      }
    const double t = image ? image->t : 0.5 * (fi.t_start + fi.t_end);
    const std::optional<trail::Pose> pose = pose_at(rec.poses, t, 0.25);
    if (!pose) {  // an image (or frame) with no pose near it: skipped and counted
      ++no_pose;
      continue;
    }
    trail::Frame frame;
    frame.pose = *pose;
    frame.yaw = yaw_of(*pose);
    frame.points = rays.points, frame.origins = rays.origins;
    cv::Mat bgr, labels;
    if (image) {
      const fs::path base(rec.dir);
      if (!c.model.empty()) bgr = cv::imread((base / image->file).string(), cv::IMREAD_COLOR);
      else if (!image->label_file.empty()) labels = cv::imread((base / image->label_file).string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat& got = c.model.empty() ? labels : bgr;
      if (got.empty() || got.cols != int(rig.width) || got.rows != int(rig.height)) {
        ++unreadable;  // missing, not an image, or not the rig's size: the lidar still counts
      } else if (!c.model.empty()) {
        frame.bgr = {bgr.data, bgr.total() * 3};
      } else {
        frame.labels = {labels.data, labels.total()};
      }
    }
    const trail::FrameReport r = pipe.process(frame);
    steps.add(r);
    images_used += r.labelled;
    path.push_back({pose->x, pose->y});
    char line[256];
    std::snprintf(line, sizeof line, "%zu,%.3f,%.3f,%.3f,%.2f,%.1f,%.3f,%u,%u,%u\n", i, t, pose->x, pose->y,
                  frame.yaw * 180 / kPi, r.plan.yaw_rate_deg, r.plan.score, r.projection[0], r.projection[1],
                  r.projection[2]);
    csv += line;
  }
  const std::string png = (fs::path(c.out) / "trail_map.png").string(), plan = (fs::path(c.out) / "trail_plan.csv").string();
  write_png(png, draw_map(pipe.map(), path, {}));
  OutputFile f(plan);
  f.write(csv.data(), csv.size());
  f.commit();
  std::printf("%zu images projected; skipped: %zu frames without a pose near them, %zu images unreadable or of "
              "another size; %zu non-finite points dropped\n",
              images_used, no_pose, unreadable, dropped_points);
  steps.print(ctx);
  std::printf("wrote %s and %s\n", png.c_str(), plan.c_str());
  return 0;
}

// How far ahead of the vehicle the scene must exist: the camera's projection depth and the
// planner's 20 m arcs, with margin.
constexpr double kLookAhead = 45;

int drive(const std::vector<std::string>& args) {
  if (args.empty() || args[0] != "trail") bad(kDriveUsage, "umwelt drive takes the scenario `trail`");
  Common c;
  c.out = ".";
  std::uint64_t seed = 1, runs = 1;
  double seconds = 20;
  bool frames_out = false;
  std::string config;
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (common_option(kDriveUsage, args, i, c)) continue;
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) bad(kDriveUsage, a + " needs a value");
      return args[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kDriveUsage, stdout);
      return 0;
    }
    if (a == "--seed") seed = parse_count(a, value(), 0, 1ull << 62);
    else if (a == "--runs") runs = parse_count(a, value(), 1, 100);
    else if (a == "--seconds") seconds = parse_real(a, value(), 0.1, 3600);
    else if (a == "--frames") frames_out = true;
    else if (a == "--config") config = value();
    else bad(kDriveUsage, "unknown option " + a);
  }
  fs::create_directories(c.out);
  const sim::TrailConfig cfg = config.empty() ? sim::TrailConfig{} : sim::load_trail_config(config);
  const io::Calibration cal = sim::trail_calibration(cfg);
  const trail::CameraRig rig = rig_from(cal, "the simulator");
  Network net = load_network(c.model);
  ContextOptions co;
  co.backend = c.backend;
  Context ctx(co);
  const double dt = cfg.frame_seconds, speed = c.options.planner.speed;
  const int frames = std::max(1, int(std::lround(seconds / dt)));
  std::printf("drive trail: %llu run(s) of %.1f s (%d frames of %.2f s at %.2f m/s), labels from %s, on %s `%s`\n",
              static_cast<unsigned long long>(runs), seconds, frames, dt, speed,
              c.model.empty() ? "the simulator (oracle)" : c.model.c_str(), std::string(to_string(ctx.backend())).c_str(),
              ctx.device().name.c_str());
  std::vector<double> before_leaving, on_surface;
  Steps steps;
  for (std::uint64_t run = 0; run < runs; ++run) {
    const std::uint64_t s = seed + run;
    // The scene must reach past everything the run can drive (speed * seconds) plus the
    // sensors' and the planner's look-ahead (kLookAhead).
    sim::TrailSim sim(cfg, s, int(std::ceil((frames * speed * dt + kLookAhead) / (cfg.speed * dt))) + 1);
    io::Pose pose = sim.start_pose();
    double yaw = 2 * std::atan2(pose.qz, pose.qw);
    std::optional<nn::Graph> graph;
    if (net.graph) graph = *net.graph;
    trail::Pipeline pipe(ctx, rig, {pose.x, pose.y, pose.z}, c.options, std::move(graph), net.input);
    std::vector<PathPoint> path{{pose.x, pose.y}};
    std::string csv = "frame,t,x,y,yaw_deg,yaw_rate_deg,score,on_trail,surface,total_ms\n";
    double driven = 0, left_at = -1;
    int on_trail_frames = 0, sensed = 0, k = 0;
    const std::string frames_dir = (fs::path(c.out) / ("frames_" + std::to_string(s))).string();
    if (frames_out) fs::create_directories(frames_dir);
    for (; k < frames; ++k) {
      const sim::TrailFrame f = sim.sense(pose, k);
      const FrameRays rays = frame_rays(f.cloud, "simulated frame " + std::to_string(k));
      trail::Frame frame;
      frame.pose = to_trail(pose);
      frame.yaw = yaw;
      frame.points = rays.points, frame.origins = rays.origins;
      if (net.graph) frame.bgr = f.rgb;
      else frame.labels = f.labels;
      const trail::FrameReport r = pipe.process(frame);
      steps.add(r);
      const bool on = sim.on_trail(pose.x, pose.y);
      const std::uint32_t surface = sim.surface_at(pose.x, pose.y);
      ++sensed;
      on_trail_frames += surface == sim::smooth_trail || surface == sim::rough_trail || surface == sim::puddle;
      if (!on && left_at < 0) left_at = driven;
      char line[256];
      std::snprintf(line, sizeof line, "%d,%.2f,%.3f,%.3f,%.2f,%.1f,%.3f,%d,%s,%.2f\n", k, k * dt, pose.x, pose.y,
                    yaw * 180 / kPi, r.plan.yaw_rate_deg, r.plan.score, on ? 1 : 0, sim::kTrailLabelNames[surface],
                    r.total_ms);
      csv += line;
      if (frames_out) {
        char name[32];
        std::snprintf(name, sizeof name, "/%06d.png", k);
        write_png(frames_dir + name, draw_map(pipe.map(), path, {}));
      }
      // One frame period on the chosen arc: constant speed and yaw rate.
      const double w = r.plan.yaw_rate_deg * kPi / 180;
      const double x = pose.x + speed * dt * std::cos(yaw + 0.5 * w * dt);
      const double y = pose.y + speed * dt * std::sin(yaw + 0.5 * w * dt);
      yaw += w * dt;
      driven += speed * dt;
      if (x >= sim.trail_length() - kLookAhead) break;  // the end of the simulated trail
      try {
        pose = sim.pose_from(x, y, yaw);
      } catch (const std::invalid_argument&) {
        break;  // driven off the simulated terrain: the run ends there
      }
      pose.t = (k + 1) * dt;
      path.push_back({pose.x, pose.y});
    }
    const double before = left_at < 0 ? driven : left_at;
    before_leaving.push_back(before);
    on_surface.push_back(double(on_trail_frames) / double(std::max(sensed, 1)));
    // The trail's edges over the map, sampled every metre.
    std::vector<std::vector<PathPoint>> edges(2);
    const maps::VoxelBox roi = pipe.map().roi();
    const double r = pipe.map().options().resolution;
    for (double x = roi.lo[0] * r; x <= (roi.lo[0] + double(roi.size[0])) * r; x += 0.5) {
      const auto e = sim.trail_edges(x);
      edges[0].push_back({x, e[0]}), edges[1].push_back({x, e[1]});
    }
    const std::string png = (fs::path(c.out) / ("drive_" + std::to_string(s) + ".png")).string();
    const std::string csv_path = (fs::path(c.out) / ("drive_" + std::to_string(s) + ".csv")).string();
    write_png(png, draw_map(pipe.map(), path, edges));
    OutputFile f(csv_path);
    f.write(csv.data(), csv.size());
    f.commit();
    std::printf("seed %llu: %.1f m driven, %.1f m before leaving the trail%s, %.0f %% of the time on trail surfaces; "
                "wrote %s\n",
                static_cast<unsigned long long>(s), driven, before, left_at < 0 ? " (never left)" : "",
                100 * on_surface.back(), png.c_str());
  }
  if (runs > 1) {
    double mean_before = 0, mean_on = 0;
    for (std::size_t i = 0; i < before_leaving.size(); ++i) mean_before += before_leaving[i], mean_on += on_surface[i];
    std::printf("over %llu seeds: mean %.1f m before leaving the trail (median %.1f), mean %.0f %% on trail surfaces\n",
                static_cast<unsigned long long>(runs), mean_before / double(runs), median(before_leaving),
                100 * mean_on / double(runs));
  }
  steps.print(ctx);
  return 0;
}

}  // namespace umwelt::cli
