// Every conv3d layer of VoxNet, VoxNet-LZ1 and VoxNet-LZ2 (thesis 4.4.1, 4.4.3) at
// batch 1 and 100, through umwelt::ops::conv3d on every backend and through
// libtorch's torch::conv3d in the same run, next to the machine's fp32 FMA peak.
// Prints ms, GFLOP/s, the fraction of the peak and umwelt/libtorch per layer.
//
//   bench/run-with-openblas build/bench/umwelt_bench_conv3d     # the peer on OpenBLAS
//   UMWELT_BENCH_SMALL=1 build/bench/umwelt_bench_conv3d        # batch 1 only
//   UMWELT_THREADS=N ...                                         # threads of both (default: all)
//   UMWELT_BENCH_MAX_SECONDS=S ...  # skip a batch whose estimated call exceeds S s (default 20)
#include <benchmark/benchmark.h>
#include <immintrin.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "support.hpp"
#include "umwelt/umwelt.hpp"

#if UMWELT_HAVE_LIBTORCH
#include <ATen/Parallel.h>
#include <torch/types.h>
#include <torch/version.h>
#endif

namespace {
using namespace umwelt;
using bench::context;
using bench::Device;
using bench::median;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }



// ---- the physical limit: fp32 FMA peak ------------------------------------------
// 16 independent FMA chains hide the FMA latency (4 cycles x up to 2 ports x 2);
// every lane does 2 flops per FMA. The result feeds a volatile store so the
// compiler keeps the loop.
constexpr long kPeakIterations = 20'000'000;

__attribute__((target("avx512f"))) double fma_chains_avx512(long iterations) {
  __m512 acc[16];
  for (int i = 0; i < 16; ++i) acc[i] = _mm512_set1_ps(float(i) * 1e-3f);
  const __m512 a = _mm512_set1_ps(0.999999f), b = _mm512_set1_ps(1e-7f);
  for (long it = 0; it < iterations; ++it)
    for (int i = 0; i < 16; ++i) acc[i] = _mm512_fmadd_ps(acc[i], a, b);
  __m512 s = acc[0];
  for (int i = 1; i < 16; ++i) s = _mm512_add_ps(s, acc[i]);
  alignas(64) float lanes[16];  // not _mm512_reduce_add_ps: GCC 12 warns inside it
  _mm512_store_ps(lanes, s);
  volatile float sink = lanes[0] + lanes[15];
  (void)sink;
  return double(iterations) * 16 * 16 * 2;
}

__attribute__((target("avx2,fma"))) double fma_chains_avx2(long iterations) {
  __m256 acc[16];
  for (int i = 0; i < 16; ++i) acc[i] = _mm256_set1_ps(float(i) * 1e-3f);
  const __m256 a = _mm256_set1_ps(0.999999f), b = _mm256_set1_ps(1e-7f);
  for (long it = 0; it < iterations; ++it)
    for (int i = 0; i < 16; ++i) acc[i] = _mm256_fmadd_ps(acc[i], a, b);
  __m256 s = acc[0];
  for (int i = 1; i < 16; ++i) s = _mm256_add_ps(s, acc[i]);
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, s);
  volatile float sink = lanes[0] + lanes[7];
  (void)sink;
  return double(iterations) * 16 * 8 * 2;
}

struct Peak {
  double gflops = 0;  // flops per second of thread CPU time, times the threads: the limit
  double wall = 0;    // flops per wall-clock second: what the machine gave us just now
  const char* isa = "none";
};

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// 5 runs of the chains on `threads` threads at once, medians. The machine is shared:
// the limit counts each thread's own CPU time (a descheduled thread does not lower it),
// the wall-clock rate says how much of it other processes left us.
Peak measure_fma_peak(int threads) {
  Peak p;
  const bool avx512 = __builtin_cpu_supports("avx512f");
  if (!avx512 && !(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))) return p;
  p.isa = avx512 ? "AVX-512 (16 chains of 512-bit FMA per thread)" : "AVX2 (16 chains of 256-bit FMA per thread)";
  const long iters = avx512 ? kPeakIterations : 2 * kPeakIterations;
  std::vector<double> limit, wall;
  for (int rep = 0; rep < 5; ++rep) {
    std::vector<double> flops(threads), cpu(threads);
    std::vector<std::thread> pool;
    const auto t0 = Clock::now();
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        const double c0 = thread_cpu_seconds();
        flops[t] = avx512 ? fma_chains_avx512(iters) : fma_chains_avx2(iters);
        cpu[t] = thread_cpu_seconds() - c0;
      });
    for (auto& th : pool) th.join();
    const double s = seconds_since(t0);
    double total = 0, per_cpu_second = 0;
    for (int t = 0; t < threads; ++t) {
      total += flops[t];
      per_cpu_second += flops[t] / cpu[t];
    }
    wall.push_back(total / s / 1e9);
    limit.push_back(per_cpu_second / 1e9);
  }
  p.gflops = median(limit);
  p.wall = median(wall);
  return p;
}

