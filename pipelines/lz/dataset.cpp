// Landing-zone patches as network inputs, and simulated datasets of them (docs/LZ.md).
#include "umwelt/lz/dataset.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <future>
#include <thread>
#include <cstdio>
#include <filesystem>

#include "umwelt/error.hpp"
#include "umwelt/file.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/sim/lz.hpp"
#include "umwelt/sim/random.hpp"

namespace umwelt::lz {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The catalogue model's name ("rock_03"), else the kind's ("none").
std::string obstacle_name(const sim::LzPatchParams& p) {
  if (p.obstacle_model >= 0) return sim::lz_obstacle_models().at(std::size_t(p.obstacle_model)).name;
  return sim::lz_obstacle_kind_name(p.obstacle);
}

GridGeometry window_geometry(const PatchWindow& w) {
  if (w.size == 0 || w.size > 256 || !(w.resolution > 0) || !std::isfinite(w.resolution) || !(w.below_ground >= 0))
    throw Error(ErrorCode::invalid_argument, "lz::PatchWindow: size " + std::to_string(w.size) + " (1..256), resolution " +
                                                 std::to_string(w.resolution) + " m and below_ground " +
                                                 std::to_string(w.below_ground) + " m must be positive");
  GridGeometry g;
  g.resolution = static_cast<float>(w.resolution);
  g.dims = {w.size, w.size, w.size};
  const maps::VoxelBox b = w.box(0, 0, 0);
  for (std::size_t a = 0; a < 3; ++a) g.roi_min[a] = static_cast<float>(b.lo[a] * w.resolution);
  return g;
}

}  // namespace

maps::VoxelBox PatchWindow::box(double x, double y, double ground_z) const {
  const double half = extent() / 2;
  // A hair inside the corner, so that a corner on the lattice is not rounded down a voxel.
  const double eps = resolution * 1e-6;
  maps::VoxelBox b;
  b.lo = maps::world_to_voxel({x - half + eps, y - half + eps, ground_z - below_ground + eps}, resolution);
  b.size = {size, size, size};
  return b;
}

std::string model_name(ops::OccupancyModel model) {
  switch (model) {
    case ops::OccupancyModel::density: return "density";
    case ops::OccupancyModel::binary_logodds: return "logodds";
    case ops::OccupancyModel::hit: return "hit";
  }
  return "?";
}

ops::OccupancyModel parse_model(const std::string& name) {
  if (name == "density") return ops::OccupancyModel::density;
  if (name == "logodds") return ops::OccupancyModel::binary_logodds;
  if (name == "hit") return ops::OccupancyModel::hit;
  throw Error(ErrorCode::invalid_argument, "unknown occupancy model `" + name + "` (density, logodds or hit)");
}

PatchVoxelizer::PatchVoxelizer(Context& ctx, PatchWindow window)
    : ctx_(&ctx), window_(window), grid_(ctx, window_geometry(window), maps::counter_channels(true, true)) {}

maps::VoxelGrid::ScanStats PatchVoxelizer::voxelize(std::span<const double> points, std::span<const double> origins,
                                                    std::span<const std::size_t> scan_ends) {
  if (points.size() % 3 != 0 || origins.size() != points.size())
    throw Error(ErrorCode::invalid_argument, "lz::PatchVoxelizer: " + std::to_string(points.size()) +
                                                 " point and " + std::to_string(origins.size()) +
                                                 " origin coordinates must be equal x, y, z triples");
  const std::size_t rays = points.size() / 3;
  std::size_t begin = 0;
  for (std::size_t e : scan_ends) {
    if (e < begin || e > rays)
      throw Error(ErrorCode::invalid_argument, "lz::PatchVoxelizer: scan end " + std::to_string(e) +
                                                   " is not between the previous end " + std::to_string(begin) +
                                                   " and the ray count " + std::to_string(rays));
    begin = e;
  }
  if (begin != rays)
    throw Error(ErrorCode::invalid_argument, "lz::PatchVoxelizer: the scans end at ray " + std::to_string(begin) +
                                                 " of " + std::to_string(rays));
  grid_.clear();
  maps::VoxelGrid::ScanStats total{};
  begin = 0;
  for (std::size_t e : scan_ends) {
    if (e == begin) continue;
    const auto s = grid_.insert_scan(points.subspan(3 * begin, 3 * (e - begin)), origins.subspan(3 * begin, 3 * (e - begin)));
    for (std::size_t k = 0; k < total.size(); ++k) total[k] += s[k];
    begin = e;
  }
  return total;
}

