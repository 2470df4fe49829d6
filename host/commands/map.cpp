// `umwelt map RECORDING`: the volumetric map of a lidar recording (thesis 3.3.4,
// 4.3.1). Every frame's rays (ray origin -> point) are cast on the device into
// a dense scrolling ROI of hit / pass counters that follows the sensor; voxels
// that leave the ROI go to an OpenVDB store, so nothing seen is lost. The
// per-frame work is maps::Mapper's; this reads, feeds it and reports. Writes
// DIR/map.vdb (channels hits, passes) and DIR/map.png: a top view with the
// height of the highest occupied voxel per column (left) and how many voxels
// of the column are occupied (right: canopy and walls are tall, ground is one).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "commands/commands.hpp"
#include "commands/frame_rays.hpp"
#include "umwelt/file.hpp"
#include "commands/options.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/maps/mapper.hpp"
#include "umwelt/maps/vdb_store.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::cli {
namespace {

constexpr const char* kMapUsage =
    "usage: umwelt map RECORDING [--out DIR] [--backend B] [--resolution M] [--size X,Y,Z] [--max-range M]\n"
    "  casts every frame's rays into a scrolling ROI (default 400,240,160 voxels of 0.25 m) that\n"
    "  follows the sensor, keeps what leaves it in an OpenVDB store, and writes DIR/map.vdb and\n"
    "  DIR/map.png (default DIR: the recording's folder)\n";

[[noreturn]] void bad(const std::string& why) { throw Error(ErrorCode::invalid_argument, why + "\n" + kMapUsage); }

struct Column {
  std::int32_t top = std::numeric_limits<std::int32_t>::min();
  std::uint32_t occupied = 0;
};

// The two panels of map.png from the store's hit voxels, encoded as PNG (and a
// line that describes them): drawn before anything is written, so that a run
// that cannot draw its map writes nothing.
struct Picture {
  std::vector<std::uint8_t> png;
  std::string caption;
};
Picture draw_picture(const maps::VdbStore& store, float res) {
  std::map<std::pair<std::int32_t, std::int32_t>, Column> cols;
  std::int32_t lo[2] = {std::numeric_limits<std::int32_t>::max(), std::numeric_limits<std::int32_t>::max()};
  std::int32_t hi[2] = {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::min()};
  std::int32_t zlo = std::numeric_limits<std::int32_t>::max(), zhi = std::numeric_limits<std::int32_t>::min();
  store.for_each_active("hits", [&](const maps::VoxelCoord& v, std::uint32_t hits) {
    if (hits == 0) return;
    Column& c = cols[{v[0], v[1]}];
    c.top = std::max(c.top, v[2]);
    ++c.occupied;
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], v[static_cast<std::size_t>(a)]);
      hi[a] = std::max(hi[a], v[static_cast<std::size_t>(a)]);
    }
    zlo = std::min(zlo, v[2]);
    zhi = std::max(zhi, v[2]);
  });
  if (cols.empty()) throw Error(ErrorCode::invalid_argument, "map: no ray hit anything inside the ROI; nothing to draw");
  const int w = hi[0] - lo[0] + 1, h = hi[1] - lo[1] + 1;
  cv::Mat height(h, w, CV_8UC1, cv::Scalar(0)), spread(h, w, CV_8UC1, cv::Scalar(0)), seen(h, w, CV_8UC1, cv::Scalar(0));
  const double zspan = std::max(1, zhi - zlo);
  for (const auto& [xy, c] : cols) {
    const int x = xy.first - lo[0], y = hi[1] - xy.second;  // north up
    height.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::lround(255.0 * (c.top - zlo) / zspan));
    spread.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::min<std::uint32_t>(255, c.occupied * 16));
    seen.at<std::uint8_t>(y, x) = 255;
  }
  cv::Mat a, b, out;
  cv::applyColorMap(height, a, cv::COLORMAP_TURBO);
  cv::applyColorMap(spread, b, cv::COLORMAP_VIRIDIS);
  a.setTo(cv::Scalar(0, 0, 0), seen == 0);
  b.setTo(cv::Scalar(0, 0, 0), seen == 0);
  cv::hconcat(a, cv::Mat(h, 4, CV_8UC3, cv::Scalar(255, 255, 255)), out);
  cv::hconcat(out, b, out);
  Picture p;
  if (!cv::imencode(".png", out, p.png)) throw Error(ErrorCode::io, "map: cannot encode the picture as PNG");
  char caption[160];
  std::snprintf(caption, sizeof caption,
                "(%d x %d columns of %.2f m; left: top height %.1f..%.1f m, right: occupied voxels per column)", w, h,
                double(res), zlo * double(res), (zhi + 1) * double(res));
  p.caption = caption;
  return p;
}

}  // namespace

