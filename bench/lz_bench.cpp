// The real-time landing-zone detector (thesis 4.4.2, lz::AreaDetector) per backend:
// a full re-evaluation of the 10 x 10 m area's 100 patches (windows cut from the
// grid on the device, occupancy input, VoxNet-LZ2 at batch 100) and an incremental
// scan (3000 rays cast, only the patches whose windows they crossed classified),
// against two peers in the same run, both forwards of the same network at batch 100
// with the same threads: PyTorch (tools/bench_torch.py: the architecture the model's
// file name says, voxnet, lz1 or else lz2, with its seeded weights; the weights do not
// change the work), and ONNX Runtime and OpenVINO (f32) on the same ONNX file
// (tools/bench_onnx.py, from build/bench-venv, which bench/setup-peers makes;
// skipped, saying so, without it).
// The scans are synthetic: 3000 rays from a sensor 20 m out
// and 10 m up onto a noisy ground with a few boxes, each scan over one strip of
// the area, as a nodding scanner sweeps it.
//
//   build/bench/umwelt_bench_lz [MODEL.onnx]     # default: the seeded lz2 of tools/voxnet.py
//   UMWELT_THREADS=N ...                         # threads of umwelt and the peer (default 2)
//   UMWELT_BENCH_NO_PEER=1 ...                   # umwelt only
//   UMWELT_BENCH_ONLY=cpu ...                    # one backend
#include <malloc.h>
#include <unistd.h>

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

}  // namespace

int main(int argc, char** argv) {
  const std::string model = argc > 1 ? argv[1] : std::string(UMWELT_VOXNET_DIR) + "/lz2.opset13.onnx";
  const int threads = bench::threads_from_env(2);
  setvbuf(stdout, nullptr, _IOLBF, 0);
  const char* only = std::getenv("UMWELT_BENCH_ONLY");
  // The same glibc settings the peer runs with (tools/bench_torch.py): keep freed memory.
  mallopt(M_MMAP_THRESHOLD, 1 << 30), mallopt(M_TRIM_THRESHOLD, 1 << 30), mallopt(M_TOP_PAD, 1 << 30);
  const std::string base = model.substr(model.find_last_of('/') + 1);
  const std::string arch = base.rfind("voxnet", 0) == 0 ? "voxnet" : base.rfind("lz1", 0) == 0 ? "lz1" : "lz2";
  std::string torch_config, ort_config, ov_config;
  double torch_ms = -1, ort_ms = -1, ov_ms = -1;
  if (!std::getenv("UMWELT_BENCH_NO_PEER")) {
    torch_ms = bench::run_peer(std::string(UMWELT_PYTHON) + " " + UMWELT_SOURCE_DIR + "/tools/bench_torch.py --models " + arch +
                            " --batches 100 --threads " + std::to_string(threads) + " 2>/dev/null",
                        torch_config);
    const std::string venv_python = std::string(UMWELT_BENCH_VENV) + "/bin/python";
    const std::string onnx_peer = venv_python + " " + UMWELT_SOURCE_DIR + "/tools/bench_onnx.py " + model +
                                  " --batch 100 --threads " + std::to_string(threads) + " 2>/dev/null --runtime ";
    if (access(venv_python.c_str(), X_OK) == 0) {
      ort_ms = bench::run_peer(onnx_peer + "onnxruntime", ort_config);
      ov_ms = bench::run_peer(onnx_peer + "openvino", ov_config);
    } else {
      ort_config = ov_config =
          "not installed (bench/setup-peers makes " + std::string(UMWELT_BENCH_VENV) + "); skipped";
    }
  }
  std::printf("lz bench: %s, %d threads; model %s; area 10 x 10 m, 100 patches of 1 m, windows 32^3 of 0.05 m\n",
              bench::cpu_name().c_str(), threads, model.c_str());
  if (!torch_config.empty()) std::printf("peer torch (%s): %s\n", arch.c_str(), torch_config.c_str());
  if (!ort_config.empty()) std::printf("peer onnxruntime: %s\n", ort_config.c_str());
  if (!ov_config.empty()) std::printf("peer openvino: %s\n", ov_config.c_str());
  std::printf("%-10s %-30s %12s %12s %12s %14s %10s %10s %10s\n", "backend", "device", "full 100 ms", "per patch ms",
              "scan cast ms", "scan class. ms", "vs torch", "vs ort", "vs ov");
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
    char vs_torch[32] = "-", vs_ort[32] = "-", vs_ov[32] = "-";
    if (torch_ms > 0) std::snprintf(vs_torch, sizeof vs_torch, "%.2fx", torch_ms / f);
    if (ort_ms > 0) std::snprintf(vs_ort, sizeof vs_ort, "%.2fx", ort_ms / f);
    if (ov_ms > 0) std::snprintf(vs_ov, sizeof vs_ov, "%.2fx", ov_ms / f);
    std::printf("%-10s %-30.30s %12.1f %12.2f %12.2f %14.1f %10s %10s %10s\n", d.label.c_str(), d.info.name.c_str(), f,
                f / 100, bench::median(cast), bench::median(classify), vs_torch, vs_ort, vs_ov);
  }
  std::printf("peers at batch 100: torch %s %.1f ms, onnxruntime %.1f ms, openvino %.1f ms (-1: not run); ratio = peer "
              "ms / umwelt full re-evaluation ms (which also cuts the 100 windows and prepares the input)\n",
              arch.c_str(), torch_ms, ort_ms, ov_ms);
  return 0;
}
