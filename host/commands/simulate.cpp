// `umwelt simulate aerial|lz`: writes a simulated recording (docs/RECORDINGS.md)
// and a PNG picture of it coloured by label (DIR/picture.png).
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "commands/commands.hpp"
#include "commands/options.hpp"
#include "umwelt/error.hpp"
#include "umwelt/file.hpp"
#include "umwelt/io/dem.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/sim/aerial.hpp"
#include "umwelt/sim/config.hpp"
#include "umwelt/sim/lz.hpp"
#include "umwelt/sim/picture.hpp"
#include "umwelt/sim/scout.hpp"
#include "umwelt/sim/trail.hpp"

namespace umwelt::cli {
namespace {

constexpr const char* kSimUsage =
    "usage: umwelt simulate aerial|lz|trail|scout [--seed N] [--config FILE.json] [--out DIR]\n"
    "                       [--scans N | --patches N | --frames N]\n"
    "  aerial: --scans N one-second scans of the helicopter lidar (default 10)\n"
    "  lz:     --patches N landing-zone patches sweeping Table 4.1 (default 8)\n"
    "          --area [--scans N] [--split train|validation|all]: a 10 x 10 m landing area scanned\n"
    "          from an approaching helicopter (default 60 scans, validation obstacles), with\n"
    "          DIR/obstacles.csv and DIR/area.json (the truth)\n"
    "  trail:  --frames N lidar revolutions with a camera image each (default 10)\n"
    "  scout:  --frames N camera images from the MAV, GPS-INS poses, DIR/dem.tif (default 10)\n"
    "  writes the recording into DIR (default sim-<scenario>) and DIR/picture.png\n";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int simulate(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help") {
    std::fputs(kSimUsage, args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  const std::string scenario = args[0];
  if (scenario != "aerial" && scenario != "lz" && scenario != "trail" && scenario != "scout") {
    std::fprintf(stderr, "umwelt simulate: unknown scenario `%s` (aerial, lz, trail or scout)\n%s",
                 scenario.c_str(), kSimUsage);
    return 2;
  }
  std::uint64_t seed = 1, count = 0;
  std::string config, out = "sim-" + scenario;
  bool have_count = false, area = false, have_split = false;
  std::string count_option;
  sim::LzSplit split = sim::LzSplit::validation;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--area" && scenario == "lz") {  // a flag: no value
      area = true;
      continue;
    }
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "umwelt simulate: `%s` needs a value (or is unknown)\n%s", a.c_str(), kSimUsage);
      return 2;
    }
    const std::string& v = args[++i];
    if (a == "--seed") seed = parse_count(a, v, 0, ~0ull);
    else if (a == "--config") config = v;
    else if (a == "--out") out = v;
    else if (a == "--split" && scenario == "lz") {
      have_split = true;
      if (v == "train") split = sim::LzSplit::train;
      else if (v == "validation") split = sim::LzSplit::validation;
      else if (v == "all") split = sim::LzSplit::all;
      else {
        std::fprintf(stderr, "umwelt simulate: `--split %s`: not train, validation or all\n%s", v.c_str(), kSimUsage);
        return 2;
      }
    } else if ((a == "--scans" && (scenario == "aerial" || scenario == "lz")) || (a == "--patches" && scenario == "lz") ||
             (a == "--frames" && (scenario == "trail" || scenario == "scout"))) {
      count = parse_count(a, v, 1, 100000);
      have_count = true;
      count_option = a;
    } else {
      std::fprintf(stderr, "umwelt simulate: unknown option `%s` for %s\n%s", a.c_str(), scenario.c_str(), kSimUsage);
      return 2;
    }
  }
  if (scenario == "lz" && have_count && (count_option == "--scans") != area) {
    std::fprintf(stderr, "umwelt simulate: lz takes --patches N, or --scans N with --area\n%s", kSimUsage);
    return 2;
  }
  if (have_split && !area) {
    std::fprintf(stderr, "umwelt simulate: --split goes with --area (lz dataset takes its own)\n%s", kSimUsage);
    return 2;
  }
  check_writable_folder(out);  // before the computation, not after it
  const auto t0 = std::chrono::steady_clock::now();
  const std::string picture = (std::filesystem::path(out) / "picture.png").string();
  std::size_t points = 0;
  if (scenario == "aerial") {
    const sim::AerialConfig cfg = sim::load_aerial_config(config);
    const int scans = have_count ? int(count) : 10;
    sim::AerialSim s(cfg, seed, scans);
    io::RecordingWriter w(out, "aerial", seed, sim::aerial_calibration(cfg));
    // The picture and the voxel statistics take the first kPictureScans scans (bounded memory).
    constexpr int kPictureScans = 50;
    std::vector<io::PointCloud> clouds;
    for (int k = 0; k < scans; ++k) {
      std::vector<io::Pose> poses;
      io::PointCloud c = s.scan(k, &poses);
      points += c.size();
      w.add_frame(c);
      w.add_poses(poses);
      if (k < kPictureScans) clouds.push_back(std::move(c));
    }
    w.finish();
    sim::write_top_down_png(picture, clouds);
    const auto f = sim::voxel_label_fractions(clouds);
    std::printf("aerial: %d scans, %zu points, %zu primitives, %.2f s\nvoxels (0.25 m) by label%s:", scans, points,
                s.scene().primitive_count(), seconds_since(t0), scans > kPictureScans ? " (first 50 scans)" : "");
    for (std::size_t l = 0; l < f.size(); ++l) std::printf(" %s %.2f%%", sim::kLabelNames[l], 100 * f[l]);
    std::printf("\n");
  } else if (scenario == "trail") {
    const sim::TrailConfig cfg = sim::load_trail_config(config);
    const int frames = have_count ? int(count) : 10;
    sim::TrailSim s(cfg, seed, frames);
    io::RecordingWriter w(out, "trail", seed, sim::trail_calibration(cfg));
    std::filesystem::create_directories(std::filesystem::path(out) / "images");
    const std::vector<std::array<std::uint8_t, 3>> palette(sim::kTrailLabelColours.begin(), sim::kTrailLabelColours.end());
    for (int k = 0; k < frames; ++k) {
      const sim::TrailFrame f = s.frame(k);
      points += f.cloud.size();
      w.add_frame(f.cloud);
      w.add_poses({f.pose});
      char name[64], label_name[64];
      std::snprintf(name, sizeof name, "images/%06d.png", k);
      std::snprintf(label_name, sizeof label_name, "images/%06d_labels.png", k);
      sim::write_png((std::filesystem::path(out) / name).string(), f.rgb, cfg.image_width, cfg.image_height, 3);
      sim::write_png((std::filesystem::path(out) / label_name).string(), f.labels, cfg.image_width, cfg.image_height, 1);
      w.add_image({f.pose.t, name, label_name});
      if (k == 0) sim::write_image_and_labels_png(picture, f.rgb, f.labels, cfg.image_width, cfg.image_height, palette);
    }
    w.finish();
    std::printf("trail: %d frames, %zu lidar points, %d images of %dx%d, %zu primitives, %.2f s\n", frames, points,
                frames, cfg.image_width, cfg.image_height, s.scene().primitive_count(), seconds_since(t0));
  } else if (scenario == "scout") {
    const sim::ScoutConfig cfg = sim::load_scout_config(config);
    const int frames = have_count ? int(count) : 10;
    sim::ScoutSim s(cfg, seed);
    io::RecordingWriter w(out, "scout", seed, sim::scout_calibration(cfg));
    const std::filesystem::path dir(out);
    std::filesystem::create_directories(dir / "images");
    const std::vector<std::array<std::uint8_t, 3>> palette(sim::kScoutLabelColours.begin(), sim::kScoutLabelColours.end());
    std::vector<io::Pose> truth;
    for (int k = 0; k < frames; ++k) {
      const sim::ScoutFrame f = s.frame(k);
      truth.push_back(f.truth);
      char name[64], label_name[64];
      std::snprintf(name, sizeof name, "images/%06d.png", k);
      std::snprintf(label_name, sizeof label_name, "images/%06d_labels.png", k);
      sim::write_png((dir / name).string(), f.bgr, cfg.image_width, cfg.image_height, 3);
      sim::write_png((dir / label_name).string(), f.labels, cfg.image_width, cfg.image_height, 1);
      w.add_image({f.truth.t, name, label_name});
      if (k == 0) sim::write_image_and_labels_png(picture, f.bgr, f.labels, cfg.image_width, cfg.image_height, palette);
    }
    w.add_poses(s.measured_poses(frames));  // what the GPS-INS reports
    io::write_tum((dir / "ground_truth.tum").string(), truth);
    io::write_geotiff((dir / "dem.tif").string(), s.dem());
    w.finish();
    std::printf("scout: %d images of %dx%d, %zu primitives, DEM %s (height error sigma %g m), %.2f s\n", frames,
                cfg.image_width, cfg.image_height, s.scene().primitive_count(), (dir / "dem.tif").c_str(),
                cfg.dem_error_sigma, seconds_since(t0));
  } else if (area) {
    sim::LzAreaConfig cfg = sim::load_lz_area_config(config);
    if (have_count) cfg.scans = int(count);
    const sim::LzArea a = sim::simulate_lz_area(cfg, seed, split);
    io::RecordingWriter w(out, "lz_area", seed, sim::lz_area_calibration(cfg));
    for (const io::PointCloud& c : a.scans) {
      points += c.size();
      w.add_frame(c, "scan");
    }
    w.add_poses(a.poses);
    w.finish();
    sim::write_lz_area_truth(out, a.truth());
    sim::write_lz_area_png(picture, a);
    const sim::LzAreaTruth truth = a.truth();
    int unsafe = 0;
    for (int i = 0; i < truth.patches(); ++i)
      for (int j = 0; j < truth.patches(); ++j) unsafe += !truth.patch_safe(i, j);
    std::printf("lz area: %g x %g m, %d scans, %zu points (%.0f per m^2), %zu obstacles (%s), %d of %d patches unsafe, "
                "%.2f s\ntruth: %s/obstacles.csv, %s/area.json\n",
                a.size, a.size, cfg.scans, points, double(points) / (a.size * a.size), a.obstacles.size(),
                sim::lz_split_name(split), unsafe, truth.patches() * truth.patches(), seconds_since(t0), out.c_str(),
                out.c_str());
  } else {
    const sim::LzConfig cfg = sim::load_lz_config(config);
    const std::size_t n = have_count ? count : 8;
    io::RecordingWriter w(out, "lz", seed, sim::lz_calibration(cfg));
    std::vector<io::PointCloud> mosaic;
    std::vector<bool> safe;
    double t = 0;
    std::size_t unsafe = 0;
    for (std::size_t i = 0; i < n; ++i) {
      sim::LzPatch p = sim::simulate_lz_patch(cfg, sim::lz_sweep(i, seed), sim::mix_seed(seed, i), t);
      t = (p.cloud.timestamp.empty() ? t : p.cloud.timestamp.back()) + 1;
      points += p.cloud.size();
      unsafe += !p.safe;
      w.add_frame(p.cloud, p.tag());
      w.add_poses(p.poses);
      if (mosaic.size() < 32) {
        safe.push_back(p.safe);
        mosaic.push_back(std::move(p.cloud));
      }
    }
    w.finish();
    sim::write_lz_mosaic_png(picture, mosaic, safe, cfg.patch_size);
    std::printf("lz: %zu patches (%zu unsafe), %zu points, %.2f s\n", n, unsafe, points, seconds_since(t0));
  }
  std::printf("recording: %s\npicture: %s\n", out.c_str(), picture.c_str());
  return 0;
}

}  // namespace umwelt::cli
