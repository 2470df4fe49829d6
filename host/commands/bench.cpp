// `umwelt bench MODEL.onnx --batch N [--runs R] [--backend B]`: latency of one
// ONNX model at batch N on every backend (or one), as percentiles of R runs
// after a warm-up run. A run uploads the batch, runs every layer and downloads
// the outputs. The input is uniform noise in [-1, 1] of the model's shape.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "commands/batch_memory.hpp"
#include "commands/commands.hpp"
#include "commands/options.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::cli {
namespace {

constexpr const char* kBenchUsage =
    "usage: umwelt bench MODEL.onnx --batch N [--runs R] [--backend auto|cpu|opencl|vulkan]\n"
    "  (without --backend: UMWELT_BACKEND, else every device)\n";

// Nearest-rank percentile of sorted values.
double percentile(const std::vector<double>& sorted, double p) {
  const std::size_t rank = std::size_t(std::ceil(p / 100.0 * double(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank == 0 ? 0 : rank - 1)];
}

}  // namespace

int bench(const std::vector<std::string>& args) {
  std::string model_path, backend;
  std::size_t batch = 1, runs = 10;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const bool has_value = i + 1 < args.size();
    if (args[i] == "--batch" && has_value) {
      batch = parse_count("--batch", args[++i], 1, 1000000);
    } else if (args[i] == "--runs" && has_value) {
      runs = parse_count("--runs", args[++i], 1, 1000000);
    } else if (args[i] == "--backend" && has_value) {
      backend = args[++i];
    } else if (args[i].rfind("--", 0) != 0 && model_path.empty()) {
      model_path = args[i];
    } else {
      std::fprintf(stderr, "umwelt bench: unexpected argument `%s`\n%s", args[i].c_str(), kBenchUsage);
      return 2;
    }
  }
  if (model_path.empty()) {
    std::fputs(kBenchUsage, stderr);
    return 2;
  }
  onnx::ImportOptions options;
  options.batch = batch;
  const onnx::Model model = onnx::load_model(model_path, options);
  if (model.graph.inputs().size() != 1)
    throw Error(ErrorCode::invalid_argument, model_path + ": `umwelt bench` feeds models with one input, this one has " +
                                                 std::to_string(model.graph.inputs().size()));
  // Sized before anything is allocated: a batch that cannot fit is refused here.
  const std::uint64_t host_bytes = input_bytes(model.graph) + output_bytes(model.graph);
  check_host_room(model_path, host_bytes);
  std::vector<nn::HostTensor> inputs(1);  // passed as is to every run: the batch is held once
  nn::HostTensor& x = inputs[0];
  x.shape = model.graph.shape(model.graph.inputs()[0]);
  if (!x.shape.empty()) x.shape[0] = batch;

  std::vector<ContextOptions> targets;
  // No --backend: the one UMWELT_BACKEND names, else every device.
  if (const char* env = std::getenv("UMWELT_BACKEND"); backend.empty() && env && *env) backend = env;
  if (!backend.empty()) {
    ContextOptions o;
    o.backend = backend;
    targets.push_back(o);
  } else {
    for (const auto& r : discover_devices())
      for (const auto& d : r.devices) {
        ContextOptions o;
        o.backend = std::string(to_string(r.backend));
        o.device_index = d.index;
        targets.push_back(o);
      }
  }
  std::printf("model %s (opset %d), input %s, %zu runs after one warm-up\n", model_path.c_str(), model.opset,
              to_string(x.shape).c_str(), runs);
  std::printf("%-10s %-44s %10s %10s %10s %10s %10s\n", "backend", "device", "min ms", "p50 ms", "p90 ms", "p99 ms",
              "max ms");
  for (const ContextOptions& o : targets) {
    Context ctx(o);
    nn::Network net(ctx, model.graph);
    const std::uint64_t device_on_host = check_device_room(model_path, net, batch, host_bytes);
    check_host_room(model_path, device_on_host + (x.data.empty() ? host_bytes : 0));
    if (x.data.empty()) {  // the input, once checked, for every target
      x.data.resize(checked_numel(x.shape));
      std::mt19937 rng(1);
      std::uniform_real_distribution<float> uniform(-1.f, 1.f);
      for (float& v : x.data) v = uniform(rng);
    }
    net.run(inputs);
    std::vector<double> ms;
    for (std::size_t r = 0; r < runs; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      net.run(inputs);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    const std::string label = std::string(to_string(ctx.backend())) + "_" + std::to_string(ctx.device().index);
    std::printf("%-10s %-44.44s %10.3f %10.3f %10.3f %10.3f %10.3f\n", label.c_str(), ctx.device().name.c_str(), ms.front(),
                percentile(ms, 50), percentile(ms, 90), percentile(ms, 99), ms.back());
  }
  return 0;
}

}  // namespace umwelt::cli
