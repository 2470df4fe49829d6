// Simulator speed: one 1-s aerial scan of the default scene (~20 000 points, the
// issue's goal: < 50 ms on one core), one landing-zone patch and one 640x480
// labelled trail image and one scout image (goal < 200 ms; peer: OpenCV's PNG
// encoder), next to two
// peers in the same run: a plain loop that fills the same columns for the same
// number of points from std::mt19937 noise (the cost of merely producing that
// many points), and the binary PLY writer writing the scan. Prints medians and
// the ratios; the simulator is single-threaded, so this is one core.
//
//   build/bench/umwelt_bench_sim
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include "support.hpp"
#include "umwelt/sim/aerial.hpp"
#include "umwelt/sim/lz.hpp"
#include "umwelt/sim/scout.hpp"
#include "umwelt/sim/trail.hpp"
#include <opencv2/imgcodecs.hpp>

namespace {
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
using namespace umwelt;

std::map<std::string, std::vector<double>>& seconds() {
  static std::map<std::string, std::vector<double>> s;
  return s;
}
constexpr int kScans = 10;
sim::AerialSim& aerial() {
  static sim::AerialSim s(sim::AerialConfig{}, 1, kScans);
  return s;
}
std::size_t g_points = 0;
// This thread's CPU time: the machines are shared, so wall time includes waiting.
double thread_cpu() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

void bench_scan(benchmark::State& state) {
  int k = 0;
  std::size_t points = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const double c0 = thread_cpu();
    const io::PointCloud c = aerial().scan(k++ % kScans);
    benchmark::DoNotOptimize(c.x.data());
    seconds()["scan_cpu"].push_back(thread_cpu() - c0);
    seconds()["scan"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    points += c.size();
  }
  g_points = points / std::size_t(state.iterations());
  state.counters["points"] = double(g_points);
}

// The peer: the same columns for the same number of points, from std::mt19937.
void bench_loop(benchmark::State& state) {
  const std::size_t n = g_points;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const double c0 = thread_cpu();
    io::PointCloud c;
    for (auto* v : {&c.x, &c.y, &c.z, &c.origin_x, &c.origin_y, &c.origin_z, &c.timestamp}) v->reserve(n);
    c.intensity.reserve(n), c.range.reserve(n), c.label.reserve(n), c.return_number.reserve(n), c.num_returns.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double r = 40 + u(rng);
      c.x.push_back(float(i * 1e-3)), c.y.push_back(float(u(rng))), c.z.push_back(float(-r));
      c.origin_x.push_back(float(i * 1e-3)), c.origin_y.push_back(0.f), c.origin_z.push_back(0.f);
      c.range.push_back(float(r)), c.intensity.push_back(float(0.3 + u(rng)));
      c.return_number.push_back(1), c.num_returns.push_back(1);
      c.timestamp.push_back(double(i) * 1e-5), c.label.push_back(std::uint32_t(rng() % 9));
    }
    benchmark::DoNotOptimize(c.x.data());
    seconds()["loop_cpu"].push_back(thread_cpu() - c0);
    seconds()["loop"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
}

void bench_ply(benchmark::State& state) {
  const io::PointCloud c = aerial().scan(0);
  const std::string path = (fs::temp_directory_path() / ("umwelt-sim-bench-" + std::to_string(::getpid()) + ".ply")).string();
  for (auto _ : state) {
    const auto t0 = Clock::now();
    io::write_ply(path, c);
    seconds()["ply"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  fs::remove(path);
}

void bench_lz(benchmark::State& state) {
  std::size_t i = 0, points = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const sim::LzPatch p = sim::simulate_lz_patch(sim::LzConfig{}, sim::lz_sweep(i, 1), i);
    seconds()["lz"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    points += p.cloud.size();
    ++i;
  }
  state.counters["points"] = double(points) / double(state.iterations());
}

sim::TrailSim& trail() {
  static sim::TrailSim s(sim::TrailConfig{}, 1, 10);
  return s;
}

// One 640x480 labelled camera image of the trail scene (goal < 200 ms).
void bench_image(benchmark::State& state) {
  sim::TrailFrame f;
  int k = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const double c0 = thread_cpu();
    trail().render(0.1 * (k++ % 10), f);
    seconds()["image_cpu"].push_back(thread_cpu() - c0);
    seconds()["image"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
}

// One 640x480 labelled scout image from the MAV.
void bench_scout(benchmark::State& state) {
  static sim::ScoutSim s(sim::ScoutConfig{}, 1);
  int k = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const double c0 = thread_cpu();
    const sim::ScoutFrame f = s.frame(k++ % 10);
    benchmark::DoNotOptimize(f.bgr.data());
    seconds()["scout_cpu"].push_back(thread_cpu() - c0);
    seconds()["scout"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
}

// The peer: OpenCV encoding the same image as PNG.
void bench_png(benchmark::State& state) {
  sim::TrailFrame f;
  trail().render(0, f);
  const cv::Mat img(trail().config().image_height, trail().config().image_width, CV_8UC3, f.rgb.data());
  std::vector<unsigned char> out;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    cv::imencode(".png", img, out);
    seconds()["png"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
}

}  // namespace

int main(int argc, char** argv) {
  const auto t0 = Clock::now();
  aerial();
  const double build_s = std::chrono::duration<double>(Clock::now() - t0).count();
  benchmark::RegisterBenchmark("sim/aerial_scan", bench_scan)->Iterations(20)->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark::RegisterBenchmark("peer/mt19937_loop", bench_loop)->Iterations(20)->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark::RegisterBenchmark("peer/ply_write", bench_ply)->Iterations(20)->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark::RegisterBenchmark("sim/lz_patch", bench_lz)->Iterations(8)->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark::RegisterBenchmark("sim/trail_image_640x480", bench_image)->Iterations(10)->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark::RegisterBenchmark("sim/scout_image_640x480", bench_scout)->Iterations(10)->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark::RegisterBenchmark("peer/opencv_png_encode", bench_png)->Iterations(10)->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  using umwelt::bench::median;
  auto ran = [](const char* name) { return !seconds()[name].empty(); };  // --benchmark_filter may skip some
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("\n== simulator, one core (%s); medians ==\n", umwelt::bench::cpu_name().c_str());
  std::printf("aerial scene: %zu primitives, built in %.1f ms; peak host memory %.1f MB\n",
              aerial().scene().primitive_count(), build_s * 1e3, double(ru.ru_maxrss) / 1024);
  if (ran("scan")) {
    const double scan = median(seconds()["scan"]), scan_cpu = median(seconds()["scan_cpu"]);
    std::printf("aerial 1-s scan: %zu points in %.2f ms (goal < 50 ms; thread CPU %.2f ms) = %.2f us/point\n", g_points,
                scan * 1e3, scan_cpu * 1e3, scan * 1e6 / double(std::max<std::size_t>(g_points, 1)));
    if (ran("loop"))
      std::printf("peer mt19937 loop, same points and columns: %.2f ms -> scan / loop = %.2f (CPU time: %.2f ms, %.2f)\n",
                  median(seconds()["loop"]) * 1e3, scan / median(seconds()["loop"]), median(seconds()["loop_cpu"]) * 1e3,
                  scan_cpu / median(seconds()["loop_cpu"]));
    if (ran("ply"))
      std::printf("peer binary PLY write of the scan: %.2f ms -> scan / write = %.2f\n", median(seconds()["ply"]) * 1e3,
                  scan / median(seconds()["ply"]));
  }
  if (ran("lz"))
    std::printf("lz patch (Table 4.1 sweep, 3000 points/m^2 over 4 m^2): %.2f ms\n", median(seconds()["lz"]) * 1e3);
  if (ran("image")) {
    const double image = median(seconds()["image"]);
    std::printf("trail camera image 640x480 with labels: %.2f ms (goal < 200 ms; thread CPU %.2f ms)\n", image * 1e3,
                median(seconds()["image_cpu"]) * 1e3);
    if (ran("png"))
      std::printf("peer OpenCV PNG encode of it: %.2f ms -> image / encode = %.2f\n", median(seconds()["png"]) * 1e3,
                  image / median(seconds()["png"]));
  }
  if (ran("scout"))
    std::printf("scout camera image 640x480 with labels: %.2f ms (goal < 200 ms; thread CPU %.2f ms)\n",
                median(seconds()["scout"]) * 1e3, median(seconds()["scout_cpu"]) * 1e3);
  benchmark::Shutdown();
  return 0;
}
