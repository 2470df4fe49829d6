// A mapping frame loop on every backend: upload a 20 000-point aerial scan
// (points + origin, f32; bench/aerial_rays.hpp), cast it into the 400^3 ROI at
// 0.25 m with ops::ray_count (hit/pass counters), download the stats. Two ways
// in the same run, on the same scans:
//   - serial: blocking upload, cast, blocking download, frame after frame;
//   - overlapped: double-buffered scans, frame N+1's upload queued while frame
//     N is cast, stats downloaded with download_async and read one frame later.
// Prints frames/s of both and the ratio overlapped/serial, with the device
// time of one frame's upload and cast (what overlapping can hide: the
// transfers and the host's round trips between frames). A second line per
// backend casts the same scans into a 64^3 ROI around the sensor, where the
// cast is short and the transfers and round trips weigh more.
//
//   build/bench/umwelt_bench_frame_loop
//   UMWELT_BENCH_SMALL=1 build/bench/umwelt_bench_frame_loop   # 4 frames per way
//   UMWELT_BENCH_BACKENDS=cpu,opencl build/bench/umwelt_bench_frame_loop
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "aerial_rays.hpp"
#include "support.hpp"
#include "umwelt/umwelt.hpp"

namespace {
using namespace umwelt;
using Clock = std::chrono::steady_clock;
using umwelt::bench::RaySet;

constexpr std::uint32_t kDim = 400;  // the thesis ROI (section 3.4.2)
constexpr std::uint32_t kSmallDim = 64;
constexpr float kRes = 0.25f;
constexpr int kScans = 4;  // different seeds, cycled

const std::vector<RaySet>& scans() {
  static const std::vector<RaySet> s = [] {
    std::vector<RaySet> v;
    for (int i = 0; i < kScans; ++i) v.push_back(umwelt::bench::aerial_scan(1000 + static_cast<std::uint64_t>(i)));
    return v;
  }();
  return s;
}
const RaySet& scan(std::size_t frame) { return scans()[frame % kScans]; }
const std::vector<float>& origin(std::size_t frame) {
  static const std::vector<std::vector<float>> o = [] {
    std::vector<std::vector<float>> v;
    for (const RaySet& s : scans()) v.emplace_back(s.origin, s.origin + 3);
    return v;
  }();
  return o[frame % kScans];
}

// The sensor (0.1, 0.2, 40) sits inside both.
GridGeometry roi(std::uint32_t dim) {
  GridGeometry g;
  g.roi_min = dim == kDim ? std::array<float, 3>{-50.f, -50.f, -20.f} : std::array<float, 3>{-8.f, -8.f, 32.f};
  g.resolution = kRes;
  g.dims = {dim, dim, dim};
  return g;
}

struct Run {
  double seconds = 0;  // the whole loop, last download included
  std::size_t frames = 0;
  std::uint64_t visits = 0;  // over all frames, from the downloaded stats
  double upload_ms = 0, cast_ms = 0;  // device time of one frame (serial way, last frame)
};
struct Row {
  std::string backend, device;
  std::uint32_t dim = 0;
  Run serial, overlapped;
};
std::map<std::pair<std::uint32_t, std::string>, Row>& rows() {  // by ROI (400 first), then backend
  static std::map<std::pair<std::uint32_t, std::string>, Row> r;
  return r;
}

std::uint64_t visits_of(const std::vector<std::uint32_t>& st) {
  return std::uint64_t{st[ops::kPassVisits]} + st[ops::kHitVisits];
}

void bench_frames(benchmark::State& state, const umwelt::bench::Device* dev, std::uint32_t dim, bool overlapped) {
  Context& ctx = umwelt::bench::context(*dev);
  const GridGeometry g = roi(dim);
  const std::size_t n = scans()[0].size();
  Tensor hits = ctx.tensor(DType::u32, {g.storage_size()}), passes = ctx.tensor(DType::u32, {g.storage_size()});
  ops::fill(ctx, hits, 0u);
  ops::fill(ctx, passes, 0u);
  Tensor points[2], origins[2], stats[2];
  for (int k = 0; k < 2; ++k) {
    points[k] = ctx.tensor(DType::f32, {n, 3});
    origins[k] = ctx.tensor(DType::f32, {1, 3});
    stats[k] = ctx.tensor(DType::u32, {ops::kRayStats});
  }
  ctx.finish();
  Row& row = rows()[{kDim - dim, dev->label}];
  row.backend = dev->label;
  row.device = dev->info.name;
  row.dim = dim;
  Run& r = overlapped ? row.overlapped : row.serial;
  r = Run{};
  std::size_t f = 0;
  const auto t0 = Clock::now();
  if (!overlapped) {
    for (auto _ : state) {
      points[0].upload(scan(f).points);
      origins[0].upload(origin(f));
      ops::fill(ctx, stats[0], 0u);
      Event cast = ops::ray_count(ctx, g, points[0], origins[0], {}, hits, passes, stats[0]);
      r.visits += visits_of(stats[0].download<std::uint32_t>());
      r.cast_ms = double(cast.device_ns()) * 1e-6;
      ++f;
    }
  } else {
    std::vector<std::uint32_t> host_stats[2];
    Event downloads[2];
    points[0].upload_async(scan(0).points);
    origins[0].upload_async(origin(0));
    for (auto _ : state) {
      const std::size_t k = f % 2;
      ops::fill(ctx, stats[k], 0u);
      ops::ray_count(ctx, g, points[k], origins[k], {}, hits, passes, stats[k]);
      downloads[k] = stats[k].download_async(host_stats[k]);
      ctx.flush();  // frame f starts now; the next scan is queued behind it
      points[1 - k].upload_async(scan(f + 1).points);
      origins[1 - k].upload_async(origin(f + 1));
      if (f > 0) {  // frame f-1's stats, while frame f is cast
        downloads[1 - k].wait();
        r.visits += visits_of(host_stats[1 - k]);
      }
      ++f;
    }
    downloads[(f - 1) % 2].wait();
    r.visits += visits_of(host_stats[(f - 1) % 2]);
  }
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.frames = f;
  ctx.finish();  // the overlapped way queued one upload too many
  if (!overlapped) r.upload_ms = double(points[1].upload_async(scan(0).points).device_ns()) * 1e-6;
  state.counters["frames/s"] = double(f) / r.seconds;
}

}  // namespace

