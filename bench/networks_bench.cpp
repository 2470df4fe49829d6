// VoxNet, VoxNet-LZ1 and VoxNet-LZ2 forward latency (thesis 4.4.1-4.4.3) at batch 1 and
// 100 — the 10 x 10 grid of landing-zone patches — on every backend, against PyTorch in
// the same run: tools/bench_torch.py (Debian's torch 1.13, the faster of eager and
// TorchScript freeze + optimize_for_inference, OpenBLAS, the same thread count and the
// same glibc malloc settings as this process) runs as a child process first, then
// umwelt's runs. The models are the ONNX files tools/voxnet.py writes into the build
// tree (same seeded weights as the peer), imported by host/onnx.
//
// Then VoxNet on occupancy grids already on the device (hit and pass counts,
// the density input), two ways in alternation: voxnet::Classifier::classify on the
// grids (input prepared and fed to the network on the device, only the [N, K]
// probabilities downloaded) against the host round trip it replaces (prepare on
// the device, download the input, upload it again in the host run): batch 1 on
// every backend, batch 100 on cpu.
//
//   build/bench/umwelt_bench_networks                      # every backend, batch 1 and 100
//   UMWELT_THREADS=N ...                                   # threads of both (default 2)
//   UMWELT_BENCH_SMALL=1 ...                               # batch 1 only
//   UMWELT_BENCH_MAX_SECONDS=S ...  # skip a batch whose estimated run exceeds S s (default 30)
//   UMWELT_BENCH_NO_PEER=1 ...                             # umwelt only
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "support.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/umwelt.hpp"
#include "umwelt/voxnet/classifier.hpp"

