// A mapping frame loop on every backend: upload a 20 000-point aerial scan
// (points + origin, f32; bench/aerial_rays.hpp), cast it into the 400^3 ROI at
// 0.25 m with ops::ray_count (hit/pass counters), download the stats. Two ways
// in the same run, on the same scans:
//   - serial: blocking upload, cast, blocking download, frame after frame;
//   - overlapped: double-buffered scans, frame N+1's upload queued while frame
//     N is cast, stats downloaded with download_async and read one frame later.
// Both ways run in every round, in alternating order. Prints frames/s of
// both and the ratio overlapped/serial (median and range), with the device
// time of one frame's upload and cast (what overlapping can hide: the
// transfers and the host's round trips between frames). A second line per
// backend casts the same scans into a 64^3 ROI around the sensor, where the
// cast is short and the transfers and round trips weigh more.
//
//   build/bench/umwelt_bench_frame_loop
//   UMWELT_BENCH_SMALL=1 build/bench/umwelt_bench_frame_loop   # 2 rounds of 2 (400^3) / 8 (64^3) frames
//   UMWELT_BENCH_BACKENDS=cpu,opencl build/bench/umwelt_bench_frame_loop
#include <benchmark/benchmark.h>

#include <algorithm>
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

const std::vector<RaySet>& scans() { return umwelt::bench::aerial_scans(kScans); }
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

// One backend and ROI: loops of `frames` frames, both ways per round (the
// order alternating from round to round, so a drifting machine load hits both).
struct Row {
  std::string backend, device;
  std::uint32_t dim = 0;
  std::size_t frames = 0;
  std::vector<double> serial_fps, overlapped_fps, ratio;  // per round
  std::uint64_t serial_visits = 0, overlapped_visits = 0;  // from the downloaded stats
  double upload_ms = 0, cast_ms = 0;                        // device time of one frame's upload and cast
};
std::map<std::pair<std::uint32_t, std::string>, Row>& rows() {  // by ROI (400 first), then backend
  static std::map<std::pair<std::uint32_t, std::string>, Row> r;
  return r;
}

std::uint64_t visits_of(const std::vector<std::uint32_t>& st) {
  return std::uint64_t{st[ops::kPassVisits]} + st[ops::kHitVisits];
}

struct Frames {
  GridGeometry g;
  Tensor hits, passes, points[2], origins[2], stats[2];  // two scan slots (the serial way uses one)
};