// ---- the layers -------------------------------------------------------------
struct Layer {
  const char* name;
  std::uint32_t c, d;     // input channels and edge (cubic input)
  std::uint32_t k, size;  // filters and kernel edge
  std::uint32_t stride;
};

// Input 32^3 everywhere; the later layers' inputs follow from the earlier layers
// (VoxNet: 32 -> 14 (k5 s2) -> 12 (k3); LZ2: 32 -> 26 (k7) -> P(2) 13 -> 9 (k5)).
constexpr Layer kLayers[] = {
    {"voxnet.conv1 C(32,5,2)", 1, 32, 32, 5, 2},
    {"voxnet.conv2 C(32,3,1)", 32, 14, 32, 3, 1},
    {"lz1.conv1 C(64,7,1)", 1, 32, 64, 7, 1},
    {"lz2.conv1 C(32,7,1)", 1, 32, 32, 7, 1},
    {"lz2.conv2 C(64,5,1)", 32, 13, 64, 5, 1},
};

Shape input_shape(const Layer& l, std::uint32_t n) { return {n, l.c, l.d, l.d, l.d}; }
Shape weight_shape(const Layer& l) { return {l.k, l.c, l.size, l.size, l.size}; }
ops::Conv3dOptions conv_options(const Layer& l) {
  ops::Conv3dOptions o;
  o.stride = {l.stride, l.stride, l.stride};
  o.activation = ops::Activation::none;  // libtorch's conv3d has no fused activation
  return o;
}
std::uint64_t numel(const Shape& s) {
  std::uint64_t n = 1;
  for (auto v : s) n *= v;
  return n;
}
double layer_flops(const Layer& l, std::uint32_t n) {
  const Shape os = ops::conv3d_output_shape(input_shape(l, n), weight_shape(l), conv_options(l));
  return 2.0 * double(numel(os)) * l.c * l.size * l.size * l.size;
}

std::vector<float> random_values(std::uint64_t n, unsigned seed, float lo, float hi) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = u(gen);
  return v;
}

// Median seconds per call of every benchmark that ran, by name; the error of
// every one that was skipped.
std::map<std::string, std::vector<double>>& times() {
  static std::map<std::string, std::vector<double>> t;
  return t;
}
std::map<std::string, std::string>& skipped() {
  static std::map<std::string, std::string> s;
  return s;
}
void skip(benchmark::State& state, const std::string& key, const std::string& why) {
  skipped()[key] = why;
  state.SkipWithError(why.c_str());
}

double max_seconds_per_call() {
  const char* e = std::getenv("UMWELT_BENCH_MAX_SECONDS");
  return e && std::atof(e) > 0 ? std::atof(e) : 20.0;
}

// ---- umwelt -----------------------------------------------------------------



std::string key(const std::string& who, const Layer& l, std::uint32_t n) {
  return who + "/" + l.name + "/N" + std::to_string(n);
}