namespace {
using namespace umwelt;
using bench::context;
using bench::Device;
using bench::median;
using Clock = std::chrono::steady_clock;

const char* const kModels[] = {"voxnet", "lz1", "lz2"};
const std::string kDir = UMWELT_VOXNET_DIR;



double max_seconds() {
  const char* e = std::getenv("UMWELT_BENCH_MAX_SECONDS");
  return e && std::atof(e) > 0 ? std::atof(e) : 30.0;
}

std::map<std::string, std::vector<double>>& times() {
  static std::map<std::string, std::vector<double>> t;
  return t;
}
std::map<std::string, std::string>& notes() {
  static std::map<std::string, std::string> n;
  return n;
}
std::string key(const std::string& who, const std::string& model, std::size_t n) {
  return who + "/" + model + "/N" + std::to_string(n);
}

// ---- the peer ---------------------------------------------------------------------
struct PeerResult {
  double ms = 0;
  std::string mode;
};

// The value of "field": in a JSON line (the peer's own flat format).
std::string json_field(const std::string& line, const std::string& field) {
  const std::string tag = "\"" + field + "\": ";
  auto p = line.find(tag);
  if (p == std::string::npos) return "";
  p += tag.size();
  if (line[p] == '"') return line.substr(p + 1, line.find('"', p + 1) - p - 1);
  return line.substr(p, line.find_first_of(",}", p) - p);
}

std::map<std::string, PeerResult> run_peer(int threads, const std::vector<std::size_t>& batches, std::string& config) {
  std::map<std::string, PeerResult> out;
  std::string list;
  for (auto b : batches) {
    if (!list.empty()) list += ",";
    list += std::to_string(b);
  }
  const std::string cmd = std::string(UMWELT_PYTHON) + " " + UMWELT_SOURCE_DIR + "/tools/bench_torch.py --threads " +
                          std::to_string(threads) + " --batches " + list + " 2>/dev/null";
  std::fprintf(stderr, "networks bench: running the peer: %s\n", cmd.c_str());
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[8192];
  while (std::fgets(buf, sizeof buf, p)) {
    const std::string line = buf;
    const std::string type = json_field(line, "type");
    if (type == "config") config = line.substr(0, line.find_last_not_of("\n") + 1);
    if (type != "best") continue;
    const std::size_t n = std::strtoul(json_field(line, "batch").c_str(), nullptr, 10);
    out[key("torch", json_field(line, "model"), n)] = {std::atof(json_field(line, "median_ms").c_str()),
                                                      json_field(line, "mode")};
  }
  pclose(p);
  return out;
}

// ---- umwelt -----------------------------------------------------------------------



struct Memory {
  std::uint64_t weights = 0, arena = 0;
  std::size_t sub_batch = 0;
};
std::map<std::string, Memory>& memory() {
  static std::map<std::string, Memory> m;
  return m;
}

nn::HostTensor random_input(std::size_t n) {
  nn::HostTensor t{{n, 1, 32, 32, 32}, std::vector<float>(n * 32 * 32 * 32)};
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (float& v : t.data) v = u(rng);
  return t;
}

void run_network(benchmark::State& state, Device d, std::string model, std::size_t n) {
  const std::string k = key(d.label, model, n);
  try {
    Context& ctx = context(d);
    voxnet::Classifier c(ctx, onnx::load_model(kDir + "/" + model + ".opset13.onnx").graph);
    const nn::HostTensor one = random_input(1), x = random_input(n);
    c.classify(one);  // builds the arena, warms caches
    const auto t0 = Clock::now();
    c.classify(one);
    const double estimate = std::chrono::duration<double>(Clock::now() - t0).count() * double(n);
    if (n > 1 && estimate > max_seconds()) {
      char why[160];
      std::snprintf(why, sizeof why, "skipped: about %.0f s per run (batch-1 time x %zu) exceeds %.0f s "
                    "(UMWELT_BENCH_MAX_SECONDS)", estimate, n, max_seconds());
      notes()[k] = why;
      state.SkipWithError(why);
      return;
    }
    c.classify(x);  // the arena for this batch
    for (auto _ : state) {
      const auto s0 = Clock::now();
      const nn::HostTensor y = c.classify(x);
      benchmark::DoNotOptimize(y.data.data());
      const double s = std::chrono::duration<double>(Clock::now() - s0).count();
      state.SetIterationTime(s);
      times()[k].push_back(s);
    }
    const std::size_t sub = c.network().sub_batch(n);
    memory()[k] = {c.weight_bytes(), c.activation_bytes(sub), sub};
  } catch (const Error& e) {
    notes()[k] = std::string("failed: ") + e.what();
    state.SkipWithError(e.what());
  }
}

// ---- device grids against the host round trip ------------------------------------
struct GridTimes {
  std::vector<double> device, round_trip;
  std::string note;
};
std::map<std::string, GridTimes>& grid_times() {
  static std::map<std::string, GridTimes> t;
  return t;
}

void run_grid(benchmark::State& state, Device d, std::size_t n) {
  const std::string k = key(d.label, "grid", n);
  try {
    Context& ctx = context(d);
    voxnet::Classifier c(ctx, onnx::load_model(kDir + "/voxnet.opset13.onnx").graph);
    const std::size_t s = c.patch_size(), count = n * s * s * s;
    std::vector<std::uint32_t> hits(count), passes(count);
    std::mt19937 rng(3);
    for (std::size_t i = 0; i < count; ++i) {
      hits[i] = rng() % 4;
      passes[i] = rng() % 6;
    }
    Tensor th = ctx.tensor(DType::u32, {n, s, s, s}), tp = ctx.tensor(DType::u32, {n, s, s, s});
    th.upload(hits);
    tp.upload(passes);
    Tensor prepared = ctx.tensor(DType::f32, {n, s, s, s});
    auto round_trip = [&] {  // what classify(grid) did before it ran on the device
      ops::occupancy_input(ctx, ops::OccupancyModel::density, th, tp, prepared);
      return c.classify(nn::HostTensor{{n, 1, s, s, s}, prepared.download<float>()});
    };
    auto on_device = [&] { return c.classify(ops::OccupancyModel::density, th, tp); };
    // Warm both (arenas, caches); the same probabilities either way.
    if (round_trip().data != on_device().data) throw Error(ErrorCode::device_error, "the two paths disagree");
    const int rounds = n == 1 ? (d.info.software ? 5 : 25) : 3;
    for (auto _ : state) {
      GridTimes& t = grid_times()[k];
      for (int r = 0; r < rounds; ++r) {
        auto t0 = Clock::now();
        benchmark::DoNotOptimize(round_trip().data.data());
        t.round_trip.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
        t0 = Clock::now();
        benchmark::DoNotOptimize(on_device().data.data());
        t.device.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      }
      state.SetIterationTime(median(t.device));
    }
  } catch (const Error& e) {
    grid_times()[k].note = std::string("failed: ") + e.what();
    state.SkipWithError(e.what());
  }
}

std::string mib(std::uint64_t b) {
  char s[32];
  std::snprintf(s, sizeof s, "%.1f", double(b) / (1 << 20));
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  // The same glibc settings the peer runs with (tools/bench_torch.py): keep freed memory.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 1 << 30);
  const int threads = bench::threads_from_env(2);
  std::vector<std::size_t> batches = {1};
  if (!std::getenv("UMWELT_BENCH_SMALL")) batches.push_back(100);

  std::string peer_config = "(not run: UMWELT_BENCH_NO_PEER)";
  std::map<std::string, PeerResult> peer;
  if (!std::getenv("UMWELT_BENCH_NO_PEER")) peer = run_peer(threads, batches, peer_config);

  const auto devs = bench::devices(threads);
  for (auto n : batches)
    for (const char* m : kModels)
      for (const auto& d : devs) {
        auto* b = benchmark::RegisterBenchmark(key(d.label, m, n).c_str(), run_network, d, std::string(m), n);
        b->UseManualTime()->Unit(benchmark::kMillisecond);
        if (n == 1 && !d.info.software)
          b->MinTime(0.2)->Repetitions(5)->ReportAggregatesOnly(true);
        else
          b->Iterations(1)->Repetitions(d.info.software ? 1 : 3)->ReportAggregatesOnly(true);
      }
  for (auto n : batches)
    for (const auto& d : devs) {
      if (n > 1 && d.options.backend != "cpu") continue;  // batch 100 on PoCL / lavapipe: minutes, not the point
      auto* b = benchmark::RegisterBenchmark(key(d.label, "grid", n).c_str(), run_grid, d, n);
      b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
    }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  std::printf("\n== VoxNet / VoxNet-LZ1 / VoxNet-LZ2 forward, input [N,1,32,32,32] f32 (thesis 4.4.1-4.4.3) ==\n");
  for (const auto& d : devs) std::printf("backend %s: %s (%s)\n", d.label.c_str(), d.info.name.c_str(), d.info.driver.c_str());
  std::printf("threads: %d for umwelt cpu and for the peer\npeer: %s\n", threads, peer_config.c_str());
  std::printf("thesis reference (4.4.2): < 5 ms per patch on a GTX 580\n");
  std::printf("times: medians (batch 1: 5 runs of >= 0.2 s; batch 100: 3 runs, 1 on PoCL/lavapipe); one run =\n"
              "upload the batch, every layer, download the probabilities\n\n");
  std::printf("%-7s %5s %-9s %11s %10s %12s %11s %10s %8s\n", "network", "batch", "backend", "ms", "ms/patch",
              "umwelt/torch", "weights MiB", "arena MiB", "sub-batch");
  for (auto n : batches)
    for (const char* m : kModels) {
      const auto pit = peer.find(key("torch", m, n));
      const double peer_ms = pit == peer.end() ? 0 : pit->second.ms;
      if (peer_ms > 0)  // the peer's mode: eager or torchscript, whichever was faster
        std::printf("%-7s %5zu %-9.9s %11.2f %10.3f %12s %11s %10s %8s\n", m, n, pit->second.mode.c_str(), peer_ms,
                    peer_ms / double(n), "(peer)", "", "", "");
      for (const auto& d : devs) {
        const std::string k = key(d.label, m, n);
        const auto it = times().find(k);
        if (it == times().end() || it->second.empty()) {
          const auto note = notes().find(k);
          if (note != notes().end()) std::printf("%-7s %5zu %-9s %s\n", m, n, d.label.c_str(), note->second.substr(0, 100).c_str());
          continue;
        }
        const double ms = median(it->second) * 1e3;
        const Memory& mem = memory()[k];
        char ratio[32] = "-";
        if (peer_ms > 0) std::snprintf(ratio, sizeof ratio, "%.2f", ms / peer_ms);
        std::printf("%-7s %5zu %-9s %11.2f %10.3f %12s %11s %10s %8zu\n", m, n, d.label.c_str(), ms, ms / double(n), ratio,
                    mib(mem.weights).c_str(), mib(mem.arena).c_str(), mem.sub_batch);
      }
    }
  std::printf("\numwelt/torch: ratio of median times, < 1 means umwelt is faster (goal on cpu: <= 0.67).\n"
              "arena: the planned activation bytes of one sub-batch (liveness-based reuse).\n");

  std::printf("\n== VoxNet on device occupancy grids [N,32,32,32] (u32 hits + passes, density input) ==\n"
              "device: Classifier::classify(grid) (input prepared and fed on the device, [N,10] downloaded)\n"
              "round trip: prepare on the device, download [N,1,32,32,32], Network::run(host) uploads it again\n"
              "times: medians of alternating runs (batch 1: 25, 5 on PoCL/lavapipe; batch 100: 3)\nmachine: %s, %d threads\n\n",
              bench::cpu_name().c_str(), threads);
  std::printf("%5s %-9s %14s %14s %16s\n", "batch", "backend", "round trip ms", "device ms", "round trip/device");
  for (auto n : batches)
    for (const auto& d : devs) {
      const auto it = grid_times().find(key(d.label, "grid", n));
      if (it == grid_times().end()) continue;
      if (it->second.device.empty()) {
        std::printf("%5zu %-9s %s\n", n, d.label.c_str(), it->second.note.substr(0, 100).c_str());
        continue;
      }
      const double rt = median(it->second.round_trip) * 1e3, dev = median(it->second.device) * 1e3;
      std::printf("%5zu %-9s %14.3f %14.3f %16.3f\n", n, d.label.c_str(), rt, dev, rt / dev);
    }
  std::printf("round trip/device > 1: the device path is faster.\n");
  benchmark::Shutdown();
  return 0;
}
