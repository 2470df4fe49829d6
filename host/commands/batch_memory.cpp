// Memory checks before a batch is allocated (see batch_memory.hpp).
#include "commands/batch_memory.hpp"

namespace umwelt::cli {
namespace {
std::string mib(std::uint64_t bytes) {
  return std::to_string(bytes) + " bytes (" + std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB)";
}


std::uint64_t f32_bytes(const nn::Graph& graph, nn::ValueId v) {
  const std::uint64_t n = checked_numel(graph.shape(v));
  if (n > UINT64_MAX / 2 / sizeof(float)) throw Error(ErrorCode::out_of_memory, "a batch tensor is larger than 2^62 bytes");
  return n * sizeof(float);
}
}  // namespace

std::uint64_t input_bytes(const nn::Graph& graph) {
  std::uint64_t total = 0;
  for (nn::ValueId v : graph.inputs()) total += f32_bytes(graph, v);
  return total;
}

std::uint64_t output_bytes(const nn::Graph& graph) {
  std::uint64_t total = 0;
  for (const auto& out : graph.outputs()) total += f32_bytes(graph, out.first);
  return total;
}

void check_host_room(const std::string& what, std::uint64_t host_bytes) {
  const HostMemory host = host_memory();
  if (host_bytes > host.available)
    throw Error(ErrorCode::out_of_memory, what + ": the batch's input and output tensors need " + mib(host_bytes) +
                                              " on the host, but only " + mib(host.available) +
                                              " are available (of " + mib(host.total) + ", " + host.source + ")");
}

std::uint64_t check_device_room(const std::string& what, const nn::Network& net, std::size_t batch, std::uint64_t host_bytes) {
  const std::size_t sub = net.sub_batch(batch);  // refuses a network of which one sample does not fit
  const std::uint64_t activations = net.plan(sub).peak_bytes;
  const Context& ctx = net.context();
  if (ctx.backend() != Backend::cpu) return 0;
  const std::uint64_t in_use = ctx.bytes_in_use(), budget = ctx.memory_budget();
  const std::uint64_t need = host_bytes + activations;
  if (need > budget || in_use > budget - need)
    throw Error(ErrorCode::out_of_memory,
                what + ": on the cpu device the batch needs " + mib(host_bytes) + " of input and output tensors + " +
                    mib(activations) + " of activations per sub-batch of " + std::to_string(sub) + ", with " +
                    mib(in_use) + " in use, but the memory budget is " + mib(budget));
  return activations;
}

}  // namespace umwelt::cli
