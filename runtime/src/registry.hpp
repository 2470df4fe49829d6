#pragma once
// The kernel registry: every kernel family, its entry points, and the CPU
// implementation of each. The OpenCL source ("cl:<family>") and the SPIR-V of
// each entry ("spv:<entry>") are embedded under the same names.
#include <cstdint>
#include <span>
#include <string_view>

#include "umwelt/export.hpp"

namespace umwelt::detail {

// What a CPU kernel receives: raw buffer pointers (in entry order), the
// parameter struct, and the range of items [begin, end) of this dispatch.
struct CpuCall {
  void* const* buffers;
  const void* params;
  std::uint32_t begin, end;
  std::uint32_t work_group_size;
};
using CpuKernelFn = void (*)(const CpuCall&);

struct KernelEntry {
  std::string_view family;
  std::string_view name;
  std::uint32_t buffer_count;
  std::uint32_t params_size;
  CpuKernelFn cpu;
};

struct KernelFamily {
  std::string_view name;
  std::span<const KernelEntry> entries;
  // The device code uses 64-bit integers (Vulkan: needs shaderInt64).
  bool int64 = false;
};

UMWELT_INTERNAL_API std::span<const KernelFamily> kernel_families();  // exported for tests/runtime
const KernelEntry& kernel_entry(std::string_view name);

// CPU implementations (runtime/src/cpu/*.cpp).
namespace cpu {
void fill(const CpuCall&);
void copy(const CpuCall&);
void unary(const CpuCall&);
void binary(const CpuCall&);
void reduce_blocks(const CpuCall&);
void reduce_axis(const CpuCall&);
void scatter_add(const CpuCall&);
void conv3d_direct(const CpuCall&);
void pool3d(const CpuCall&);
void global_avgpool(const CpuCall&);
void gemm_tiled(const CpuCall&);
void conv3d_tiled(const CpuCall&);
const char* conv3d_tiled_isa();  // the micro-kernel set in use: avx512, avx2 or generic
void softmax(const CpuCall&);
void softmax_wide(const CpuCall&);
void gemm_small(const CpuCall&);
void occupancy_input(const CpuCall&);
void elevation_rays(const CpuCall&);
void elevation_merge(const CpuCall&);
void grid_fill(const CpuCall&);
void grid_read(const CpuCall&);
void grid_write(const CpuCall&);
void ray_count(const CpuCall&);
void ray_mark(const CpuCall&);
void ray_visits(const CpuCall&);
void point_count(const CpuCall&);
void scan_logodds(const CpuCall&);
}  // namespace cpu

}  // namespace umwelt::detail
