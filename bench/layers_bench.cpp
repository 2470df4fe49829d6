// The small layer kernels of the 3-D CNNs (pool3d, softmax, occupancy_input)
// on every backend, each next to a plain single-threaded C++ loop computing
// the same thing in the same run. Prints medians and the ratio to the loop.
//
//   build/bench/umwelt_bench_layers
//   build/bench/umwelt_bench_layers --benchmark_filter=maxpool   # one kernel
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <thread>

#include "umwelt/umwelt.hpp"

namespace {
using namespace umwelt;
using Clock = std::chrono::steady_clock;

struct Device {
  std::string label;
  ContextOptions options;
  std::string name;
};

std::vector<Device> devices() {
  std::vector<Device> out;
  for (const auto& r : discover_devices())
    for (const auto& d : r.devices) {
      ContextOptions o;
      o.backend = std::string(to_string(r.backend));
      o.device_index = d.index;
      out.push_back({o.backend + "_" + std::to_string(d.index), o, d.name});
    }
  return out;
}

Context& context(const Device& d) {
  static std::map<std::string, std::unique_ptr<Context>> contexts;
  auto& slot = contexts[d.label];
  if (!slot) slot = std::make_unique<Context>(d.options);
  return *slot;
}

// One layer shape: the device call (set up once per device) and the plain loop.
struct Case {
  std::string name;   // "maxpool3d VoxNet [32,32,12^3] P(2)"
  std::size_t bytes;  // input + output bytes, for GB/s
  // Allocates on ctx and returns the call to time.
  std::function<std::function<void()>(Context&)> device;
  std::function<void()> peer;
};

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void run_device(benchmark::State& state, const Case* c, Device d) {
  try {
    Context& ctx = context(d);
    auto call = c->device(ctx);
    call();
    ctx.finish();
    for (auto _ : state) {
      const auto t0 = Clock::now();
      call();
      ctx.finish();
      state.SetIterationTime(seconds_since(t0));
    }
  } catch (const Error& e) {
    state.SkipWithError(e.what());
  }
}

void run_peer(benchmark::State& state, const Case* c) {
  for (auto _ : state) {
    const auto t0 = Clock::now();
    c->peer();
    benchmark::ClobberMemory();
    state.SetIterationTime(seconds_since(t0));
  }
}

// ---- plain loops ----------------------------------------------------------------
// Max pooling with cubic window k, stride k, no padding, NCDHW.
void loop_maxpool(const std::vector<float>& x, std::vector<float>& y, std::size_t nc, std::size_t d, std::size_t k) {
  const std::size_t o = (d - k) / k + 1;
  for (std::size_t c = 0; c < nc; ++c)
    for (std::size_t z = 0; z < o; ++z)
      for (std::size_t v = 0; v < o; ++v)
        for (std::size_t u = 0; u < o; ++u) {
          float m = -INFINITY;
          for (std::size_t a = 0; a < k; ++a)
            for (std::size_t b = 0; b < k; ++b)
              for (std::size_t e = 0; e < k; ++e)
                m = std::max(m, x[((c * d + z * k + a) * d + v * k + b) * d + u * k + e]);
          y[((c * o + z) * o + v) * o + u] = m;
        }
}

// Softmax along the middle axis of [outer, len, inner].
void loop_softmax(const std::vector<float>& x, std::vector<float>& y, std::size_t outer, std::size_t len,
                  std::size_t inner) {
  for (std::size_t o = 0; o < outer; ++o)
    for (std::size_t i = 0; i < inner; ++i) {
      const float* p = x.data() + o * len * inner + i;
      float* q = y.data() + o * len * inner + i;
      float m = -INFINITY, s = 0;
      for (std::size_t j = 0; j < len; ++j) m = std::max(m, p[j * inner]);
      for (std::size_t j = 0; j < len; ++j) s += std::exp(p[j * inner] - m);
      for (std::size_t j = 0; j < len; ++j) q[j * inner] = std::exp(p[j * inner] - m) / s;
    }
}

std::vector<Case> cases() {
  std::vector<Case> out;
  auto maxpool = [&](std::string name, std::size_t n, std::size_t c, std::size_t d, std::uint32_t k) {
    auto x = std::make_shared<std::vector<float>>(n * c * d * d * d, 1.f);
    const std::size_t o = (d - k) / k + 1;
    auto y = std::make_shared<std::vector<float>>(n * c * o * o * o);
    for (std::size_t i = 0; i < x->size(); ++i) (*x)[i] = float(i % 97);
    Case cs{name, (x->size() + y->size()) * 4, nullptr, nullptr};
    cs.device = [=](Context& ctx) -> std::function<void()> {
      Tensor tx = ctx.tensor(DType::f32, {n, c, d, d, d}), ty = ctx.tensor(DType::f32, {n, c, o, o, o});
      tx.upload(*x);
      ops::Pool3dOptions opt;
      opt.kernel = opt.stride = {k, k, k};
      return [&ctx, tx, ty, opt] { ops::maxpool3d(ctx, tx, ty, opt); };
    };
    cs.peer = [=] { loop_maxpool(*x, *y, n * c, d, k); };
    out.push_back(cs);
  };
  maxpool("maxpool3d VoxNet [32,32,12^3] P(2)", 32, 32, 12, 2);
  maxpool("maxpool3d LZ1 [1,64,26^3] P(4)", 1, 64, 26, 4);
  maxpool("maxpool3d LZ2 [1,32,26^3] P(2)", 1, 32, 26, 2);

  auto softmax = [&](std::string name, std::size_t outer, std::size_t len, std::size_t inner) {
    auto x = std::make_shared<std::vector<float>>(outer * len * inner);
    auto y = std::make_shared<std::vector<float>>(x->size());
    for (std::size_t i = 0; i < x->size(); ++i) (*x)[i] = float(i % 13) * 0.5f;
    Case cs{name, x->size() * 8, nullptr, nullptr};
    cs.device = [=](Context& ctx) -> std::function<void()> {
      Tensor tx = ctx.tensor(DType::f32, {outer, len, inner}), ty = ctx.tensor(DType::f32, {outer, len, inner});
      tx.upload(*x);
      return [&ctx, tx, ty] { ops::softmax(ctx, tx, ty, 1); };
    };
    cs.peer = [=] { loop_softmax(*x, *y, outer, len, inner); };
    out.push_back(cs);
  };
  softmax("softmax LZ per voxel [8,2,26^3] axis 1", 8, 2, 26 * 26 * 26);
  softmax("softmax flattened [1,2^20]", 1, 1 << 20, 1);
  softmax("softmax class scores [4096,10]", 4096, 10, 1);

  {
    // 32 overlapping density patches of 32^3 from a [64, 256, 256] hit/pass grid,
    // patch b starting at x = 7 b (a sliding window), as one [32, 32, 32, 32] view.
    const std::size_t D = 64, H = 256, W = 256, B = 32, P = 32;
    auto h = std::make_shared<std::vector<std::uint32_t>>(D * H * W), p = std::make_shared<std::vector<std::uint32_t>>(D * H * W);
    for (std::size_t i = 0; i < h->size(); ++i) {
      (*h)[i] = std::uint32_t(i % 5);
      (*p)[i] = std::uint32_t(i % 7);
    }
    auto y = std::make_shared<std::vector<float>>(B * P * P * P);
    Case cs{"occupancy_input density 32 x 32^3 patches", B * P * P * P * 12, nullptr, nullptr};
    cs.device = [=](Context& ctx) -> std::function<void()> {
      Tensor th = ctx.tensor(DType::u32, {D, H, W}), tp = ctx.tensor(DType::u32, {D, H, W});
      th.upload(*h);
      tp.upload(*p);
      const Shape view = {B, P, P, P};
      Tensor hv(th.buffer(), DType::u32, view, {7, H * W, W, 1}, 0), pv(tp.buffer(), DType::u32, view, {7, H * W, W, 1}, 0);
      Tensor input = ctx.tensor(DType::f32, view);
      return [&ctx, hv, pv, input] { ops::occupancy_input(ctx, ops::OccupancyModel::density, hv, pv, input); };
    };
    cs.peer = [=] {
      float* o = y->data();
      for (std::size_t b = 0; b < B; ++b)
        for (std::size_t z = 0; z < P; ++z)
          for (std::size_t v = 0; v < P; ++v)
            for (std::size_t u = 0; u < P; ++u) {
              const std::size_t at = (z * H + v) * W + b * 7 + u;
              const float mu = (1.f + float((*h)[at])) / (2.f + float((*h)[at]) + float((*p)[at]));
              *o++ = (mu - 0.5f) * 2.f;
            }
    };
    out.push_back(cs);
  }
  return out;
}

class Summary : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs) {
      if (r.error_occurred) errors[r.run_name.function_name] = r.error_message;
      else if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median")
        seconds[r.run_name.function_name] = r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
    }
  }
  std::map<std::string, double> seconds;
  std::map<std::string, std::string> errors;
};

}  // namespace

