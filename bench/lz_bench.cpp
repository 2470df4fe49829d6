// The real-time landing-zone detector (thesis 4.4.2, lz::AreaDetector) per backend:
// a full re-evaluation of the 10 x 10 m area's 100 patches (windows cut from the
// grid on the device, occupancy input, VoxNet-LZ2 at batch 100) and an incremental
// scan (3000 rays cast, only the patches whose windows they crossed classified),
// against PyTorch's forward of the same network at batch 100 in the same run
// (tools/bench_torch.py --models lz2: the same architecture; the weights do not
// change the work). The scans are synthetic: 3000 rays from a sensor 20 m out
// and 10 m up onto a noisy ground with a few boxes, each scan over one strip of
// the area, as a nodding scanner sweeps it.
//
//   build/bench/umwelt_bench_lz [MODEL.onnx]     # default: the seeded lz2 of tools/voxnet.py
//   UMWELT_THREADS=N ...                         # threads of umwelt and the peer (default 2)
//   UMWELT_BENCH_NO_PEER=1 ...                   # umwelt only
//   UMWELT_BENCH_ONLY=cpu ...                    # one backend
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "support.hpp"
#include "umwelt/lz/detector.hpp"
#include "umwelt/onnx/import.hpp"

namespace {
using namespace umwelt;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Scan k of the synthetic approach: 3000 rays onto the strip y in [k mod 10, +1) m.
void scan(int k, std::vector<double>& pts, std::vector<double>& org) {
  std::mt19937_64 rng(1000 + k);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.02);
  pts.clear(), org.clear();
  const double strip = -5 + (k % 10);
  for (int r = 0; r < 3000; ++r) {
    const double x = -5 + 10 * u(rng), y = strip + u(rng);
    const bool box = std::fmod(std::abs(x * 0.37 + y * 0.61), 1.9) < 0.2;  // a few box tops
    pts.insert(pts.end(), {x, y, (box ? 0.25 : 0.0) + noise(rng)});
    org.insert(org.end(), {-20.0, 0.1 * k, 10.0});
  }
}

// tools/bench_torch.py's median ms for lz2 at batch 100 (the faster mode), or -1.
double torch_peer(int threads, std::string& config) {
  const std::string cmd = std::string(UMWELT_PYTHON) + " " + UMWELT_SOURCE_DIR +
                          "/tools/bench_torch.py --models lz2 --batches 100 --threads " + std::to_string(threads) +
                          " 2>/dev/null";
  std::fprintf(stderr, "lz bench: running the peer: %s\n", cmd.c_str());
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  double best = -1;
  char buf[8192];
  while (std::fgets(buf, sizeof buf, p)) {
    const std::string line = buf;
    if (line.find("\"type\": \"config\"") != std::string::npos) config = line.substr(0, line.size() - 1);
    if (line.find("\"type\": \"best\"") == std::string::npos) continue;
    const auto at = line.find("\"median_ms\": ");
    if (at != std::string::npos) best = std::atof(line.c_str() + at + 13);
  }
  pclose(p);
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string model = argc > 1 ? argv[1] : std::string(UMWELT_VOXNET_DIR) + "/lz2.opset13.onnx";
  const int threads = bench::threads_from_env(2);
  setvbuf(stdout, nullptr, _IOLBF, 0);
  const char* only = std::getenv("UMWELT_BENCH_ONLY");
  // The same glibc settings the peer runs with (tools/bench_torch.py): keep freed memory.
  mallopt(M_MMAP_THRESHOLD, 1 << 30), mallopt(M_TRIM_THRESHOLD, 1 << 30), mallopt(M_TOP_PAD, 1 << 30);
  std::string config;
  const double peer = std::getenv("UMWELT_BENCH_NO_PEER") ? -1 : torch_peer(threads, config);
  std::printf("lz bench: %s, %d threads; model %s; area 10 x 10 m, 100 patches of 1 m, windows 32^3 of 0.05 m\n",
              bench::cpu_name().c_str(), threads, model.c_str());
  if (!config.empty()) std::printf("peer: %s\n", config.c_str());
  std::printf("%-10s %-40s %14s %14s %14s %14s %12s\n", "backend", "device", "full 100 ms", "per patch ms",
              "scan cast ms", "scan class. ms", "vs torch");
  std::vector<double> pts, org;
  for (const bench::Device& d : bench::devices(threads)) {
    if (only && d.options.backend != only) continue;
    Context& ctx = bench::context(d);
    lz::AreaDetector det(ctx, onnx::load_model(model).graph, lz::DetectorOptions{});
    // Warm: every patch seen, the batch-100 plan made.
    for (int k = 0; k < 3; ++k) scan(k, pts, org), det.insert_scan(pts, org);
    det.evaluate_all();
    std::vector<double> full, cast, classify;
    for (int r = 0; r < 5; ++r) {
      const auto t0 = Clock::now();
      det.evaluate_all();
      full.push_back(ms_since(t0));
    }
    for (int k = 3; k < 8; ++k) {
      scan(k, pts, org);
      const lz::AreaDetector::ScanReport s = det.insert_scan(pts, org);
      cast.push_back(s.cast_ms), classify.push_back(s.classify_ms);
    }
    const double f = bench::median(full);
    char ratio[32] = "-";
    if (peer > 0) std::snprintf(ratio, sizeof ratio, "%.2fx", peer / f);
    std::printf("%-10s %-40.40s %14.1f %14.2f %14.2f %14.1f %12s\n", d.label.c_str(), d.info.name.c_str(), f, f / 100,
                bench::median(cast), bench::median(classify), ratio);
  }
  if (peer > 0) std::printf("torch lz2 forward at batch 100: %.1f ms (ratio = torch ms / umwelt full re-evaluation ms)\n", peer);
  else std::printf("torch peer: not run (UMWELT_BENCH_NO_PEER, or tools/bench_torch.py failed)\n");
  return 0;
}
