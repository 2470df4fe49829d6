#pragma once
// Helpers shared by the CPU kernels.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstdint>

#include "../registry.hpp"

namespace umwelt::detail::cpu {

// Grain that keeps a task above ~16k elements of work; TBB splits the rest.
constexpr std::uint32_t kGrainElements = 16384;

template <class F>
void parallel_range(std::uint32_t begin, std::uint32_t end, std::uint32_t grain, F&& body) {
  if (begin >= end) return;
  tbb::parallel_for(tbb::blocked_range<std::uint32_t>(begin, end, grain ? grain : 1),
                    [&](const tbb::blocked_range<std::uint32_t>& r) { body(r.begin(), r.end()); });
}

template <class T>
T* buffer(const CpuCall& c, int i) {
  return static_cast<T*>(c.buffers[i]);
}

template <class P>
const P& params(const CpuCall& c) {
  return *static_cast<const P*>(c.params);
}

}  // namespace umwelt::detail::cpu
