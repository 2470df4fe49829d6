// Writes small simulated aerial recordings, each broken in one way, for the
// `umwelt map` regression tests of issue 10 §3 (tests/CMakeLists.txt runs the
// command on each): `umwelt_bad_recordings OUT` writes OUT/<case>/.
//   nan_origin0 / inf_origin1   origin_x of point 0 of frame 0 / 1 is NaN / Inf
//   huge_origin0 / huge_origin1 origin_x of point 0 of frame 0 / 1 is 3e38 (finite in f32)
//   nan_xz                      frame 1: one point's x NaN, another's z -Inf
//   empty_frame                 frame 1 holds no points
//   frame_dir                   frame 1's file is a directory
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>

#include "umwelt/io/recording.hpp"
#include "umwelt/sim/aerial.hpp"

namespace fs = std::filesystem;
using namespace umwelt;

namespace {
void write(const fs::path& dir, const std::function<void(int, io::PointCloud&)>& corrupt) {
  sim::AerialConfig c;
  c.pulse_rate = 3000;
  sim::AerialSim s(c, 1, 3);
  io::RecordingWriter w(dir.string(), "aerial", 1, sim::aerial_calibration(c));
  for (int k = 0; k < 3; ++k) {
    std::vector<io::Pose> poses;
    io::PointCloud p = s.scan(k, &poses);
    corrupt(k, p);
    w.add_frame(p);
    w.add_poses(poses);
  }
  w.finish();
}
}  // namespace

int main(int argc, char** argv) try {
  if (argc != 2) {
    std::fprintf(stderr, "usage: umwelt_bad_recordings OUT\n");
    return 2;
  }
  const fs::path out = argv[1];
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  write(out / "nan_origin0", [&](int k, io::PointCloud& p) { if (k == 0) p.origin_x[0] = nan; });
  write(out / "inf_origin1", [&](int k, io::PointCloud& p) { if (k == 1) p.origin_x[0] = inf; });
  write(out / "huge_origin0", [&](int k, io::PointCloud& p) { if (k == 0) p.origin_x[0] = 3e38; });
  write(out / "huge_origin1", [&](int k, io::PointCloud& p) { if (k == 1) p.origin_x[0] = 3e38; });
  write(out / "nan_xz", [&](int k, io::PointCloud& p) { if (k == 1) p.x[10] = nan, p.z[20] = -inf; });
  write(out / "empty_frame", [&](int k, io::PointCloud& p) { if (k == 1) p = io::PointCloud{}; });
  write(out / "frame_dir", [](int, io::PointCloud&) {});
  fs::remove(out / "frame_dir/frames/000001.ply");
  fs::create_directory(out / "frame_dir/frames/000001.ply");
  std::printf("bad recordings: %s\n", out.c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "umwelt_bad_recordings: %s\n", e.what());
  return 1;
}
