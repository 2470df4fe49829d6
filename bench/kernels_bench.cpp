// Throughput of the first kernel families and dispatch latency, per backend,
// next to plain single-threaded loops (std::transform, std::accumulate) and
// memcpy in the same run. Prints a table of medians and ratios at the end.
// GEMM: GFLOP/s per backend next to OpenBLAS cblas_sgemm on the same number
// of threads (and Eigen on one thread, as this portable build compiles it).
//
//   build/bench/umwelt_bench_kernels                 # 16M and 256M elements
//   UMWELT_BENCH_SMALL=1 build/bench/umwelt_bench_kernels   # 16M only
//   build/bench/umwelt_bench_kernels --benchmark_filter=gemm   # GEMM only
//   UMWELT_THREADS=1 UMWELT_BENCH_CPU_TIME=1 build/bench/umwelt_bench_kernels --benchmark_filter=gemm
//                                    # per CPU-second, one thread: steady on a loaded machine
#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <sys/resource.h>
#if UMWELT_BENCH_EIGEN
#include <Eigen/Core>
#endif

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <numeric>
#include <thread>

#include "support.hpp"
#include "umwelt/umwelt.hpp"

namespace {
using namespace umwelt;
using bench::context;
using bench::Device;
using Clock = std::chrono::steady_clock;





double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// ---- device kernels ---------------------------------------------------------
void add_on_device(benchmark::State& state, Device d) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  try {
    Context& ctx = context(d);
    Tensor a = ctx.tensor(DType::f32, {n}), b = ctx.tensor(DType::f32, {n}), o = ctx.tensor(DType::f32, {n});
    ops::fill(ctx, a, 1.f);
    ops::fill(ctx, b, 2.f);
    ops::fill(ctx, o, 0.f);  // touch every page before timing, as the peer's std::vector does
    ctx.finish();
    for (auto _ : state) {
      const auto t0 = Clock::now();
      ops::add(ctx, a, b, o);
      ctx.finish();
      state.SetIterationTime(seconds_since(t0));
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * n * 12));
  } catch (const Error& e) {
    state.SkipWithError(("device limit: " + std::string(e.what())).c_str());
  }
}

void sum_on_device(benchmark::State& state, Device d) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  try {
    Context& ctx = context(d);
    Tensor a = ctx.tensor(DType::f32, {n}), s = ctx.tensor(DType::f32, {1});
    ops::fill(ctx, a, 1.f);
    ctx.finish();
    for (auto _ : state) {
      const auto t0 = Clock::now();
      ops::reduce(ctx, ops::ReduceOp::sum, a, s);
      ctx.finish();
      state.SetIterationTime(seconds_since(t0));
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * n * 4));
  } catch (const Error& e) {
    state.SkipWithError(("device limit: " + std::string(e.what())).c_str());
  }
}

// Submit one tiny dispatch and wait for it: the round trip.
void dispatch_roundtrip(benchmark::State& state, Device d) {
  Context& ctx = context(d);
  Tensor t = ctx.tensor(DType::f32, {1});
  for (auto _ : state) {
    ops::fill(ctx, t, 1.f).wait();
  }
}

// Queue kQueued tiny dispatches with no wait between them, then wait once; the
// time per dispatch is far below the round trip when submission is async.
// Counter `enqueue_share`: fraction of the total spent before finish() was called.
constexpr int kQueued = 256;
void dispatch_queued(benchmark::State& state, Device d) {
  Context& ctx = context(d);
  Tensor t = ctx.tensor(DType::f32, {1});
  double enqueue = 0, total = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    for (int i = 0; i < kQueued; ++i) ops::fill(ctx, t, float(i));
    const double e = seconds_since(t0);
    ctx.finish();
    const double all = seconds_since(t0);
    enqueue += e;
    total += all;
    state.SetIterationTime(all);
  }
  state.counters["enqueue_share"] = total > 0 ? enqueue / total : 0;
}

// ---- GEMM ---------------------------------------------------------------------
struct GemmShape {
  std::size_t m, n, k;
  bool dense;    // b is a weight [N, K] used transposed (ops::dense), as in a network's FC layer
  bool devices;  // also run on opencl / vulkan (the conv-sized ones are cpu only: lavapipe takes seconds)
  const char* what;
};
const GemmShape kGemmShapes[] = {
    {100, 512, 13824, true, true, "VoxNet-LZ1 FC(512), batch 100"},
    {1, 512, 13824, true, true, "VoxNet-LZ1 FC(512), batch 1"},
    {64, 1000, 864, false, true, "conv-shaped: 64 out ch, K = 27*32, 1000 positions"},
    {512, 512, 512, false, true, "square"},
    {32, 1728, 864, false, false, "VoxNet conv2 as GEMM, batch 1 (12^3 positions)"},
    {32, 110592, 864, false, false, "VoxNet conv2 as GEMM, batch 64"},
    {64, 17576, 343, false, false, "LZ1 conv C(64,7,1) as GEMM, batch 1 (26^3 positions)"},
};
std::string shape_key(const GemmShape& s) {
  return std::to_string(s.m) + "x" + std::to_string(s.n) + "x" + std::to_string(s.k);
}
double gemm_flops(const GemmShape& s) { return 2.0 * double(s.m) * double(s.n) * double(s.k); }