std::vector<float> PatchVoxelizer::input(ops::OccupancyModel model) const {
  const maps::VoxelBox roi = grid_.roi();
  const bool logodds = model == ops::OccupancyModel::binary_logodds;
  const Tensor grid = grid_.read_tensor(logodds ? "log_odds" : "hits", roi);
  const Tensor passes = model == ops::OccupancyModel::density ? grid_.read_tensor("passes", roi) : Tensor{};
  const Tensor out = ctx_->tensor(DType::f32, grid.shape());
  ops::occupancy_input(*ctx_, model, grid, passes, out);
  return out.download<float>();
}

DatasetSummary write_dataset(Context& ctx, const DatasetOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.patches == 0) throw Error(ErrorCode::invalid_argument, "lz dataset: --patches must be at least 1");
  if (o.models.empty()) throw Error(ErrorCode::invalid_argument, "lz dataset: no occupancy model asked for");
  const sim::LzSplit split = o.split == "train"        ? sim::LzSplit::train
                             : o.split == "validation" ? sim::LzSplit::validation
                             : o.split == "all"        ? sim::LzSplit::all
                                                       : throw Error(ErrorCode::invalid_argument,
                                                                     "lz dataset: split `" + o.split +
                                                                         "` is not all, train or validation");
  check_writable_folder(o.out);
  namespace fs = std::filesystem;
  const fs::path dir(o.out);
  const std::size_t s = o.window.size;
  std::vector<std::unique_ptr<io::NpyWriter>> inputs;
  for (ops::OccupancyModel m : o.models)
    inputs.push_back(std::make_unique<io::NpyWriter>((dir / ("input_" + model_name(m) + ".npy")).string(),
                                                     Shape{o.patches, 1, s, s, s}));
  PatchVoxelizer vox(ctx, o.window);
  // Every obstacle inside the window at any yaw and shift: its centre within a square
  // whose corners stay half the largest footprint (0.5 m) plus the shift inside the window.
  sim::LzConfig cfg;
  cfg.obstacle_reach = std::max(0.05, (o.window.extent() / 2 - 0.25 - o.shift_xy * std::sqrt(2.0)) / std::sqrt(2.0));
  const double half = o.window.extent() / 2, extent = o.window.extent();
  std::vector<float> labels, points;  // points: [M, 5] rows
  std::string csv = "index,seed,safe,obstacle,model,yaw_deg,points,tag\n";
  DatasetSummary sum;
  // The simulator is pure host work and each patch depends only on its seed: patches are
  // simulated ahead on every core, then cast into the grid one after the other, in order.
  const std::size_t ahead = std::max(2u, std::thread::hardware_concurrency());
  std::deque<std::future<sim::LzPatch>> queue;
  std::size_t queued = 0;
  const auto refill = [&] {
    for (; queued < o.patches && queue.size() < ahead; ++queued)
      queue.push_back(std::async(std::launch::async, [&cfg, &o, split, k = queued] {
        return sim::simulate_lz_patch(cfg, sim::lz_sweep(k, o.seed, split), sim::mix_seed(o.seed, k));
      }));
  };
  for (std::size_t i = 0; i < o.patches; ++i) {
    const std::uint64_t seed = sim::mix_seed(o.seed, i);
    refill();
    const sim::LzPatch p = queue.front().get();
    queue.pop_front();
    const sim::LzPatchParams& params = p.params;
    // The point-level augmentation of thesis 4.3.1: a random yaw about the patch's
    // centre, and a shift of the window.
    sim::Rng rng(sim::mix_seed(seed, 0x1a));
    const double yaw = rng.uniform(0, 2 * kPi), c = std::cos(yaw), sn = std::sin(yaw);
    const double dx = rng.uniform(-o.shift_xy, o.shift_xy), dy = rng.uniform(-o.shift_xy, o.shift_xy);
    const double dz = rng.uniform(-o.shift_z, o.shift_z);
    const io::PointCloud& pc = p.cloud;
    const std::size_t n = pc.size();
    std::vector<double> xyz(3 * n), org(3 * n);
    for (std::size_t k = 0; k < n; ++k) {
      const double x = pc.x[k], y = pc.y[k], ox = pc.origin_x[k], oy = pc.origin_y[k];
      xyz[3 * k] = c * x - sn * y - dx, xyz[3 * k + 1] = sn * x + c * y - dy, xyz[3 * k + 2] = pc.z[k] - dz;
      org[3 * k] = c * ox - sn * oy - dx, org[3 * k + 1] = sn * ox + c * oy - dy, org[3 * k + 2] = pc.origin_z[k] - dz;
    }
    // One scan per scan line: the line's points lie between its pose's time and the next.
    std::vector<std::size_t> ends;
    std::size_t k = 0;
    for (std::size_t line = 1; line <= p.poses.size(); ++line) {
      const double t_end = line < p.poses.size() ? p.poses[line].t : INFINITY;
      while (k < n && pc.timestamp[k] < t_end) ++k;
      ends.push_back(k);
    }
    ends.back() = n;
    vox.voxelize(xyz, org, ends);
    for (std::size_t m = 0; m < o.models.size(); ++m) {
      const std::vector<float> in = vox.input(o.models[m]);
      inputs[m]->append(in);
    }
    std::size_t inside = 0;
    for (std::size_t q = 0; q < n; ++q) {
      const double x = xyz[3 * q] + half, y = xyz[3 * q + 1] + half, z = xyz[3 * q + 2] + o.window.below_ground;
      if (x < 0 || y < 0 || z < 0 || x >= extent || y >= extent || z >= extent) continue;
      points.insert(points.end(), {float(i), float(x), float(y), float(z), pc.range.empty() ? 0.f : pc.range[q]});
      ++inside;
    }
    labels.push_back(p.safe ? 1.f : 0.f);
    sum.safe += p.safe;
    sum.points += inside;
    char row[512];
    std::snprintf(row, sizeof row, "%zu,%llu,%d,%s,%d,%.3f,%zu,%s\n", i, static_cast<unsigned long long>(seed),
                  p.safe ? 1 : 0, obstacle_name(params).c_str(), params.obstacle_model, yaw * 180 / kPi, inside,
                  p.tag().c_str());
    csv += row;
    if (o.progress) o.progress(i + 1);
  }
  for (auto& w : inputs) w->finish();
  io::write_npy((dir / "labels.npy").string(), {o.patches}, labels);
  io::write_npy((dir / "points.npy").string(), {points.size() / 5, 5}, points);
  write_file((dir / "patches.csv").string(), csv);
  std::string models;
  for (ops::OccupancyModel m : o.models) models += (models.empty() ? "\"" : ", \"") + model_name(m) + "\"";
  char manifest[1024];
  std::snprintf(manifest, sizeof manifest,
                "{\"format\": \"umwelt-lz-dataset\", \"version\": 1, \"size\": %u, \"resolution\": %.17g, "
                "\"below_ground\": %.17g, \"seed\": %llu, \"split\": \"%s\", \"patches\": %zu, \"safe\": %zu, "
                "\"models\": [%s]}\n",
                o.window.size, o.window.resolution, o.window.below_ground, static_cast<unsigned long long>(o.seed),
                o.split.c_str(), o.patches, sum.safe, models.c_str());
  write_file((dir / "manifest.json").string(), manifest);
  sum.patches = o.patches;
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace umwelt::lz
