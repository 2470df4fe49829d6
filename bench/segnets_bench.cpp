// The thesis's 2D segmentation networks (tools/segnets.py) per backend, input and
// output on the device, against peers in the same run with the same threads:
// PyTorch (tools/bench_torch.py: eager or TorchScript, the faster), ONNX Runtime
// and OpenVINO (f32; tools/bench_onnx.py from build/bench-venv, which
// bench/setup-peers makes; skipped, saying so, without it) and OpenCV DNN
// (readNetFromONNX, its CPU target).
// Prints ms per forward at the model's batch (ScoutNet: 4 patches) and the ratio
// peer ms / umwelt ms (> 1: umwelt is faster).
//
//   build/bench/umwelt_bench_segnets [MODEL ...]   # default: enet360 enet darkfcn cnnsfcn scoutnet
//   UMWELT_THREADS=N ...                          # threads of umwelt and every peer (default 2)
//   UMWELT_BENCH_NO_PEER=1 ...                    # umwelt only
//   UMWELT_BENCH_ONLY=cpu ...                     # one backend
#include <malloc.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <string>
#include <vector>

#include "support.hpp"
#include "umwelt/onnx/import.hpp"

namespace {
using namespace umwelt;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// OpenCV DNN's median ms on its CPU target, or -1 (with the reason in `why`).
double opencv_ms(const std::string& path, const Shape& shape, int threads, std::string& why) {
  try {
    cv::setNumThreads(threads);
    cv::dnn::Net net = cv::dnn::readNetFromONNX(path);
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    std::vector<int> dims(shape.begin(), shape.end());
    cv::Mat x(static_cast<int>(dims.size()), dims.data(), CV_32F);
    cv::randu(x, -1.f, 1.f);
    std::vector<double> t;
    for (int r = 0; r < 7; ++r) {
      const auto t0 = Clock::now();
      net.setInput(x);
      cv::Mat y = net.forward();
      if (r >= 2) t.push_back(ms_since(t0));
    }
    return bench::median(t);
  } catch (const std::exception& e) {
    why = e.what();
    why = why.substr(0, why.find('\n'));
    return -1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> models;
  for (int i = 1; i < argc; ++i) models.push_back(argv[i]);
  if (models.empty()) models = {"enet360", "enet", "darkfcn", "cnnsfcn", "scoutnet"};
  const int threads = bench::threads_from_env(2);
  setvbuf(stdout, nullptr, _IOLBF, 0);
  // The same glibc settings the torch peer runs with (tools/bench_torch.py): keep freed memory.
  mallopt(M_MMAP_THRESHOLD, 1 << 30), mallopt(M_TRIM_THRESHOLD, 1 << 30), mallopt(M_TOP_PAD, 1 << 30);
  const char* only = std::getenv("UMWELT_BENCH_ONLY");
  const bool peers = !std::getenv("UMWELT_BENCH_NO_PEER");
  const std::string venv_python = std::string(UMWELT_BENCH_VENV) + "/bin/python";
  const bool have_ort = access(venv_python.c_str(), X_OK) == 0;
  std::printf("segnets bench: %s, %d threads; models from tools/segnets.py in %s\n", bench::cpu_name().c_str(), threads,
              UMWELT_SEGNETS_DIR);
  if (peers && !have_ort)
    std::printf("peers onnxruntime, openvino: not installed (bench/setup-peers makes %s); skipped\n",
                UMWELT_BENCH_VENV);
  std::printf("%-10s %-10s %-18s %10s %10s %10s %10s %10s %9s %9s %9s %9s\n", "model", "backend", "input", "umwelt ms",
              "torch ms", "ort ms", "openvino ms", "opencv ms", "vs torch", "vs ort", "vs ov", "vs cv");
  for (const std::string& name : models) {
    const std::string path = std::string(UMWELT_SEGNETS_DIR) + "/" + name + ".opset13.onnx";
    const Shape in_shape = onnx::load_model(path).graph.shape(onnx::load_model(path).graph.inputs()[0]);
    std::string torch_config, ort_config, ov_config, cv_why;
    double torch = -1, ort = -1, ov = -1, cv = -1;
    if (peers) {
      torch = bench::run_peer(std::string(UMWELT_PYTHON) + " " + UMWELT_SOURCE_DIR + "/tools/bench_torch.py --models " +
                                  name + " --threads " + std::to_string(threads) + " 2>/dev/null",
                              torch_config);
      const std::string onnx_peer = venv_python + " " + UMWELT_SOURCE_DIR + "/tools/bench_onnx.py " + path +
                                    " --batch " + std::to_string(in_shape[0]) + " --threads " +
                                    std::to_string(threads) + " 2>/dev/null --runtime ";
      if (have_ort) {
        ort = bench::run_peer(onnx_peer + "onnxruntime", ort_config);
        ov = bench::run_peer(onnx_peer + "openvino", ov_config);
        if (ov < 0) std::printf("peer openvino on %s: not run (%s)\n", name.c_str(), ov_config.c_str());
      }
      cv = opencv_ms(path, in_shape, threads, cv_why);
      if (cv < 0) std::printf("peer opencv on %s: cannot run it (%s)\n", name.c_str(), cv_why.c_str());
    }
    for (const bench::Device& d : bench::devices(threads)) {
      if (only && d.options.backend != only) continue;
      Context& ctx = bench::context(d);
      nn::Network net(ctx, onnx::load_model(path).graph);
      const auto& g = net.graph();
      Tensor x = ctx.tensor(DType::f32, in_shape);
      ops::fill(ctx, x, 0.5).wait();
      std::map<std::string, Tensor> out;
      std::vector<double> t;
      for (int r = 0; r < 7; ++r) {
        const auto t0 = Clock::now();
        net.run({{g.values()[g.inputs()[0]].name, x}}, out).wait();
        if (r >= 2) t.push_back(ms_since(t0));
      }
      const double ms = bench::median(t);
      auto ratio = [&](double peer) {
        char b[32] = "-";
        if (peer > 0) std::snprintf(b, sizeof b, "%.2fx", peer / ms);
        return std::string(b);
      };
      std::printf("%-10s %-10s %-18s %10.1f %10.1f %10.1f %10.1f %10.1f %9s %9s %9s %9s\n", name.c_str(),
                  d.label.c_str(), to_string(in_shape).c_str(), ms, torch, ort, ov, cv, ratio(torch).c_str(),
                  ratio(ort).c_str(), ratio(ov).c_str(), ratio(cv).c_str());
    }
  }
  std::printf("medians of 5 runs after 2; peers on the CPU (-1: not run or cannot load the model); umwelt and torch "
              "with glibc keeping freed memory\n");
  return 0;
}