// Blocking upload, cast, blocking download, frame after frame. Returns seconds.
double serial_loop(Context& ctx, Frames& fr, std::size_t frames, Row& row) {
  const auto t0 = Clock::now();
  for (std::size_t f = 0; f < frames; ++f) {
    fr.points[0].upload(scan(f).points);
    fr.origins[0].upload(origin(f));
    ops::fill(ctx, fr.stats[0], 0u);
    ops::ray_count(ctx, fr.g, fr.points[0], fr.origins[0], {}, fr.hits, fr.passes, fr.stats[0]);
    row.serial_visits += visits_of(fr.stats[0].download<std::uint32_t>());
  }
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Frame f+1's scan is uploaded into the other slot while frame f is cast; the
// stats come back with download_async and are read one frame later.
double overlapped_loop(Context& ctx, Frames& fr, std::size_t frames, Row& row) {
  std::vector<std::uint32_t> host_stats[2];
  Event downloads[2];
  const auto t0 = Clock::now();
  fr.points[0].upload_async(scan(0).points);
  fr.origins[0].upload_async(origin(0));
  for (std::size_t f = 0; f < frames; ++f) {
    const std::size_t k = f % 2;
    ops::fill(ctx, fr.stats[k], 0u);
    ops::ray_count(ctx, fr.g, fr.points[k], fr.origins[k], {}, fr.hits, fr.passes, fr.stats[k]);
    downloads[k] = fr.stats[k].download_async(host_stats[k]);
    ctx.flush();  // frame f starts now; the next scan is queued behind it
    if (f + 1 < frames) {
      fr.points[1 - k].upload_async(scan(f + 1).points);
      fr.origins[1 - k].upload_async(origin(f + 1));
    }
    if (f > 0) {  // frame f-1's stats, while frame f is cast
      downloads[1 - k].wait();
      row.overlapped_visits += visits_of(host_stats[1 - k]);
    }
  }
  downloads[(frames - 1) % 2].wait();
  row.overlapped_visits += visits_of(host_stats[(frames - 1) % 2]);
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void bench_rounds(benchmark::State& state, const umwelt::bench::Device* dev, std::uint32_t dim, std::size_t frames) {
  Context& ctx = umwelt::bench::context(*dev);
  const std::size_t n = scans()[0].size();
  Frames fr;
  fr.g = roi(dim);
  fr.hits = ctx.tensor(DType::u32, {fr.g.storage_size()});
  fr.passes = ctx.tensor(DType::u32, {fr.g.storage_size()});
  ops::fill(ctx, fr.hits, 0u);
  ops::fill(ctx, fr.passes, 0u);
  for (int k = 0; k < 2; ++k) {
    fr.points[k] = ctx.tensor(DType::f32, {n, 3});
    fr.origins[k] = ctx.tensor(DType::f32, {1, 3});
    fr.stats[k] = ctx.tensor(DType::u32, {ops::kRayStats});
  }
  ctx.finish();
  Row& row = rows()[{kDim - dim, dev->label}];
  row = Row{};
  row.backend = dev->label;
  row.device = dev->info.name;
  row.dim = dim;
  row.frames = frames;
  std::size_t round = 0;
  for (auto _ : state) {
    double serial = 0, overlapped = 0;
    if (round++ % 2 == 0) {
      serial = serial_loop(ctx, fr, frames, row);
      overlapped = overlapped_loop(ctx, fr, frames, row);
    } else {
      overlapped = overlapped_loop(ctx, fr, frames, row);
      serial = serial_loop(ctx, fr, frames, row);
    }
    row.serial_fps.push_back(double(frames) / serial);
    row.overlapped_fps.push_back(double(frames) / overlapped);
    row.ratio.push_back(serial / overlapped);
  }
  // One frame's device times, measured apart from the loops.
  row.upload_ms = double(fr.points[0].upload_async(scan(0).points).device_ns()) * 1e-6;
  ops::fill(ctx, fr.stats[0], 0u);
  row.cast_ms = double(ops::ray_count(ctx, fr.g, fr.points[0], fr.origins[0], {}, fr.hits, fr.passes, fr.stats[0])
                           .device_ns()) *
                1e-6;
  state.counters["serial fps"] = umwelt::bench::median(row.serial_fps);
  state.counters["overlapped fps"] = umwelt::bench::median(row.overlapped_fps);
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
    // lavapipe is slow (~180 ms per 400^3 scan): fewer rounds keep the run short.
    const bool slow = d->info.software && d->options.backend == "vulkan";
    const int rounds = small ? 2 : (slow ? 3 : 5);
    for (std::uint32_t dim : {kDim, kSmallDim})
      benchmark::RegisterBenchmark((d->label + "/roi" + std::to_string(dim)).c_str(), bench_rounds, d, dim,
                                   std::size_t(dim == kDim ? (small ? 2 : 4) : (small ? 8 : 16)))
          ->Iterations(rounds)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  using umwelt::bench::median;
  const GridGeometry g = roi(kDim);
  const std::size_t n = scans()[0].size();
  std::printf("\n== frame loop: upload a scan of %zu points + origin (f32, %.1f KiB), ray_count into a %u^3 ROI at %.2f m "
              "(hits + passes u32, %.1f MiB; also a %u^3 ROI around the sensor), download the stats (%zu B) ==\n",
              n, double(n * 3 + 3) * 4 / 1024, kDim, double(kRes), 2.0 * double(g.storage_size()) * 4 / (1 << 20),
              kSmallDim, std::size_t{ops::kRayStats} * 4);
  std::printf("machine: %s, %d threads for cpu; %d aerial scans cycled; serial: blocking upload/download per frame; "
              "overlapped: two scan slots, the next upload queued behind the current cast, stats read a frame later; "
              "both ways in every round, medians over rounds\n",
              umwelt::bench::cpu_name().c_str(), umwelt::bench::threads_from_env(0), kScans);
  std::printf("%-10s %-34s %5s %13s %11s %15s %18s %15s %16s %14s %s\n", "backend", "device", "ROI", "rounds x frames",
              "serial fps", "overlapped fps", "overlapped/serial", "(min..max)", "upload ms (dev)", "cast ms (dev)",
              "stats");
  for (const auto& [key, row] : rows()) {
    if (row.ratio.empty()) continue;
    // Same scans, same number of frames: the voxel visits of both ways must agree.
    const bool same = row.serial_visits == row.overlapped_visits;
    const auto [lo, hi] = std::minmax_element(row.ratio.begin(), row.ratio.end());
    std::printf("%-10s %-34.34s %5u %8zu x %3zu %11.2f %15.2f %18.3f %7.3f..%-7.3f %16.3f %14.2f %s\n",
                row.backend.c_str(), row.device.c_str(), row.dim, row.ratio.size(), row.frames,
                median(row.serial_fps), median(row.overlapped_fps), median(row.ratio), *lo, *hi, row.upload_ms,
                row.cast_ms, same ? "equal" : "DIFFER");
  }
  std::printf("(fps: frames / wall time of one loop, last download included; overlapped/serial: the median of the "
              "rounds' ratios; device ms: one frame's upload of the points and its ray_count, from the backend's "
              "timers)\n");
  benchmark::Shutdown();
  return 0;
}