// UMWELT_BENCH_CPU_TIME=1: time the GEMMs in CPU seconds of the whole process
// (every thread, driver threads included) instead of wall time. On a shared,
// loaded machine that is the steadier measure; with UMWELT_THREADS=1 (the peer
// follows it) it compares work per core. Spinning threads count, so keep it
// to one thread when comparing with OpenBLAS.
bool gemm_cpu_time() {
  static const bool on = [] {
    const char* v = std::getenv("UMWELT_BENCH_CPU_TIME");
    return v && std::string(v) == "1";
  }();
  return on;
}
double gemm_clock() {
  if (!gemm_cpu_time()) return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
  rusage r{};
  ::getrusage(RUSAGE_SELF, &r);
  return double(r.ru_utime.tv_sec + r.ru_stime.tv_sec) + 1e-6 * double(r.ru_utime.tv_usec + r.ru_stime.tv_usec);
}

void gemm_on_device(benchmark::State& state, Device d, GemmShape s) {
  try {
    Context& ctx = context(d);
    Tensor a = ctx.tensor(DType::f32, {s.m, s.k}), out = ctx.tensor(DType::f32, {s.m, s.n});
    Tensor b = ctx.tensor(DType::f32, s.dense ? Shape{s.n, s.k} : Shape{s.k, s.n});
    Tensor bias = ctx.tensor(DType::f32, {s.n});
    ops::fill(ctx, a, 0.5f);
    ops::fill(ctx, b, 0.25f);
    ops::fill(ctx, bias, 1.f);
    ops::fill(ctx, out, 0.f);
    ctx.finish();
    for (auto _ : state) {
      const double t0 = gemm_clock();
      if (s.dense)
        ops::dense(ctx, a, b, bias, out);
      else
        ops::gemm(ctx, a, b, Tensor(), out);
      ctx.finish();
      state.SetIterationTime(gemm_clock() - t0);
    }
    state.counters["flops"] = benchmark::Counter(gemm_flops(s), benchmark::Counter::kIsIterationInvariantRate);
  } catch (const Error& e) {
    state.SkipWithError(("device limit: " + std::string(e.what())).c_str());
  }
}

int peer_threads() {
  const char* t = std::getenv("UMWELT_THREADS");
  const int n = t ? std::atoi(t) : 0;
  return n > 0 ? n : int(std::thread::hardware_concurrency());
}

// OpenBLAS loaded at run time, so the benchmark builds without it. This
// machine sets OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE for old-OpenBLAS safety;
// they are cleared for the peer (read when the library loads), as the issue
// allows for benchmarks only.
struct OpenBlas {
  using Sgemm = void (*)(int, int, int, int, int, int, float, const float*, int, const float*, int, float, float*, int);
  Sgemm sgemm = nullptr;
  std::string config;
};
const OpenBlas& openblas() {
  static const OpenBlas ob = [] {
    OpenBlas o;
    ::unsetenv("OPENBLAS_CORETYPE");
    ::unsetenv("OPENBLAS_L2_SIZE");
    void* h = ::dlopen("libopenblas.so.0", RTLD_NOW | RTLD_LOCAL);
    if (!h) return o;
    o.sgemm = reinterpret_cast<OpenBlas::Sgemm>(::dlsym(h, "cblas_sgemm"));
    auto set_threads = reinterpret_cast<void (*)(int)>(::dlsym(h, "openblas_set_num_threads"));
    auto get_config = reinterpret_cast<const char* (*)()>(::dlsym(h, "openblas_get_config"));
    if (set_threads) set_threads(peer_threads());
    o.config = std::string(get_config ? get_config() : "OpenBLAS") + ", " + std::to_string(peer_threads()) + " threads";
    return o;
  }();
  return ob;
}

void peer_openblas_gemm(benchmark::State& state, GemmShape s) {
  const OpenBlas& ob = openblas();
  if (!ob.sgemm) {
    state.SkipWithError("libopenblas.so.0 not found (Debian libopenblas0-pthread)");
    return;
  }
  std::vector<float> a(s.m * s.k, 0.5f), b(s.k * s.n, 0.25f), c(s.m * s.n);
  constexpr int row_major = 101, no_trans = 111, trans = 112;
  for (auto _ : state) {
    const double t0 = gemm_clock();
    ob.sgemm(row_major, no_trans, s.dense ? trans : no_trans, int(s.m), int(s.n), int(s.k), 1.f, a.data(), int(s.k),
             b.data(), s.dense ? int(s.k) : int(s.n), 0.f, c.data(), int(s.n));
    benchmark::DoNotOptimize(c.data());
    state.SetIterationTime(gemm_clock() - t0);
  }
  state.counters["flops"] = benchmark::Counter(gemm_flops(s), benchmark::Counter::kIsIterationInvariantRate);
}