int map(const std::vector<std::string>& args) {
  if (!args.empty() && args[0] == "lz") return map_lz({args.begin() + 1, args.end()});
  if (!args.empty() && args[0] == "trail") return map_trail({args.begin() + 1, args.end()});
  std::string dir, out, backend;  // empty: UMWELT_BACKEND, else auto
  float res = 0.25f, max_range = 0.f;
  std::array<std::uint32_t, 3> size{400, 240, 160};
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) bad(a + " needs a value");
      return args[++i];
    };
    if (a == "--out") out = value();
    else if (a == "--backend") backend = value();
    else if (a == "--resolution") res = static_cast<float>(parse_real(a, value(), 0.01, 10));
    else if (a == "--size") {
      const auto s = parse_counts(a, value(), {"X", "Y", "Z"}, 8, 2048);
      for (std::size_t k = 0; k < 3; ++k) size[k] = static_cast<std::uint32_t>(s[k]);
    }
    else if (a == "--max-range") max_range = static_cast<float>(parse_real(a, value(), 0, 1e4));
    else if (a == "--help") { std::fputs(kMapUsage, stdout); return 0; }
    else if (!a.empty() && a[0] == '-') bad("unknown option `" + a + "`");
    else if (dir.empty()) dir = a;
    else bad("one recording only (got `" + dir + "` and `" + a + "`)");
  }
  if (dir.empty()) bad("which recording?");
  if (!io::is_recording(dir)) bad("`" + dir + "` is not a recording (no recording.json; see docs/RECORDINGS.md)");
  if (out.empty()) out = dir;
  check_writable_folder(out);  // before the computation, not after it
  const io::Recording rec = io::read_recording(dir);
  if (rec.frames.empty()) bad("recording `" + dir + "` has no frames");

  ContextOptions opt;
  opt.backend = backend;
  Context ctx(opt);
  maps::MapperOptions mopt;
  mopt.resolution = res;
  mopt.dims = size;
  mopt.rays.max_range = max_range;
  maps::Mapper mapper(ctx, mopt);
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t unread = 0;  // points the reader dropped for a NaN or Inf coordinate
  for (std::size_t f = 0; f < rec.frames.size(); ++f) {
    const io::PointCloud cloud = io::read_frame(rec, f);
    unread += cloud.dropped_nonfinite;
    // Double world coordinates: the mapper takes its world origin off in double.
    const FrameRays rays = frame_rays(cloud, "frame " + std::to_string(f) + " (" + rec.frames[f].file + ")");
    maps::MapperFrame frame;
    frame.points = rays.points;
    frame.origins = rays.origins;
    frame.time = rec.frames[f].t_start;
    // The ROI follows the sensor's pose at the middle of the frame; without poses
    // there, the mapper takes the median of the frame's origins (never one point's).
    if (const auto p = io::position_at(rec.poses, 0.5 * (rec.frames[f].t_start + rec.frames[f].t_end)))
      frame.sensor = maps::WorldPoint{(*p)[0], (*p)[1], (*p)[2]};
    mapper.insert(frame);
  }
  if (!mapper.started()) bad("recording `" + dir + "` has no points");
  mapper.spill();
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string vdb = (std::filesystem::path(out) / "map.vdb").string();
  const maps::VdbStore& store = mapper.store();
  const maps::MapperTotals& sum = mapper.totals();
  const Picture picture = draw_picture(store, res);
  const std::string png = (std::filesystem::path(out) / "map.png").string();
  // Outputs only once the run has succeeded; each all or nothing (umwelt/file.hpp).
  store.write(vdb);
  try {
    write_file(png, std::string_view(reinterpret_cast<const char*>(picture.png.data()), picture.png.size()));
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(vdb, ec);  // no map without its picture: the run failed
    throw;
  }
  std::printf("map: %zu frames, %llu rays, %llu voxel visits on %s (%s); %llu rays dropped, %llu outside the ROI; "
              "%llu points dropped when read (NaN or Inf coordinates)\n",
              rec.frames.size(), static_cast<unsigned long long>(sum.points), static_cast<unsigned long long>(sum.visits),
              std::string(to_string(ctx.backend())).c_str(), ctx.device().name.c_str(),
              static_cast<unsigned long long>(sum.dropped), static_cast<unsigned long long>(sum.missed),
              static_cast<unsigned long long>(unread));
  std::printf("time: %.1f ms per frame casting rays, %.2f s in all (reading, scrolling, spilling to VDB)\n",
              1e3 * sum.cast_seconds / double(rec.frames.size()), total_s);
  std::printf("ROI %ux%ux%u voxels of %.2f m, %.1f MiB on the device; store %zu occupied voxels, %.1f MiB\n", size[0],
              size[1], size[2], double(res), double(mapper.grid().bytes()) / (1 << 20), store.active_voxels("hits"),
              double(store.bytes()) / (1 << 20));
  std::printf("vdb: %s\n", vdb.c_str());
  std::printf("picture: %s %s\n", png.c_str(), picture.caption.c_str());
  return 0;
}

}  // namespace umwelt::cli
