// Ray casting into a 400^3 ROI at 0.25 m (thesis section 3.4.2) with aerial
// scans of 20 000 returns (bench/aerial_rays.hpp): umwelt's ray_count on every
// backend, per ray (hit/pass counters) and per scan (OctoMap's insertPointCloud
// rule: marks, then one clamped log-odds update per touched voxel), against two
// peers in the same run on the same rays:
//   - OctoMap's OcTree::insertPointCloud at the same resolution and log-odds,
//   - a plain single-threaded float Amanatides-Woo loop into x-fastest u32
//     counters (the speed of light of one core).
// Prints ms per scan, rays/s, voxel visits/s and the ratios, and the device
// bytes of the grid. The thesis spent about 670 ms of 1314.6 ms per scan on ray
// tracing (Table 3.4).
//
//   build/bench/umwelt_bench_raycast                 # every backend
//   UMWELT_BENCH_BACKENDS=cpu build/bench/umwelt_bench_raycast
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "aerial_rays.hpp"
#include "support.hpp"
#include "umwelt/umwelt.hpp"

#if UMWELT_HAVE_OCTOMAP
#include <octomap/octomap.h>
#endif

namespace {
using Clock = std::chrono::steady_clock;
using umwelt::bench::RaySet;

constexpr std::uint32_t kDim = 400;
constexpr float kRes = 0.25f;
constexpr float kRoiMin[3] = {-50.f, -50.f, -20.f};  // the sensor (40 m up) sits inside
constexpr int kScans = 4;                            // different seeds, cycled

const std::vector<RaySet>& scans() { return umwelt::bench::aerial_scans(kScans); }

struct Result {
  std::vector<double> seconds;
  double visits = 0;  // voxel visits per scan
};
std::map<std::string, Result>& results() {
  static std::map<std::string, Result> r;
  return r;
}

// ---- peer: a plain single-threaded loop ----------------------------------
// Float Amanatides-Woo from the sensor (inside the ROI) until the end voxel or
// the ROI border. No clipping of starts outside the ROI (the sensor never is).
struct PlainGrid {
  std::vector<std::uint32_t> hits, passes;
  PlainGrid() : hits(std::size_t{kDim} * kDim * kDim), passes(hits.size()) {}

