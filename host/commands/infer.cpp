// `umwelt infer MODEL.onnx --input x.npy [--output y.npy] [--backend B]`: runs an
// ONNX model on one tensor and prints the output shape, a summary and the time.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "commands/batch_memory.hpp"
#include "commands/commands.hpp"
#include "umwelt/file.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/onnx/import.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::cli {
namespace {

constexpr const char* kInferUsage =
    "usage: umwelt infer MODEL.onnx --input x.npy [--output y.npy] [--backend auto|cpu|opencl|vulkan]\n";

void summarize(const std::string& name, const nn::HostTensor& t) {
  const auto [lo, hi] = std::minmax_element(t.data.begin(), t.data.end());
  double sum = 0;
  for (float v : t.data) sum += v;
  std::printf("output %s %s: min %g, max %g, mean %g\n", name.c_str(), to_string(t.shape).c_str(), *lo, *hi,
              sum / double(t.data.size()));
  // Per-row argmax of the first rows of a [N, K] result (class scores).
  if (t.shape.size() == 2) {
    const std::size_t rows = std::min<std::size_t>(t.shape[0], 8), k = t.shape[1];
    std::printf("  argmax of the first %zu rows:", rows);
    for (std::size_t r = 0; r < rows; ++r)
      std::printf(" %td", std::max_element(t.data.begin() + r * k, t.data.begin() + (r + 1) * k) - (t.data.begin() + r * k));
    std::printf("\n");
  }
}

}  // namespace

int infer(const std::vector<std::string>& args) {
  std::string model_path, input_path, output_path, backend;  // empty: UMWELT_BACKEND, else auto
  for (std::size_t i = 0; i < args.size(); ++i) {
    const bool has_value = i + 1 < args.size();
    if (args[i] == "--input" && has_value) {
      input_path = args[++i];
    } else if (args[i] == "--output" && has_value) {
      output_path = args[++i];
    } else if (args[i] == "--backend" && has_value) {
      backend = args[++i];
    } else if (args[i].rfind("--", 0) != 0 && model_path.empty()) {
      model_path = args[i];
    } else {
      std::fprintf(stderr, "umwelt infer: unexpected argument `%s`\n%s", args[i].c_str(), kInferUsage);
      return 2;
    }
  }
  if (model_path.empty() || input_path.empty()) {
    std::fputs(kInferUsage, stderr);
    return 2;
  }
  if (!output_path.empty()) check_writable_file(output_path);  // before the computation, not after it
  // The input's header first: the model is sized from it and the memory is
  // checked before the data is read.
  const io::NpyHeader header = io::read_npy_header(input_path);
  onnx::ImportOptions options;
  if (!header.shape.empty()) options.batch = header.shape[0];
  onnx::Model model = onnx::load_model(model_path, options);
  if (model.graph.inputs().size() != 1)
    throw Error(ErrorCode::invalid_argument, model_path + ": the model has " +
                                                 std::to_string(model.graph.inputs().size()) +
                                                 " inputs; `umwelt infer` feeds exactly one");
  // The input as the file holds it (as f32), whatever the model expects: a
  // mismatch is reported by the run, after a read that was checked to fit.
  const std::uint64_t host_bytes =
      std::uint64_t(checked_numel(header.shape)) * sizeof(float) + output_bytes(model.graph);
  check_host_room(input_path, host_bytes);
  ContextOptions co;
  co.backend = backend;
  Context ctx(co);
  nn::Network net(ctx, std::move(model.graph));
  const std::size_t batch = header.shape.empty() ? 1 : header.shape[0];
  check_host_room(input_path, host_bytes + check_device_room(input_path, net, batch, host_bytes));
  io::NpyF32 input = io::read_npy_f32(input_path);
  std::vector<nn::HostTensor> inputs(1);  // moved, never copied: the input is held once
  inputs[0] = {std::move(input.shape), std::move(input.values)};
  const nn::HostTensor& x = inputs[0];
  std::printf("model %s (opset %d): %zu layers, %llu bytes of weights on %s `%s`\n", model_path.c_str(), model.opset,
              net.graph().layers().size(), static_cast<unsigned long long>(net.constant_bytes()),
              std::string(to_string(ctx.backend())).c_str(), ctx.device().name.c_str());
  std::printf("input %s %s (%s), batch of %zu in sub-batches of %zu, planned activations %llu bytes\n",
              model.input_names[0].c_str(), to_string(x.shape).c_str(), io::to_string(header.type).c_str(),
              x.shape.empty() ? 1 : x.shape[0], net.sub_batch(x.shape.empty() ? 1 : x.shape[0]),
              static_cast<unsigned long long>(net.plan(net.sub_batch(x.shape.empty() ? 1 : x.shape[0])).peak_bytes));
  const auto start = std::chrono::steady_clock::now();
  const auto outputs = net.run(inputs);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  for (std::size_t i = 0; i < outputs.size(); ++i) summarize(model.output_names[i], outputs[i]);
  std::printf("time %.3f ms (one run, upload and download included)\n", ms);
  if (!output_path.empty()) {
    io::write_npy(output_path, outputs[0].shape, outputs[0].data);
    std::printf("wrote %s\n", output_path.c_str());
  }
  return 0;
}

}  // namespace umwelt::cli