void conv_on_device(benchmark::State& state, Device d, Layer l, std::uint32_t n) {
  const std::string k = key(d.label, l, n);
  const auto o = conv_options(l);
  const Shape is = input_shape(l, n), ws = weight_shape(l), os = ops::conv3d_output_shape(is, ws, o);
  // Skip what one buffer of this device cannot hold (lavapipe: 128 MiB) rather than fail.
  const std::uint64_t biggest = 4 * std::max({numel(is), numel(ws), numel(os)});
  if (d.info.max_allocation && biggest > d.info.max_allocation) {
    skip(state, k, "skipped: a " + std::to_string(biggest >> 20) + " MiB tensor exceeds the device's buffer limit of " +
                       std::to_string(d.info.max_allocation >> 20) + " MiB");
    return;
  }
  try {
    Context& ctx = context(d);
    Tensor x = ctx.tensor(DType::f32, is), w = ctx.tensor(DType::f32, ws), b = ctx.tensor(DType::f32, {l.k});
    Tensor out = ctx.tensor(DType::f32, os);
    x.upload(random_values(numel(is), 1, -1.f, 1.f));
    w.upload(random_values(numel(ws), 2, -0.1f, 0.1f));
    b.upload(random_values(l.k, 3, -0.1f, 0.1f));
    ops::fill(ctx, out, 0.f);  // touch every page before timing
    // Warm-up on one sample builds the kernel without paying a whole batch; a second
    // one-sample call estimates the cost of the batch, so a slow device skips a case
    // that would take longer than the budget per call instead of stalling the run.
    {
      Tensor x1 = ctx.tensor(DType::f32, input_shape(l, 1));
      Tensor o1 = ctx.tensor(DType::f32, ops::conv3d_output_shape(input_shape(l, 1), ws, o));
      ops::fill(ctx, x1, 0.5f);
      ops::conv3d(ctx, x1, w, b, o1, o);
      ctx.finish();
      const auto t0 = Clock::now();
      ops::conv3d(ctx, x1, w, b, o1, o);
      ctx.finish();
      const double estimate = seconds_since(t0) * n;
      if (n > 1 && estimate > max_seconds_per_call()) {
        char why[160];
        std::snprintf(why, sizeof why, "skipped: about %.0f s per call (batch-1 time x %u) exceeds %.0f s (UMWELT_BENCH_MAX_SECONDS)",
                      estimate, n, max_seconds_per_call());
        skip(state, k, why);
        return;
      }
    }
    for (auto _ : state) {
      const auto t0 = Clock::now();
      ops::conv3d(ctx, x, w, b, out, o);
      ctx.finish();
      const double s = seconds_since(t0);
      state.SetIterationTime(s);
      times()[k].push_back(s);
    }
  } catch (const Error& e) {
    skip(state, k, "device limit: " + std::string(e.what()));
  }
}

// ---- the peer: libtorch -------------------------------------------------------
#if UMWELT_HAVE_LIBTORCH
void conv_libtorch(benchmark::State& state, Layer l, std::uint32_t n) {
  const std::string k = key("libtorch", l, n);
  torch::NoGradGuard no_grad;
  const Shape is = input_shape(l, n), ws = weight_shape(l);
  auto tensor_of = [](const Shape& s, unsigned seed, float lo, float hi) {
    std::vector<std::int64_t> sizes(s.begin(), s.end());
    auto v = random_values(numel(s), seed, lo, hi);
    return torch::from_blob(v.data(), sizes, torch::kFloat32).clone();
  };
  torch::Tensor x = tensor_of(is, 1, -1.f, 1.f), w = tensor_of(ws, 2, -0.1f, 0.1f), b = tensor_of({l.k}, 3, -0.1f, 0.1f);
  const std::int64_t s = l.stride;
  benchmark::DoNotOptimize(torch::conv3d(x, w, b, s));  // warm-up
  for (auto _ : state) {
    const auto t0 = Clock::now();
    torch::Tensor y = torch::conv3d(x, w, b, s);
    benchmark::DoNotOptimize(y.data_ptr());
    const double sec = seconds_since(t0);
    state.SetIterationTime(sec);
    times()[k].push_back(sec);
  }
}

// Which BLAS the process really loaded (LD_LIBRARY_PATH may point libblas.so.3 at OpenBLAS).
std::string loaded_blas() {
  std::ifstream maps("/proc/self/maps");
  std::string line, found;
  while (std::getline(maps, line)) {
    const auto p = line.find('/');
    if (p == std::string::npos) continue;
    const std::string path = line.substr(p);
    if ((path.find("libblas") != std::string::npos || path.find("openblas") != std::string::npos) &&
        found.find(path) == std::string::npos)
      found += (found.empty() ? "" : ", ") + path;
  }
  return found.empty() ? "none loaded" : found;
}
#endif

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string one;
  f >> one;
  return one.empty() ? "?" : one;
}

}  // namespace