  std::uint64_t cast(const float* o, const float* e) {
    float g0[3], d[3], tmax[3], tdelta[3];
    int c[3], end[3], step[3];
    for (int i = 0; i < 3; ++i) {
      g0[i] = (o[i] - kRoiMin[i]) / kRes;
      const float g1 = (e[i] - kRoiMin[i]) / kRes;
      d[i] = g1 - g0[i];
      c[i] = static_cast<int>(std::floor(g0[i]));
      end[i] = static_cast<int>(std::floor(g1));
      step[i] = d[i] > 0 ? 1 : (d[i] < 0 ? -1 : 0);
      tdelta[i] = step[i] ? 1.f / std::fabs(d[i]) : INFINITY;
      tmax[i] = step[i] ? ((step[i] > 0 ? c[i] + 1 : c[i]) - g0[i]) / d[i] : INFINITY;
    }
    std::uint64_t visits = 0;
    for (;;) {
      const std::size_t idx = (std::size_t(c[2]) * kDim + std::size_t(c[1])) * kDim + std::size_t(c[0]);
      const int a = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
      if ((c[0] == end[0] && c[1] == end[1] && c[2] == end[2]) || tmax[a] > 1.f) {
        ++hits[idx];
        return visits + 1;
      }
      ++passes[idx];
      ++visits;
      c[a] += step[a];
      if (c[a] < 0 || c[a] >= int(kDim)) return visits;
      tmax[a] += tdelta[a];
    }
  }
};

void bench_plain(benchmark::State& state) {
  PlainGrid grid;
  int scan = 0;
  Result& r = results()["plain loop (1 thread)"];
  for (auto _ : state) {
    const RaySet& s = scans()[static_cast<std::size_t>(scan++ % kScans)];
    const auto t0 = Clock::now();
    std::uint64_t visits = 0;
    for (std::size_t i = 0; i < s.size(); ++i) visits += grid.cast(s.origin, &s.points[3 * i]);
    r.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    r.visits = double(visits);
    benchmark::DoNotOptimize(grid.hits.data());
  }
}

#if UMWELT_HAVE_OCTOMAP
// ---- peer: OctoMap --------------------------------------------------------
void bench_octomap(benchmark::State& state) {
  Result& r = results()["OctoMap insertPointCloud"];
  int scan = 0;
  for (auto _ : state) {
    octomap::OcTree tree(kRes);
    tree.setProbHit(1.0 / (1.0 + std::exp(-1.38)));
    tree.setProbMiss(1.0 / (1.0 + std::exp(1.38)));
    tree.setClampingThresMin(1.0 / (1.0 + std::exp(4.0)));
    tree.setClampingThresMax(1.0 / (1.0 + std::exp(-4.0)));
    const RaySet& s = scans()[static_cast<std::size_t>(scan++ % kScans)];
    octomap::Pointcloud cloud;
    for (std::size_t i = 0; i < s.size(); ++i) cloud.push_back(s.points[3 * i], s.points[3 * i + 1], s.points[3 * i + 2]);
    const octomap::point3d origin(s.origin[0], s.origin[1], s.origin[2]);
    const auto t0 = Clock::now();
    tree.insertPointCloud(cloud, origin);
    r.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    // OctoMap walks whole rays (no ROI): count its visits for the visits/s column.
    double visits = 0;
    octomap::KeyRay ray;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (tree.computeRayKeys(origin, cloud.getPoint(static_cast<unsigned>(i)), ray)) visits += double(ray.size()) + 1;
    r.visits = visits;
    state.counters["nodes"] = double(tree.size());
  }
}
#endif

// ---- umwelt ---------------------------------------------------------------
umwelt::GridGeometry roi() {
  umwelt::GridGeometry g;
  g.roi_min = {kRoiMin[0], kRoiMin[1], kRoiMin[2]};
  g.resolution = kRes;
  g.dims = {kDim, kDim, kDim};
  return g;
}

void bench_umwelt(benchmark::State& state, const umwelt::bench::Device* dev, bool per_scan) {
  using namespace umwelt;
  Context& ctx = umwelt::bench::context(*dev);
  const GridGeometry g = roi();
  Tensor hits = ctx.tensor(DType::u32, {g.storage_size()}), passes = ctx.tensor(DType::u32, {g.storage_size()});
  Tensor marks, touched, logodds;
  ops::fill(ctx, hits, 0u);
  ops::fill(ctx, passes, 0u);
  if (per_scan) {
    marks = ctx.tensor(DType::u32, {g.storage_size()});
    touched = ctx.tensor(DType::u32, {std::size_t{16} << 20});
    logodds = ctx.tensor(DType::f32, {g.storage_size()});
    ops::fill(ctx, marks, 0u);
    ops::fill(ctx, logodds, 0.f);
  }
  std::vector<Tensor> points, origins;
  for (const RaySet& s : scans()) {
    points.push_back(ctx.tensor(DType::f32, {s.size(), 3}));
    points.back().upload(s.points);
    origins.push_back(ctx.tensor(DType::f32, {1, 3}));
    origins.back().upload(std::vector<float>(s.origin, s.origin + 3));
  }
  Tensor stats = ctx.tensor(DType::u32, {ops::kRayStats});
  ctx.finish();
  Result& r = results()[dev->label + (per_scan ? " per scan (log-odds only)" : " per ray (counters)")];
  std::uint32_t scan = 0;
  for (auto _ : state) {
    const std::size_t k = scan % kScans;
    ops::fill(ctx, stats, 0u);
    ctx.finish();
    const auto t0 = Clock::now();
    if (per_scan) {
      // Like OctoMap: only the per-scan log-odds, no counters.
      ops::ScanMarks m{marks, touched, ++scan};
      ops::ray_count(ctx, g, points[k], origins[k], {}, Tensor(), Tensor(), stats, &m);
      ops::scan_logodds(ctx, g, m, stats, logodds, {});
    } else {
      ++scan;
      ops::ray_count(ctx, g, points[k], origins[k], {}, hits, passes, stats);
    }
    ctx.finish();
    r.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    const auto st = stats.download<std::uint32_t>();
    r.visits = double(st[ops::kPassVisits]) + double(st[ops::kHitVisits]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using umwelt::bench::median;
  const auto devices = umwelt::bench::devices(umwelt::bench::threads_from_env(0));
  std::vector<const umwelt::bench::Device*> chosen;
  const char* only = std::getenv("UMWELT_BENCH_BACKENDS");
  for (const auto& d : devices)
    if (!only || std::string(only).find(d.options.backend) != std::string::npos) chosen.push_back(&d);

  benchmark::RegisterBenchmark("plain_loop", bench_plain)->Iterations(8)->Unit(benchmark::kMillisecond)->UseRealTime();
#if UMWELT_HAVE_OCTOMAP
  benchmark::RegisterBenchmark("octomap", bench_octomap)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif
  for (const auto* d : chosen) {
    // lavapipe is ~100x slower than native: fewer iterations keep the run short.
    const int iters = d->info.software && d->options.backend == "vulkan" ? 2 : 8;
    for (bool per_scan : {false, true})
      benchmark::RegisterBenchmark((d->label + (per_scan ? "/per_scan" : "/per_ray")).c_str(), bench_umwelt, d, per_scan)
          ->Iterations(iters)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  const umwelt::GridGeometry g = roi();
  std::printf("\n== ray casting: %d aerial scans of %zu returns (sensor 40 m up, ranges 10-200 m), ROI %u^3 at %.2f m ==\n",
              kScans, scans()[0].size(), kDim, double(kRes));
  std::printf("machine: %s, %d threads for cpu; medians; thesis Table 3.4: ~670 ms of ray tracing per scan\n",
              umwelt::bench::cpu_name().c_str(), umwelt::bench::threads_from_env(0));
  std::printf("grid: hits + passes u32 = %.1f MiB; with marks + log-odds (per scan) %.1f MiB\n",
              2.0 * double(g.storage_size()) * 4 / (1 << 20), 4.0 * double(g.storage_size()) * 4 / (1 << 20));
  const double plain = median(results()["plain loop (1 thread)"].seconds);
  const double plain_vps = plain > 0 ? results()["plain loop (1 thread)"].visits / plain : 0;
  const double octo = median(results()["OctoMap insertPointCloud"].seconds);
  std::printf("%-36s %5s %10s %12s %14s %12s %12s\n", "", "runs", "ms/scan", "Mrays/s", "Mvisits/s", "x OctoMap",
              "x plain");
  for (const auto& [name, r] : results()) {
    const double t = median(r.seconds);
    if (t <= 0) continue;
    const double vps = r.visits / t;
    std::printf("%-36s %5zu %10.2f %12.3f %14.1f %12.1f %12.2f\n", name.c_str(), r.seconds.size(), t * 1e3,
                double(scans()[0].size()) / t / 1e6,
                vps / 1e6, octo > 0 ? octo / t : 0.0, plain_vps > 0 ? vps / plain_vps : 0.0);
  }
  std::printf("(x OctoMap: OctoMap's time per scan / this one's; x plain: voxel visits/s over the plain loop's."
              " OctoMap walks whole rays; umwelt and the plain loop stop at the ROI border.)\n");
  benchmark::Shutdown();
  return 0;
}