#if UMWELT_BENCH_EIGEN
// One Eigen product on one thread (Eigen threads only through OpenMP), with
// this build's flags: what Eigen would give inside the portable library.
void peer_eigen_gemm(benchmark::State& state, GemmShape s) {
  using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Mat a = Mat::Constant(Eigen::Index(s.m), Eigen::Index(s.k), 0.5f), c(Eigen::Index(s.m), Eigen::Index(s.n));
  Mat b = Mat::Constant(Eigen::Index(s.dense ? s.n : s.k), Eigen::Index(s.dense ? s.k : s.n), 0.25f);
  for (auto _ : state) {
    const double t0 = gemm_clock();
    if (s.dense)
      c.noalias() = a * b.transpose();
    else
      c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    state.SetIterationTime(gemm_clock() - t0);
  }
  state.counters["flops"] = benchmark::Counter(gemm_flops(s), benchmark::Counter::kIsIterationInvariantRate);
}
#endif

// ---- peers: plain loops on one core, memcpy ------------------------------------
void peer_transform_add(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<float> a(n, 1.f), b(n, 2.f), o(n);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::transform(a.begin(), a.end(), b.begin(), o.begin(), std::plus<>());
    benchmark::DoNotOptimize(o.data());
    benchmark::ClobberMemory();
    state.SetIterationTime(seconds_since(t0));
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * n * 12));
}

void peer_accumulate(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<float> a(n, 1.f);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    float s = std::accumulate(a.begin(), a.end(), 0.f);
    benchmark::DoNotOptimize(s);
    state.SetIterationTime(seconds_since(t0));
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * n * 4));
}

void peer_memcpy(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<float> a(n, 1.f), o(n);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::memcpy(o.data(), a.data(), n * 4);
    benchmark::DoNotOptimize(o.data());
    benchmark::ClobberMemory();
    state.SetIterationTime(seconds_since(t0));
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * n * 8));  // read + write
}

// Collects the median of every benchmark for the summary table.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs) {
      if (r.error_occurred) {
        errors[r.run_name.function_name] = r.error_message;
        continue;
      }
      if (r.run_type != Run::RT_Aggregate || r.aggregate_name != "median") continue;
      auto it = r.counters.find("bytes_per_second");
      Result res;
      res.seconds = r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
      res.gbps = it != r.counters.end() ? it->second.value / 1e9 : 0;
      auto flops = r.counters.find("flops");
      res.gflops = flops != r.counters.end() ? flops->second.value / 1e9 : 0;
      auto share = r.counters.find("enqueue_share");
      res.share = share != r.counters.end() ? share->second.value : -1;
      results[r.run_name.function_name] = res;
    }
  }
  struct Result {
    double seconds = 0, gbps = 0, share = -1, gflops = 0;
  };
  std::map<std::string, Result> results;
  std::map<std::string, std::string> errors;
};

}  // namespace

