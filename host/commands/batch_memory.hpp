#pragma once
// Checks that a batch fits before anything of its size is allocated, so that a
// too-large --batch or input is a clear error instead of std::bad_alloc or the
// out-of-memory killer.
#include <cstdint>
#include <string>

#include "umwelt/umwelt.hpp"

namespace umwelt::cli {

// The bytes of the host-side tensors of a run of `graph` at its declared batch
// (f32): its inputs, and its outputs.
std::uint64_t input_bytes(const nn::Graph& graph);
std::uint64_t output_bytes(const nn::Graph& graph);

// Refuses (ErrorCode::out_of_memory, naming the sizes) `host_bytes` of host
// tensors that the host's available memory (within the cgroup limit) cannot hold.
void check_host_room(const std::string& what, std::uint64_t host_bytes);

// Refuses a run of `batch` samples whose activations per sub-batch do not fit
// the context's budget; on the cpu device, whose memory is the host's, the
// `host_bytes` of host tensors count against the budget too. Returns the bytes
// the run will allocate on the device that come out of host memory (cpu: the
// activations; else 0), for check_host_room.
std::uint64_t check_device_room(const std::string& what, const nn::Network& net, std::size_t batch, std::uint64_t host_bytes);

}  // namespace umwelt::cli
