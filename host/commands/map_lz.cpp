// `umwelt map lz RECORDING --model MODEL.onnx`: the real-time landing-zone
// detector (thesis 4.4.2, Figure 4.15) over a recording, scan by scan
// (lz::AreaDetector). Writes DIR/lz_heatmap.png (the area from above: the
// points' columns in gray, each 1 x 1 m patch coloured by its safety
// probability, the best patch outlined) and DIR/lz_patches.csv, and prints the
// best patch and the per-scan timing. A recording with the simulator's truth
// (area.json, obstacles.csv) gives the area and is scored against it. docs/LZ.md.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "commands/commands.hpp"
#include "commands/frame_rays.hpp"
#include "commands/options.hpp"
#include "umwelt/file.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/lz/detector.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/sim/lz.hpp"
#if UMWELT_HAVE_LZ_BASELINES
#include "umwelt/lz_baselines/evaluation.hpp"
#endif
#include "umwelt/umwelt.hpp"

namespace umwelt::cli {
namespace {

constexpr const char* kMapLzUsage =
    "usage: umwelt map lz RECORDING --model MODEL.onnx [--out DIR] [--backend B] [--area X0,Y0,SIZE]\n"
    "                     [--ground Z] [--occupancy density|logodds|hit]\n"
    "  classifies the 1 x 1 m patches of a landing area (default: the recording's area.json, else\n"
    "  -5,-5,10; ground height default 0) after every scan; writes DIR/lz_heatmap.png and\n"
    "  DIR/lz_patches.csv, scored against the recording's obstacles.csv when it has one\n"
    "  (default DIR: the recording's folder)\n";

[[noreturn]] void bad(const std::string& why) { throw Error(ErrorCode::invalid_argument, why + "\n" + kMapLzUsage); }

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The heat map: 40 pixels per metre, north up.
// With the truth, each obstacle's footprint is drawn as a black circle.
std::vector<std::uint8_t> draw_heatmap(const lz::AreaDetector& d, const lz::DetectorOptions& o,
                                       const sim::LzAreaTruth* truth) {
  const int ppm = 40, margin = 20;
  const int side = int(std::lround(o.size * ppm));
  cv::Mat img(side + 2 * margin + 30, side + 2 * margin, CV_8UC3, cv::Scalar(255, 255, 255));
  // The columns' hits (points per column over the window height), as gray.
  const maps::VoxelGrid& g = d.grid();
  const maps::VoxelBox roi = g.roi();
  const maps::DenseBlock hits = g.read("hits", roi);
  const double r = g.geometry().resolution;
  std::vector<std::uint32_t> col(std::size_t{roi.size[0]} * roi.size[1], 0);
  for (std::uint32_t z = 0; z < roi.size[2]; ++z)
    for (std::size_t q = 0; q < col.size(); ++q) col[q] += hits.bits[z * col.size() + q];
  const std::uint32_t top = std::max<std::uint32_t>(1, *std::max_element(col.begin(), col.end()));
  for (int py = 0; py < side; ++py)
    for (int px = 0; px < side; ++px) {
      const double x = o.x0 + (px + 0.5) / ppm, y = o.y0 + o.size - (py + 0.5) / ppm;
      const long vx = long(std::floor(x / r)) - roi.lo[0], vy = long(std::floor(y / r)) - roi.lo[1];
      if (vx < 0 || vy < 0 || vx >= long(roi.size[0]) || vy >= long(roi.size[1])) continue;
      const double v = std::sqrt(double(col[std::size_t(vy) * roi.size[0] + std::size_t(vx)]) / top);
      const auto gray = static_cast<std::uint8_t>(255 - std::lround(200 * v));
      img.at<cv::Vec3b>(margin + py, margin + px) = {gray, gray, gray};
    }
  const int cell = int(std::lround(o.patch * ppm));
  for (std::size_t j = 0; j < d.patches_y(); ++j)
    for (std::size_t i = 0; i < d.patches_x(); ++i) {
      const cv::Rect rc(margin + int(i) * cell, margin + side - int(j + 1) * cell, cell, cell);
      const float p = d.safety(i, j);
      cv::Mat roi_img = img(rc);
      if (std::isnan(p)) {
        cv::line(img, rc.tl(), rc.br(), cv::Scalar(180, 180, 180), 1);
      } else {
        const cv::Scalar colour(40, 255 * p, 255 * (1 - p));  // BGR: red unsafe .. green safe
        cv::Mat tint(roi_img.size(), CV_8UC3, colour);
        cv::addWeighted(roi_img, 0.55, tint, 0.45, 0, roi_img);
        char t[16];
        std::snprintf(t, sizeof t, "%.2f", double(p));
        cv::putText(img, t, rc.tl() + cv::Point(4, cell / 2 + 4), cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(0, 0, 0), 1);
      }
      cv::rectangle(img, rc, cv::Scalar(120, 120, 120), 1);
    }
  if (truth)
    for (const sim::LzAreaObstacle& ob : truth->obstacles) {
      const cv::Point c(margin + int(std::lround((ob.x - o.x0) * ppm)), margin + side - int(std::lround((ob.y - o.y0) * ppm)));
      cv::circle(img, c, std::max(2, int(std::lround(ob.across / 2 * ppm))), cv::Scalar(0, 0, 0), 2);
    }
  const lz::AreaDetector::Best b = d.best();
  std::string caption = "no patch evaluated";
  if (!std::isnan(b.p)) {
    const cv::Rect rc(margin + int(b.i) * cell, margin + side - int(b.j + 1) * cell, cell, cell);
    cv::rectangle(img, rc, cv::Scalar(255, 80, 0), 3);
    char t[96];
    std::snprintf(t, sizeof t, "best patch (%zu, %zu): safe with p = %.3f", b.i, b.j, double(b.p));
    caption = t;
  }
  cv::putText(img, caption, cv::Point(margin, side + 2 * margin + 12), cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(0, 0, 0), 1);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", img, png)) throw Error(ErrorCode::io, "map lz: the heat map could not be encoded");
  return png;
}

}  // namespace

int map_lz(const std::vector<std::string>& args) {
  std::string dir, out, backend, model_path;
  lz::DetectorOptions o;
  bool area_given = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) bad(a + " needs a value");
      return args[++i];
    };
    if (a == "--out") out = value();
    else if (a == "--backend") backend = value();
    else if (a == "--model") model_path = value();
    else if (a == "--area") {
      const std::string v = value();
      double x0 = 0, y0 = 0, size = 0;
      char tail = 0;
      if (std::sscanf(v.c_str(), "%lf,%lf,%lf%c", &x0, &y0, &size, &tail) != 3)
        bad("--area `" + v + "` must be X0,Y0,SIZE (metres)");
      o.x0 = x0, o.y0 = y0, o.size = size, area_given = true;
    }
    else if (a == "--ground") o.ground_z = parse_real(a, value(), -1e4, 1e4);
    else if (a == "--occupancy") o.model = lz::parse_model(value());
    else if (a == "--help") { std::fputs(kMapLzUsage, stdout); return 0; }
    else if (!a.empty() && a[0] == '-') bad("unknown option `" + a + "`");
    else if (dir.empty()) dir = a;
    else bad("one recording only (got `" + dir + "` and `" + a + "`)");
  }
  if (dir.empty()) bad("which recording?");
  if (model_path.empty()) bad("--model MODEL.onnx is required (tools/lz_train.py writes one)");
  if (!io::is_recording(dir)) bad("`" + dir + "` is not a recording (no recording.json; see docs/RECORDINGS.md)");
  namespace fs = std::filesystem;
  // The simulator's truth, when the recording has it: the area, and which patches are safe.
  std::optional<sim::LzAreaTruth> truth;
  if (fs::exists(fs::path(dir) / "area.json")) {
    truth = sim::read_lz_area_truth(dir);
    if (!area_given) o.x0 = truth->x0, o.y0 = truth->y0, o.size = truth->size;
    o.patch = truth->patch;
  }
  if (out.empty()) out = dir;
  check_writable_folder(out);
  const io::Recording rec = io::read_recording(dir);
  if (rec.frames.empty()) bad("recording `" + dir + "` has no frames");

  ContextOptions copt;
  copt.backend = backend;
  Context ctx(copt);
  onnx::Model model = onnx::load_model(model_path);
  lz::AreaDetector det(ctx, std::move(model.graph), o);
  std::vector<double> cast_ms, classify_ms;
  std::size_t rays = 0, dropped = 0, unread = 0, evaluated = 0;
  for (std::size_t f = 0; f < rec.frames.size(); ++f) {
    const io::PointCloud cloud = io::read_frame(rec, f);
    unread += cloud.dropped_nonfinite;
    const FrameRays frame = frame_rays(cloud, "frame " + std::to_string(f) + " (" + rec.frames[f].file + ")");
    const lz::AreaDetector::ScanReport r = det.insert_scan(frame.points, frame.origins);
    rays += r.rays, dropped += r.dropped, evaluated += r.patches_evaluated;
    cast_ms.push_back(r.cast_ms), classify_ms.push_back(r.classify_ms);
  }
  const lz::AreaDetector::ScanReport all = det.evaluate_all();
  const bool scored = truth && truth->x0 == o.x0 && truth->y0 == o.y0 && truth->size == o.size;
  const std::vector<std::uint8_t> png = draw_heatmap(det, o, scored ? &*truth : nullptr);
  std::string csv = scored ? "i,j,x,y,safety,evaluations,truth_safe\n" : "i,j,x,y,safety,evaluations\n";
  std::vector<float> scores, labels;  // evaluated patches, against the truth
  for (std::size_t j = 0; j < det.patches_y(); ++j)
    for (std::size_t i = 0; i < det.patches_x(); ++i) {
      const auto c = det.centre(i, j);
      char row[160];
      std::snprintf(row, sizeof row, "%zu,%zu,%.3f,%.3f,%.6f,%u", i, j, c[0], c[1], double(det.safety(i, j)),
                    det.evaluations(i, j));
      csv += row;
      if (scored) {
        const bool safe = truth->patch_safe(int(i), int(j));
        csv += safe ? ",1" : ",0";
        if (!std::isnan(det.safety(i, j))) scores.push_back(det.safety(i, j)), labels.push_back(safe ? 1.f : 0.f);
      }
      csv += "\n";
    }
  const std::string png_path = (fs::path(out) / "lz_heatmap.png").string(), csv_path = (fs::path(out) / "lz_patches.csv").string();
  write_file(csv_path, csv);
  write_file(png_path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  const lz::AreaDetector::Best b = det.best();
  std::printf("map lz: %zu scans, %zu rays (%zu dropped, %zu points dropped when read), %zu patch evaluations on %s (%s)\n",
              rec.frames.size(), rays, dropped, unread, evaluated, std::string(to_string(ctx.backend())).c_str(),
              ctx.device().name.c_str());
  std::printf("time per scan (median): %.2f ms casting rays, %.2f ms classifying changed patches; "
              "full re-evaluation of %zu patches: %.1f ms\n",
              median(cast_ms), median(classify_ms), all.patches_evaluated, all.classify_ms);
  if (std::isnan(b.p)) std::printf("best patch: none (no ray reached the area)\n");
  else {
    const auto c = det.centre(b.i, b.j);
    std::printf("best patch: (%zu, %zu) at (%.2f, %.2f), safe with p = %.3f\n", b.i, b.j, c[0], c[1], double(b.p));
  }
  if (scored) {
    std::size_t right = 0, unsafe = 0;
    for (std::size_t q = 0; q < scores.size(); ++q) right += (scores[q] >= 0.5f) == (labels[q] > 0.5f), unsafe += labels[q] < 0.5f;
    std::printf("against the truth: %zu evaluated patches (%zu unsafe), %.1f %% right at p = 0.5", scores.size(), unsafe,
                scores.empty() ? 0.0 : 100.0 * double(right) / double(scores.size()));
#if UMWELT_HAVE_LZ_BASELINES
    if (unsafe > 0 && unsafe < scores.size()) std::printf(", AUC %.3f", lz_baselines::auc(scores, labels));
#endif
    std::printf("\n");
  }
  std::printf("heat map: %s\npatches: %s\n", png_path.c_str(), csv_path.c_str());
  return 0;
}

}  // namespace umwelt::cli