int main(int argc, char** argv) {
  const bool small = std::getenv("UMWELT_BENCH_SMALL") != nullptr;
  std::vector<std::int64_t> sizes = {1 << 24};
  if (!small) sizes.push_back(std::int64_t(1) << 28);
  const auto devs = bench::devices();
  auto configure = [](benchmark::internal::Benchmark* b) {
    b->UseManualTime()->Unit(benchmark::kNanosecond)->Repetitions(5)->ReportAggregatesOnly(true)->MinTime(0.05);
  };
  for (auto n : sizes) {
    configure(benchmark::RegisterBenchmark(("peer/memcpy/" + std::to_string(n)).c_str(), peer_memcpy)->Arg(n));
    configure(benchmark::RegisterBenchmark(("peer/transform_add/" + std::to_string(n)).c_str(), peer_transform_add)->Arg(n));
    configure(benchmark::RegisterBenchmark(("peer/accumulate/" + std::to_string(n)).c_str(), peer_accumulate)->Arg(n));
    for (const auto& d : devs) {
      configure(benchmark::RegisterBenchmark(("add/" + d.label + "/" + std::to_string(n)).c_str(), add_on_device, d)->Arg(n));
      configure(benchmark::RegisterBenchmark(("sum/" + d.label + "/" + std::to_string(n)).c_str(), sum_on_device, d)->Arg(n));
    }
  }
  for (const auto& d : devs) {
    benchmark::RegisterBenchmark(("dispatch_roundtrip/" + d.label).c_str(), dispatch_roundtrip, d)
        ->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true)->MinTime(0.05);
    configure(benchmark::RegisterBenchmark(("dispatch_queued/" + d.label).c_str(), dispatch_queued, d));
  }
  for (const auto& g : kGemmShapes) {
    const std::string key = shape_key(g);
    configure(benchmark::RegisterBenchmark(("gemm/peer_openblas/" + key).c_str(), peer_openblas_gemm, g));
#if UMWELT_BENCH_EIGEN
    configure(benchmark::RegisterBenchmark(("gemm/peer_eigen_1thread/" + key).c_str(), peer_eigen_gemm, g));
#endif
    for (const auto& d : devs)
      if (g.devices || d.options.backend == "cpu")
        configure(benchmark::RegisterBenchmark(("gemm/" + d.label + "/" + key).c_str(), gemm_on_device, d, g));
  }
  benchmark::Initialize(&argc, argv);
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  std::printf("\n== umwelt kernel throughput (medians of 5), machine: %s, %u hardware threads ==\n", bench::cpu_name().c_str(),
              std::thread::hardware_concurrency());
  std::printf("peers: std::transform / std::accumulate = plain single-threaded loop; memcpy counts read+write bytes\n");
  auto get = [&](const std::string& k) -> const SummaryReporter::Result* {
    auto it = reporter.results.find(k);
    return it == reporter.results.end() ? nullptr : &it->second;
  };
  std::printf("%-30s %-10s %10s %12s %12s\n", "kernel/backend", "elements", "GB/s", "x plain loop", "x memcpy");
  for (auto n : sizes) {
    const std::string ns = std::to_string(n);
    const auto* mc = get("peer/memcpy/" + ns);
    const auto* tr = get("peer/transform_add/" + ns);
    const auto* ac = get("peer/accumulate/" + ns);
    auto row = [&](const std::string& name, const SummaryReporter::Result* r, const SummaryReporter::Result* peer) {
      if (!r) {
        auto e = reporter.errors.find(name + "/" + ns);
        std::printf("%-30s %-10s %s\n", name.c_str(), ns.c_str(),
                    e != reporter.errors.end() ? e->second.substr(0, 120).c_str() : "not run");
        return;
      }
      std::printf("%-30s %-10s %10.2f %12.2f %12.2f\n", name.c_str(), ns.c_str(), r->gbps,
                  peer && peer->gbps > 0 ? r->gbps / peer->gbps : 0.0, mc && mc->gbps > 0 ? r->gbps / mc->gbps : 0.0);
    };
    row("peer/memcpy", mc, mc);
    row("peer/transform_add", tr, tr);
    row("peer/accumulate", ac, ac);
    for (const auto& d : devs) row("add/" + d.label, get("add/" + d.label + "/" + ns), tr);
    for (const auto& d : devs) row("sum/" + d.label, get("sum/" + d.label + "/" + ns), ac);
  }
  std::printf("\n%-30s %14s %16s %14s\n", "dispatch latency/backend", "round trip us", "queued us/disp", "enqueue share");
  for (const auto& d : devs) {
    const auto* rt = get("dispatch_roundtrip/" + d.label);
    const auto* q = get("dispatch_queued/" + d.label);
    std::printf("%-30s %14.1f %16.2f %14.2f   %s\n", d.label.c_str(), rt ? rt->seconds * 1e6 : 0.0,
                q ? q->seconds * 1e6 / kQueued : 0.0, q ? q->share : 0.0, d.info.name.c_str());
  }
  std::printf("\n== gemm GFLOP/s (medians of 5, per %s second); peer: %s ==\n", gemm_cpu_time() ? "process CPU" : "wall",
              openblas().sgemm ? openblas().config.c_str() : "OpenBLAS not found");
  std::printf("%-22s %-52s %-26s %10s %12s\n", "M x N x K", "shape", "backend", "GFLOP/s", "x OpenBLAS");
  for (const auto& g : kGemmShapes) {
    const std::string key = shape_key(g);
    const auto* peer = get("gemm/peer_openblas/" + key);
    std::vector<std::string> rows = {"peer_openblas"};
#if UMWELT_BENCH_EIGEN
    rows.push_back("peer_eigen_1thread");
#endif
    for (const auto& d : devs) rows.push_back(d.label);
    for (const auto& label : rows) {
      const auto* r = get("gemm/" + label + "/" + key);
      if (!r) continue;
      std::printf("%-22s %-52s %-26s %10.1f %12.2f\n", key.c_str(), g.what, label.c_str(), r->gflops,
                  peer && peer->gflops > 0 ? r->gflops / peer->gflops : 0.0);
    }
  }
  benchmark::Shutdown();
  return 0;
}