int main(int argc, char** argv) {
  const int threads = bench::threads_from_env();
  std::vector<std::uint32_t> batches = {1};
  if (!std::getenv("UMWELT_BENCH_SMALL")) batches.push_back(100);
  const auto devs = bench::devices(threads);

#if UMWELT_HAVE_LIBTORCH
  at::set_num_threads(threads);
#endif
  const Peak peak = measure_fma_peak(threads);

  // Batch 1 on cpu and libtorch: 5 repetitions of >= 50 ms. Calls that take up to
  // seconds: 3 single calls (batch 100 on cpu and libtorch, batch 1 on the software
  // devices PoCL and lavapipe), or one (batch 100 on the software devices).
  auto configure = [](benchmark::internal::Benchmark* b, std::uint32_t n, bool software) {
    b->UseManualTime()->Unit(benchmark::kMillisecond);
    if (n == 1 && !software)
      b->MinTime(0.05)->Repetitions(5)->ReportAggregatesOnly(true);
    else if (n == 1 || !software)
      b->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);
    else
      b->Iterations(1)->Repetitions(1);
  };
  for (auto n : batches)
    for (const auto& l : kLayers) {
#if UMWELT_HAVE_LIBTORCH
      configure(benchmark::RegisterBenchmark(key("libtorch", l, n).c_str(), conv_libtorch, l, n), n, false);
#endif
      for (const auto& d : devs)
        configure(benchmark::RegisterBenchmark(key(d.label, l, n).c_str(), conv_on_device, d, l, n),
                  n, d.info.software);
    }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  std::printf("\n== conv3d layers of VoxNet / VoxNet-LZ1 / VoxNet-LZ2 (thesis 4.4.1, 4.4.3), input 32^3, NCDHW f32 ==\n");
  std::printf("machine: %s, %u hardware threads; %d threads for umwelt cpu and libtorch (UMWELT_THREADS)\n",
              bench::cpu_name().c_str(), std::thread::hardware_concurrency(), threads);
  std::printf("fp32 FMA peak: %.1f GFLOP/s on %d threads (per thread CPU second; %.1f per wall second now, load %s), %s\n",
              peak.gflops, threads, peak.wall, load_average().c_str(), peak.isa);
#if UMWELT_HAVE_LIBTORCH
  std::printf("peer: libtorch %s torch::conv3d (no autograd), %d threads, BLAS: %s; OPENBLAS_CORETYPE=%s\n",
              TORCH_VERSION, at::get_num_threads(), loaded_blas().c_str(),
              std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "(unset)");
  std::printf("      mkldnn %s; the peer allocates its output every call, umwelt writes into a preallocated tensor;"
              " MALLOC_MMAP_THRESHOLD_=%s\n",
              at::globalContext().userEnabledMkldnn() ? "enabled" : "disabled",
              std::getenv("MALLOC_MMAP_THRESHOLD_") ? std::getenv("MALLOC_MMAP_THRESHOLD_") : "(unset: glibc default)");
#else
  std::printf("peer: libtorch was not found at configure time; no libtorch column\n");
#endif
  for (const auto& d : devs) std::printf("backend %s: %s (%s)\n", d.label.c_str(), d.info.name.c_str(), d.info.driver.c_str());
  if (std::atof(load_average().c_str()) > std::thread::hardware_concurrency())
    std::printf("warning: load average %s on %u hardware threads: other processes preempt the threads; the medians and "
                "ratios are noisy (a barrier of libtorch's OpenMP waits for its slowest thread)\n",
                load_average().c_str(), std::thread::hardware_concurrency());
  std::printf("times: medians of every timed call (batch 1: 5 runs of >= 50 ms, 3 calls on PoCL/lavapipe; batch 100: 3 calls, "
              "1 on PoCL/lavapipe)\n\n");
  std::printf("%-24s %5s %-10s %10s %9s %7s %14s\n", "layer", "batch", "backend", "ms", "GFLOP/s", "%peak", "umwelt/libtorch");
  auto med = [](const std::string& k) {
    auto it = times().find(k);
    return it == times().end() ? 0.0 : median(it->second);
  };
  for (auto n : batches)
    for (const auto& l : kLayers) {
      const double flops = layer_flops(l, n);
      const double peer = med(key("libtorch", l, n));
      auto row = [&](const std::string& who, double s, bool is_peer) {
        const std::string k = key(who, l, n);
        if (s <= 0) {
          auto e = skipped().find(k);  // nothing at all: filtered out with --benchmark_filter
          if (e != skipped().end()) std::printf("%-24s %5u %-10s %s\n", l.name, n, who.c_str(), e->second.substr(0, 110).c_str());
          return;
        }
        const double gf = flops / s / 1e9;
        std::printf("%-24s %5u %-10s %10.3f %9.1f %6.1f%%", l.name, n, who.c_str(), s * 1e3, gf,
                    peak.gflops > 0 ? 100 * gf / peak.gflops : 0.0);
        // The ratio is time(umwelt) / time(libtorch): below 1 means umwelt is faster.
        if (!is_peer && peer > 0)
          std::printf(" %14.2f\n", s / peer);
        else
          std::printf(" %14s\n", is_peer ? "(peer)" : "-");
      };
#if UMWELT_HAVE_LIBTORCH
      row("libtorch", peer, true);
#endif
      for (const auto& d : devs) row(d.label, med(key(d.label, l, n)), false);
    }
  std::printf("\numwelt/libtorch is the ratio of median times: < 1 means umwelt is faster (goal: <= 0.67 on cpu)\n");
  benchmark::Shutdown();
  return 0;
}
