// Label projection (thesis section 5.3, issue 14): a 640 x 480 image of K = 8
// class log-probabilities projected onto the 400 x 400 elevation map of
// 0.25 m cells (a gentle slope, every cell known) from the trail simulator's
// camera (1.5 m up, pitched 8 degrees down, hfov 70 degrees, rays walked to
// 40 m depth): umwelt's label_project + label_merge on every backend, against
// a peer in the same run:
//   - a plain single-threaded loop in double: per pixel a simple 2-D DDA from
//     the camera cell, stopping at the first cell whose max_z lies above the
//     ray, adding the K log-probabilities to a float map.
// Every pixel, and the documented sub-grid of every 4th pixel per row and
// column (LabelProjectionOptions::stride = 4, 160 x 120 rays).
// Prints ms per image, Mpixels/s and the ratio (plain loop time / ours, at the
// same stride). Issue 14's goal: <= 2 ms per image on cpu and >= 2x the plain loop.
//
//   build/bench/umwelt_bench_label_projection                 # every backend
//   UMWELT_BENCH_BACKENDS=cpu build/bench/umwelt_bench_label_projection
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "support.hpp"
#include "umwelt/umwelt.hpp"

namespace {
using Clock = std::chrono::steady_clock;

constexpr std::uint32_t kDim = 400, kW = 640, kH = 480, kK = 8;
constexpr float kRes = 0.25f;
constexpr float kRoi[3] = {-50.f, -50.f, -5.f};  // the camera sits near the centre
constexpr double kPi = 3.14159265358979323846;
constexpr double kHfovDeg = 70, kPitchDeg = 8, kCamHeight = 1.5;
constexpr float kMaxDepth = 40.f;
constexpr std::uint32_t kStrides[] = {1, 4};  // every pixel; the 160 x 120 sub-grid

// Ground height at world (x, y): a gentle slope with long bumps.
double ground(double x, double y) { return 0.03 * x - 0.02 * y + 0.2 * std::sin(x / 7) * std::cos(y / 9); }

struct Scene {
  std::vector<float> max_z_xy;       // x-fastest [y][x], for the plain loop
  std::vector<float> max_z_storage;  // GridGeometry storage order, for umwelt
  std::vector<float> logp;           // [K, H, W]
  umwelt::ops::PinholeCamera cam;
};

umwelt::GridGeometry grid() {
  umwelt::GridGeometry g;
  g.roi_min = {kRoi[0], kRoi[1], kRoi[2]};
  g.resolution = kRes;
  g.dims = {kDim, kDim, 1};
  return g;
}

const Scene& scene() {
  static const Scene built = [] {
    Scene s;
    const umwelt::GridGeometry g = grid();
    s.max_z_xy.resize(std::size_t{kDim} * kDim);
    s.max_z_storage.resize(g.storage_size());
    for (std::uint32_t y = 0; y < kDim; ++y)
      for (std::uint32_t x = 0; x < kDim; ++x) {
        const float z = float(ground(kRoi[0] + (x + 0.5) * kRes, kRoi[1] + (y + 0.5) * kRes));
        s.max_z_xy[std::size_t{y} * kDim + x] = z;
        s.max_z_storage[g.index(x, y, 0)] = z;
      }
    // A log-softmax per pixel of random scores.
    std::mt19937 rng(5);
    std::normal_distribution<float> score(0.f, 2.f);
    s.logp.resize(std::size_t{kK} * kW * kH);
    for (std::size_t p = 0; p < std::size_t{kW} * kH; ++p) {
      float v[kK], m = -1e30f, sum = 0;
      for (auto& x : v) m = std::max(m, x = score(rng));
      for (float x : v) sum += std::exp(x - m);
      for (std::uint32_t k = 0; k < kK; ++k) s.logp[k * std::size_t{kW} * kH + p] = v[k] - m - std::log(sum);
    }
    // Camera at the origin heading +x, pitched down; R = [right | down | forward].
    const double fx = kW / (2 * std::tan(kHfovDeg * kPi / 360)), p = kPitchDeg * kPi / 180;
    s.cam.fx = s.cam.fy = float(fx);
    s.cam.cx = kW / 2.f;
    s.cam.cy = kH / 2.f;
    const double f[3] = {std::cos(p), 0, -std::sin(p)}, r[3] = {0, -1, 0};
    const double d[3] = {f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0]};
    const double t[3] = {0, 0, ground(0, 0) + kCamHeight};
    for (std::size_t a = 0; a < 3; ++a) {
      s.cam.world_from_camera[4 * a] = float(r[a]);
      s.cam.world_from_camera[4 * a + 1] = float(d[a]);
      s.cam.world_from_camera[4 * a + 2] = float(f[a]);
      s.cam.world_from_camera[4 * a + 3] = float(t[a]);
    }
    return s;
  }();
  return built;
}

