// Point-cloud reader throughput: binary PLY, PCD (binary and binary_compressed)
// and LAS files of ~100 MB written at start-up into a temporary directory, each
// read with read_point_cloud() next to a plain fread of the same file into a
// fresh buffer (the peer) in the same run. Prints MB/s (file bytes) and the ratio.
//
//   build/bench/umwelt_bench_io                      # ~100 MB per file
//   UMWELT_BENCH_IO_MB=20 build/bench/umwelt_bench_io
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <vector>

#include "umwelt/io/point_cloud.hpp"

namespace {
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct File {
  std::string name, path;
  std::size_t bytes = 0;
};
std::vector<File>& files() {
  static std::vector<File> f;
  return f;
}
std::map<std::string, std::vector<double>>& seconds() {  // every iteration's time, per benchmark
  static std::map<std::string, std::vector<double>> s;
  return s;
}

// A lidar-like cloud: f32 xyz, intensity, label, return number/count, f64 timestamp.
umwelt::io::PointCloud make_cloud(std::size_t n) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  umwelt::io::PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.x.push_back(u(rng));
    c.y.push_back(u(rng));
    c.z.push_back(u(rng) * 0.1f);
    c.intensity.push_back(float(rng() % 4096));
    c.label.push_back(rng() % 9);
    c.num_returns.push_back(static_cast<std::uint8_t>(1 + rng() % 3));
    c.return_number.push_back(1);
    c.timestamp.push_back(1.7e9 + double(i) * 1e-5);
  }
  return c;
}

void bench_read(benchmark::State& state, const File* f) {
  std::size_t points = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const auto c = umwelt::io::read_point_cloud(f->path);
    benchmark::DoNotOptimize(c.x.data());
    seconds()["read/" + f->name].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    points = c.size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * f->bytes));
  state.counters["points"] = double(points);
}

void bench_fread(benchmark::State& state, const File* f) {
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::FILE* fp = std::fopen(f->path.c_str(), "rb");
    std::vector<unsigned char> buf(f->bytes);
    const std::size_t got = std::fread(buf.data(), 1, buf.size(), fp);
    std::fclose(fp);
    benchmark::DoNotOptimize(buf.data());
    if (got != f->bytes) state.SkipWithError("short read");
    seconds()["fread/" + f->name].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * f->bytes));
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const char* mb_env = std::getenv("UMWELT_BENCH_IO_MB");
  const double mb = mb_env ? std::max(1.0, std::atof(mb_env)) : 100.0;
  const fs::path dir = fs::temp_directory_path() / ("umwelt-io-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // 30 bytes per point in PLY/PCD, 28 in LAS (format 1).
  const auto cloud = make_cloud(static_cast<std::size_t>(mb * 1e6 / 30));
  using namespace umwelt::io;
  write_ply((dir / "cloud.ply").string(), cloud, PlyFormat::binary_little_endian);
  write_pcd((dir / "cloud.pcd").string(), cloud, PcdFormat::binary);
  write_pcd((dir / "cloud_compressed.pcd").string(), cloud, PcdFormat::binary_compressed);
  write_las((dir / "cloud.las").string(), cloud);
  for (const char* n : {"cloud.ply", "cloud.pcd", "cloud_compressed.pcd", "cloud.las"}) {
    const auto p = (dir / n).string();
    files().push_back({n, p, static_cast<std::size_t>(fs::file_size(p))});
  }
  for (const File& f : files()) {
    benchmark::RegisterBenchmark(("fread/" + f.name).c_str(), bench_fread, &f)->Iterations(5)->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark(("read/" + f.name).c_str(), bench_read, &f)->Iterations(5)->Unit(benchmark::kMillisecond)->UseRealTime();
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  std::printf("\n== point-cloud read throughput (medians of 5; MB = 1e6 file bytes), %zu points, goal >= 200 MB/s ==\n",
              cloud.size());
  std::printf("%-22s %10s %12s %12s %10s\n", "file", "MB", "read MB/s", "fread MB/s", "x fread");
  for (const File& f : files()) {
    const double r = median(seconds()["read/" + f.name]), p = median(seconds()["fread/" + f.name]);
    if (r <= 0 || p <= 0) continue;
    std::printf("%-22s %10.1f %12.0f %12.0f %10.3f\n", f.name.c_str(), f.bytes / 1e6, f.bytes / 1e6 / r,
                f.bytes / 1e6 / p, p / r);
  }
  fs::remove_all(dir);
  benchmark::Shutdown();
  return 0;
}
