// `umwelt info PATH`: what a point-cloud file holds (points, fields, bounds,
// label histogram, warnings), an image (size, channels; the histogram of a
// label image), a DEM, or a recording folder (frames, time span, points,
// labels). A bad file exits non-zero with the reader's error.
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include "commands/commands.hpp"
#include "umwelt/error.hpp"
#include "umwelt/io/dem.hpp"
#include "umwelt/io/point_cloud.hpp"
#include "umwelt/io/recording.hpp"

namespace umwelt::cli {

namespace {
// A recording folder: its frames, time span, poses, points and label histogram
// (every frame is read, so a frame that disagrees with frames.csv is an error).
int recording_info(const std::string& dir) {
  const io::Recording r = io::read_recording(dir);
  std::printf("%s: recording of scenario `%s` (seed %llu), sensor `%s`\n", dir.c_str(), r.scenario.c_str(),
              static_cast<unsigned long long>(r.seed), r.calibration.sensor.c_str());
  double t0 = 0, t1 = 0;
  std::size_t points = 0;
  std::map<std::uint32_t, std::size_t> h;
  std::map<std::string, std::size_t> tags;
  for (std::size_t i = 0; i < r.frames.size(); ++i) {
    const io::FrameInfo& f = r.frames[i];
    t0 = i == 0 ? f.t_start : std::min(t0, f.t_start);
    t1 = i == 0 ? f.t_end : std::max(t1, f.t_end);
    const io::PointCloud c = io::read_frame(r, i);
    points += c.size();
    for (auto l : c.label) ++h[l];
    if (!f.tag.empty()) ++tags[f.tag.substr(0, f.tag.find(';'))];
  }
  // The time span of whatever the recording holds: frames, else images, else poses.
  auto span = [&](double t) {
    t0 = std::min(t0, t), t1 = std::max(t1, t);
  };
  if (r.frames.empty()) {
    t0 = 1e300, t1 = -1e300;
    for (const auto& im : r.images) span(im.t);
    if (r.images.empty())
      for (const auto& p : r.poses) span(p.t);
    if (t0 > t1) t0 = t1 = 0;
  }
  std::printf("frames: %zu, time: [%.17g, %.17g] (%.6g s), poses: %zu\n", r.frames.size(), t0, t1, t1 - t0,
              r.poses.size());
  std::printf("points: %zu\n", points);
  if (!r.images.empty()) std::printf("images: %zu (with label images)\n", r.images.size());
  if (!h.empty()) {
    std::printf("labels:");
    for (const auto& [l, n] : h) {
      if (l < r.calibration.label_names.size()) std::printf(" %s:%zu", r.calibration.label_names[l].c_str(), n);
      else std::printf(" %u:%zu", l, n);
    }
    std::printf("\n");
  }
  if (!tags.empty()) {
    std::printf("frame tags:");
    for (const auto& [t, n] : tags) std::printf(" %s:%zu", t.c_str(), n);
    std::printf("\n");
  }
  return 0;
}
// A DEM (any raster GDAL reads): size, resolution, bounds, height range.
int dem_info(const std::string& path) {
  const io::Dem d = io::read_dem(path);
  const auto [lo, hi] = std::minmax_element(d.z.begin(), d.z.end());
  std::printf("%s: DEM %d x %d samples, resolution %g m\n", path.c_str(), d.width, d.height, d.resolution);
  std::printf("bounds: x [%.3f, %.3f] y [%.3f, %.3f]\n", d.west, d.west + d.width * d.resolution,
              d.north - d.height * d.resolution, d.north);
  std::printf("heights: [%.3f, %.3f]\n", double(*lo), double(*hi));
  const std::string srs = d.srs.substr(0, d.srs.find(','));
  std::printf("spatial reference: %s\n", srs.empty() ? "(none)" : srs.c_str());
  return 0;
}
// An image OpenCV reads: size, channels, depth; for an 8-bit single-channel
// image (a label image) the histogram of its values.
int image_info(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(ErrorCode::invalid_argument, path + ": no such file");
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw Error(ErrorCode::invalid_argument, path + ": not an image OpenCV can read (or truncated)");
  const int depth = m.depth();
  const char* d = depth == CV_8U ? "8-bit" : depth == CV_16U ? "16-bit" : depth == CV_32F ? "32-bit float" : "other depth";
  std::printf("%s: image %d x %d, %d channel%s, %s\n", path.c_str(), m.cols, m.rows, m.channels(),
              m.channels() == 1 ? "" : "s", d);
  if (m.channels() == 1 && depth == CV_8U) {
    std::size_t hist[256] = {};
    for (int r = 0; r < m.rows; ++r)
      for (int c = 0; c < m.cols; ++c) ++hist[m.at<std::uint8_t>(r, c)];
    std::printf("values (label ids):");
    for (int v = 0; v < 256; ++v)
      if (hist[v]) std::printf(" %d:%zu", v, hist[v]);
    std::printf("\n");
  }
  return 0;
}
}  // namespace

int info(const std::vector<std::string>& args) {
  if (args.size() != 1 || args[0].empty() || args[0][0] == '-') {
    std::fputs("usage: umwelt info FILE.{ply,pcd,las,tif,png,jpg} | RECORDING_DIR\n", stderr);
    return 2;
  }
  if (io::is_recording(args[0])) return recording_info(args[0]);
  std::error_code ec;
  // A device or FIFO has no size and no end (/dev/zero): refused before any read.
  if (const auto st = std::filesystem::status(args[0], ec);
      !ec && !std::filesystem::is_regular_file(st) && !std::filesystem::is_directory(st))
    throw Error(ErrorCode::invalid_argument, args[0] + ": not a regular file (a device, FIFO or socket); umwelt info "
                                                       "reads files and recording folders");
  const std::string ext = std::filesystem::path(args[0]).extension().string();
  if (ext == ".tif" || ext == ".tiff" || ext == ".TIF" || ext == ".dem" || ext == ".img") return dem_info(args[0]);
  if (ext == ".png" || ext == ".PNG" || ext == ".jpg" || ext == ".jpeg" || ext == ".JPG") return image_info(args[0]);
  if (std::filesystem::is_directory(args[0], ec))
    throw Error(ErrorCode::invalid_argument, args[0] + ": a folder, but not a recording (no recording.json)");
  const io::PointCloud c = io::read_point_cloud(args[0]);
  std::printf("%s: %zu points", args[0].c_str(), c.size());
  if (c.dropped_nonfinite) std::printf(" (%zu with NaN/Inf coordinates dropped)", c.dropped_nonfinite);
  std::printf("\nfields: x y z (%s)", c.coord_type == io::CoordType::f32 ? "f32" : "f64");
  const std::pair<const char*, bool> optional[] = {
      {"intensity", !c.intensity.empty()}, {"label", !c.label.empty()}, {"origin", c.has_origin()},
      {"range", !c.range.empty()}, {"return_number", !c.return_number.empty()},
      {"num_returns", !c.num_returns.empty()}, {"timestamp", !c.timestamp.empty()}, {"rgb", !c.rgb.empty()}};
  for (const auto& [name, has] : optional)
    if (has) std::printf(" %s", name);
  std::printf("\n");
  if (c.size()) {
    const std::vector<double>* cols[3] = {&c.x, &c.y, &c.z};
    std::printf("bounds:");
    for (int k = 0; k < 3; ++k) {
      const auto [lo, hi] = std::minmax_element(cols[k]->begin(), cols[k]->end());
      std::printf(" %c [%.6g, %.6g]", "xyz"[k], *lo, *hi);
    }
    std::printf("\n");
  }
  if (!c.timestamp.empty()) {
    const auto [lo, hi] = std::minmax_element(c.timestamp.begin(), c.timestamp.end());
    std::printf("time: [%.17g, %.17g] (%.6g s)\n", *lo, *hi, *hi - *lo);
  }
  if (!c.label.empty()) {
    std::map<std::uint32_t, std::size_t> h;
    for (auto l : c.label) ++h[l];
    std::printf("labels:");
    for (const auto& [l, n] : h) std::printf(" %u:%zu", l, n);
    std::printf("\n");
  }
  for (const auto& w : c.warnings) std::printf("warning: %s\n", w.c_str());
  return 0;
}

}  // namespace umwelt::cli
