// The trail pipeline (thesis 5.3, trail::Pipeline) per frame on each backend:
// the simulator's frames at its default sizes (a 64-beam x 1024-step lidar
// sweep, a 640 x 480 camera image), timed per step as the pipeline reports
// them — elevation update of the sweep, segmentation (dark-fcn 300 x 300 from
// tools/segnets.py, seeded weights: the speed of a trained one), label
// projection and fusion of the image, planning (31 arcs on the 400 x 400 map,
// the label map's download included) — with the oracle labels and with the
// network. The thesis: 35 ms segmentation (GTX 980M), 60 ms projection, < 5 ms
// planning, 10 Hz. The label projection's peer (a plain one-thread loop) is in
// bench/label_projection_bench.cpp; the planner's in trail_planner_bench.cpp.
//
//   build/bench/umwelt_bench_trail [FRAMES]   # default 12 frames (the first 2 not counted)
//   UMWELT_BENCH_ONLY=cpu ...                 # one backend
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "support.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/sim/trail.hpp"
#include "umwelt/trail/pipeline.hpp"

namespace {
using namespace umwelt;

trail::CameraRig rig_of(const sim::TrailConfig& cfg) {
  const io::Calibration cal = sim::trail_calibration(cfg);
  trail::CameraRig rig;
  rig.width = std::uint32_t(cfg.image_width), rig.height = std::uint32_t(cfg.image_height);
  rig.fx = cal.parameters.at("camera_fx"), rig.fy = cal.parameters.at("camera_fy");
  rig.cx = cal.parameters.at("camera_cx"), rig.cy = cal.parameters.at("camera_cy");
  rig.camera_from_lidar = cal.transforms.at("camera_from_lidar");
  return rig;
}

struct SimFrame {
  sim::TrailFrame f;
  std::vector<double> points, origins;
};

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(3, std::atoi(argv[1])) : 12;
  const int threads = bench::threads_from_env(2);
  setvbuf(stdout, nullptr, _IOLBF, 0);
  const char* only = std::getenv("UMWELT_BENCH_ONLY");
  const sim::TrailConfig cfg;
  sim::TrailSim sim(cfg, 1, frames);
  std::vector<SimFrame> data(static_cast<std::size_t>(frames));
  std::size_t rays = 0;
  for (int k = 0; k < frames; ++k) {
    SimFrame& s = data[std::size_t(k)];
    s.f = sim.frame(k);
    for (std::size_t i = 0; i < s.f.cloud.size(); ++i) {
      s.points.insert(s.points.end(), {double(s.f.cloud.x[i]), double(s.f.cloud.y[i]), double(s.f.cloud.z[i])});
      s.origins.insert(s.origins.end(),
                       {double(s.f.cloud.origin_x[i]), double(s.f.cloud.origin_y[i]), double(s.f.cloud.origin_z[i])});
    }
    rays += s.f.cloud.size();
  }
  const std::string model = std::string(UMWELT_SEGNETS_DIR) + "/darkfcn.opset13.onnx";
  std::printf("trail bench: %s, %d threads; %d simulated frames (%zu lidar rays each on average, %dx%d images), "
              "400 x 400 map of 0.25 m, 8 classes, dark-fcn %s\n",
              bench::cpu_name().c_str(), threads, frames, rays / std::size_t(frames), cfg.image_width,
              cfg.image_height, model.c_str());
  std::printf("%-10s %-8s %12s %12s %12s %12s %12s %8s\n", "backend", "labels", "elevation", "segment", "project",
              "plan", "total ms", "Hz");
  const trail::CameraRig rig = rig_of(cfg);
  for (const bench::Device& d : bench::devices(threads)) {
    if (only && d.options.backend != only) continue;
    Context& ctx = bench::context(d);
    for (const bool network : {false, true}) {
      if (network && !std::filesystem::exists(model)) {
        std::printf("%-10s dark-fcn: %s is not built (UMWELT_SEGNETS); skipped\n", d.label.c_str(), model.c_str());
        continue;
      }
      std::optional<nn::Graph> graph;
      trail::SegmenterInput input;
      if (network) graph = onnx::load_model(model).graph;
      const io::Pose p0 = data[0].f.pose;
      trail::Pipeline pipe(ctx, rig, {p0.x, p0.y, p0.z}, {}, std::move(graph), input);
      std::vector<double> e, s, p, l, t;
      for (int k = 0; k < frames; ++k) {
        const SimFrame& sf = data[std::size_t(k)];
        trail::Frame fr;
        fr.pose = {sf.f.pose.x, sf.f.pose.y, sf.f.pose.z, sf.f.pose.qx, sf.f.pose.qy, sf.f.pose.qz, sf.f.pose.qw};
        fr.yaw = 2 * std::atan2(sf.f.pose.qz, sf.f.pose.qw);
        fr.points = sf.points, fr.origins = sf.origins;
        if (network) fr.bgr = sf.f.rgb;
        else fr.labels = sf.f.labels;
        const trail::FrameReport r = pipe.process(fr);
        if (k < 2) continue;  // first use builds what each backend builds lazily
        e.push_back(r.elevation_ms), s.push_back(r.segmentation_ms), p.push_back(r.projection_ms);
        l.push_back(r.planning_ms), t.push_back(r.total_ms);
      }
      const double total = bench::median(t);
      std::printf("%-10s %-8s %12.2f %12.2f %12.2f %12.2f %12.2f %8.1f\n", d.label.c_str(),
                  network ? "dark-fcn" : "oracle", bench::median(e), bench::median(s), bench::median(p),
                  bench::median(l), total, total > 0 ? 1000 / total : 0.0);
    }
  }
  std::printf("medians over frames 3..%d; each step waited on (they add up to the total)\n", frames);
  return 0;
}