struct Result {
  std::vector<double> seconds;
  double landed = 0;  // pixels that met the surface
};
// Per stride, per row name.
std::map<std::uint32_t, std::map<std::string, Result>>& results() {
  static std::map<std::uint32_t, std::map<std::string, Result>> r;
  return r;
}

// ---- peer: a plain single-threaded loop in double ---------------------------
struct PlainMap {
  std::vector<float> sums = std::vector<float>(std::size_t{kK} * kDim * kDim, 0.f);
  std::vector<std::uint32_t> counts = std::vector<std::uint32_t>(std::size_t{kDim} * kDim, 0);

  // One pixel: returns whether its ray met the surface.
  bool pixel(const Scene& s, std::uint32_t u, std::uint32_t v) {
    const auto& m = s.cam.world_from_camera;
    const double dc[3] = {(u + 0.5 - s.cam.cx) / s.cam.fx, (v + 0.5 - s.cam.cy) / s.cam.fy, 1.0};
    double o[3], d[3];  // grid coordinates (cells; z in metres)
    for (int a = 0; a < 3; ++a) {
      const double w = m[4 * a] * dc[0] + m[4 * a + 1] * dc[1] + m[4 * a + 2] * dc[2];
      o[a] = m[4 * a + 3];
      d[a] = kMaxDepth * w;  // the ray is o + t d, t in [0, 1]
    }
    const double gx = (o[0] - kRoi[0]) / kRes, gy = (o[1] - kRoi[1]) / kRes;
    const double dx = d[0] / kRes, dy = d[1] / kRes;
    int cx = int(std::floor(gx)), cy = int(std::floor(gy));
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    const double tdx = dx != 0 ? std::fabs(1 / dx) : INFINITY, tdy = dy != 0 ? std::fabs(1 / dy) : INFINITY;
    double tx = dx != 0 ? ((sx > 0 ? cx + 1 : cx) - gx) / dx : INFINITY;
    double ty = dy != 0 ? ((sy > 0 ? cy + 1 : cy) - gy) / dy : INFINITY;
    double t0 = 0;
    while (cx >= 0 && cy >= 0 && cx < int(kDim) && cy < int(kDim)) {
      const double t1 = std::min(std::min(tx, ty), 1.0);
      const double lowest = o[2] + d[2] * (d[2] < 0 ? t1 : t0);
      const std::size_t c = std::size_t(cy) * kDim + std::size_t(cx);
      if (lowest <= s.max_z_xy[c]) {
        const std::size_t plane = std::size_t{kW} * kH, px = std::size_t(v) * kW + u;
        for (std::uint32_t k = 0; k < kK; ++k) sums[k * kDim * kDim + c] += s.logp[k * plane + px];
        ++counts[c];
        return true;
      }
      if (t1 >= 1.0) return false;
      t0 = t1;
      if (tx < ty) {
        cx += sx;
        tx += tdx;
      } else {
        cy += sy;
        ty += tdy;
      }
    }
    return false;
  }
};

void bench_plain(benchmark::State& state, std::uint32_t stride) {
  const Scene& s = scene();
  PlainMap map;
  Result& r = results()[stride]["plain loop (1 thread, double)"];
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::size_t landed = 0;
    for (std::uint32_t v = 0; v < kH; v += stride)
      for (std::uint32_t u = 0; u < kW; u += stride) landed += map.pixel(s, u, v);
    r.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    r.landed = double(landed);
    benchmark::DoNotOptimize(map.sums.data());
  }
}