int main(int argc, char** argv) {
  const bool small = std::getenv("UMWELT_BENCH_SMALL") != nullptr;
  const auto devices = umwelt::bench::devices(umwelt::bench::threads_from_env(0));
  std::vector<const umwelt::bench::Device*> chosen;
  const char* only = std::getenv("UMWELT_BENCH_BACKENDS");
  for (const auto& d : devices)
    if (!only || std::string(only).find(d.options.backend) != std::string::npos) chosen.push_back(&d);

  for (const auto* d : chosen) {
    // lavapipe is slow (~180 ms per scan): fewer frames keep the run short.
    const int frames = small ? 4 : (d->info.software && d->options.backend == "vulkan" ? 8 : 16);
    for (std::uint32_t dim : {kDim, kSmallDim})
      for (bool overlapped : {false, true})
        benchmark::RegisterBenchmark(
            (d->label + "/roi" + std::to_string(dim) + (overlapped ? "/overlapped" : "/serial")).c_str(), bench_frames,
            d, dim, overlapped)
            ->Iterations(dim == kDim ? frames : 4 * frames)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  const GridGeometry g = roi(kDim);
  const std::size_t n = scans()[0].size();
  std::printf("\n== frame loop: upload a scan of %zu points + origin (f32, %.1f KiB), ray_count into a %u^3 ROI at %.2f m "
              "(hits + passes u32, %.1f MiB; also a %u^3 ROI around the sensor), download the stats (%zu B) ==\n",
              n, double(n * 3 + 3) * 4 / 1024, kDim, double(kRes), 2.0 * double(g.storage_size()) * 4 / (1 << 20),
              kSmallDim, std::size_t{ops::kRayStats} * 4);
  std::printf("machine: %s, %d threads for cpu; %d aerial scans cycled; serial: blocking upload/download per frame; "
              "overlapped: two scan slots, the next upload queued behind the current cast, stats read a frame later\n",
              umwelt::bench::cpu_name().c_str(), umwelt::bench::threads_from_env(0), kScans);
  std::printf("%-10s %-34s %5s %6s %12s %15s %18s %16s %14s %s\n", "backend", "device", "ROI", "frames", "serial fps",
              "overlapped fps", "overlapped/serial", "upload ms (dev)", "cast ms (dev)", "stats");
  for (const auto& [key, row] : rows()) {
    if (row.serial.frames == 0 || row.overlapped.frames == 0) continue;
    const double s = double(row.serial.frames) / row.serial.seconds;
    const double o = double(row.overlapped.frames) / row.overlapped.seconds;
    // Same scans, same number of frames: the voxel visits must agree.
    const bool same = row.serial.frames == row.overlapped.frames && row.serial.visits == row.overlapped.visits;
    std::printf("%-10s %-34.34s %5u %6zu %12.2f %15.2f %18.3f %16.3f %14.2f %s\n", row.backend.c_str(),
                row.device.c_str(), row.dim, row.serial.frames, s, o, o / s, row.serial.upload_ms, row.serial.cast_ms,
                same ? "equal" : "DIFFER");
  }
  std::printf("(fps: frames / wall time of the loop, last download included; device ms: one frame's upload of the "
              "points and its ray_count, from the backend's timers)\n");
  benchmark::Shutdown();
  return 0;
}