int main(int argc, char** argv) {
  static const std::vector<Case> all = cases();
  const auto devs = devices();
  auto configure = [](benchmark::internal::Benchmark* b) {
    b->UseManualTime()->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true)->MinTime(0.05);
  };
  for (const auto& c : all) {
    configure(benchmark::RegisterBenchmark((c.name + " | peer loop").c_str(), run_peer, &c));
    for (const auto& d : devs) configure(benchmark::RegisterBenchmark((c.name + " | " + d.label).c_str(), run_device, &c, d));
  }
  benchmark::Initialize(&argc, argv);
  Summary summary;
  benchmark::RunSpecifiedBenchmarks(&summary);

  std::printf("\n== umwelt layer kernels (medians of 5), %u hardware threads ==\n", std::thread::hardware_concurrency());
  std::printf("peer: a plain single-threaded C++ loop computing the same result; 'x loop' = loop time / kernel time\n");
  std::printf("%-44s %-10s %12s %8s %8s\n", "layer", "backend", "us", "GB/s", "x loop");
  for (const auto& c : all) {
    auto it = summary.seconds.find(c.name + " | peer loop");
    if (it == summary.seconds.end()) continue;
    const double peer = it->second;
    std::printf("%-44s %-10s %12.1f %8.2f %8.2f\n", c.name.c_str(), "loop", peer * 1e6, c.bytes / peer / 1e9, 1.0);
    for (const auto& d : devs) {
      auto r = summary.seconds.find(c.name + " | " + d.label);
      if (r == summary.seconds.end()) {
        std::printf("%-44s %-10s %s\n", c.name.c_str(), d.label.c_str(), "not run");
        continue;
      }
      std::printf("%-44s %-10s %12.1f %8.2f %8.2f   %s\n", c.name.c_str(), d.label.c_str(), r->second * 1e6,
                  c.bytes / r->second / 1e9, peer / r->second, d.name.c_str());
    }
  }
  benchmark::Shutdown();
  return 0;
}