// ---- umwelt -----------------------------------------------------------------
void bench_umwelt(benchmark::State& state, const umwelt::bench::Device* dev, std::uint32_t stride) {
  using namespace umwelt;
  Context& ctx = umwelt::bench::context(*dev);
  const Scene& s = scene();
  const GridGeometry g = grid();
  const std::size_t n = g.storage_size();
  Tensor max_z = ctx.tensor(DType::f32, {n}), logp = ctx.tensor(DType::f32, {kK, kH, kW});
  max_z.upload(s.max_z_storage);
  logp.upload(s.logp);
  Tensor frame = ctx.tensor(DType::i32, {kK + 1, n}), stats = ctx.tensor(DType::u32, {ops::kLabelProjectionStats});
  Tensor sums = ctx.tensor(DType::f32, {kK, n}), counts = ctx.tensor(DType::u32, {n}),
         labels = ctx.tensor(DType::u32, {n});
  ops::label_frame_clear(ctx, frame);
  ops::fill(ctx, sums, 0.f);
  ops::fill(ctx, counts, 0u);
  ctx.finish();
  Result& r = results()[stride][dev->label + " label_project + label_merge"];
  for (auto _ : state) {
    ops::fill(ctx, stats, 0u);
    ctx.finish();
    const auto t0 = Clock::now();
    ops::label_project(ctx, g, max_z, logp, s.cam, frame, stats, {kMaxDepth, stride});
    ops::label_merge(ctx, g, frame, sums, counts, labels);
    ctx.finish();
    r.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    r.landed = double(stats.download<std::uint32_t>()[0]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using umwelt::bench::median;
  const int threads = umwelt::bench::threads_from_env(0);
  const auto devices = umwelt::bench::devices(threads);
  std::vector<const umwelt::bench::Device*> chosen;
  const char* only = std::getenv("UMWELT_BENCH_BACKENDS");
  for (const auto& d : devices)
    if (!only || std::string(only).find(d.options.backend) != std::string::npos) chosen.push_back(&d);

  for (const std::uint32_t stride : kStrides) {
    const std::string tag = "/stride" + std::to_string(stride);
    benchmark::RegisterBenchmark(("plain_loop" + tag).c_str(), bench_plain, stride)
        ->Iterations(5)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    for (const auto* d : chosen) {
      // lavapipe is far slower than native: fewer iterations keep the run short.
      const int iters = d->info.software && d->options.backend == "vulkan" ? 3 : 10;
      benchmark::RegisterBenchmark((d->label + "/project_merge" + tag).c_str(), bench_umwelt, d, stride)
          ->Iterations(iters)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  std::printf("\n== label projection: %ux%u image, K = %u, map %ux%u cells of %.2f m (all known, gentle slope), "
              "camera %.1f m up pitched %.0f deg down, hfov %.0f deg, max depth %.0f m ==\n",
              kW, kH, kK, kDim, kDim, double(kRes), kCamHeight, kPitchDeg, kHfovDeg, double(kMaxDepth));
  std::printf("machine: %s, %d threads for cpu; ISA: x86-64 baseline (the label kernels are scalar; cpu has "
              "avx2 %s, avx512f %s); medians; issue 14 goal: <= 2 ms per image on cpu and >= 2x the plain loop\n",
              umwelt::bench::cpu_name().c_str(), threads, __builtin_cpu_supports("avx2") ? "yes" : "no",
              __builtin_cpu_supports("avx512f") ? "yes" : "no");
  std::printf("%-54s %5s %10s %12s %10s %10s\n", "", "runs", "ms/image", "Mpixels/s", "landed", "x plain");
  for (auto& [stride, rows] : results()) {
    const double plain = median(rows["plain loop (1 thread, double)"].seconds);
    const double rays = double((kW + stride - 1) / stride) * double((kH + stride - 1) / stride);
    const std::string suffix = stride == 1 ? "" : ", stride " + std::to_string(stride);
    for (const auto& [name, r] : rows) {
      const double t = median(r.seconds);
      if (t <= 0) continue;
      std::printf("%-54s %5zu %10.2f %12.2f %10.0f %10.2f\n", (name + suffix).c_str(), r.seconds.size(), t * 1e3,
                  rays / t / 1e6, r.landed, plain > 0 ? plain / t : 0.0);
    }
  }
  std::printf("(x plain: the plain loop's time per image at the same stride / this one's; Mpixels/s: rays "
              "projected; landed: pixels whose ray met the surface.)\n");
  benchmark::Shutdown();
  return 0;
}
