#pragma once
// The kernel registry: every kernel family, its entry points, and the CPU
// implementation of each (generated: see below). The OpenCL source ("cl:<family>") and the SPIR-V of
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

// The tables are generated from the umwelt_add_family() declarations in
// runtime/CMakeLists.txt (cmake/umwelt_families.cmake: families.cpp in the build
// tree, which also declares the CPU implementations cpu::<entry>).
namespace cpu {
const char* conv3d_tiled_isa();  // the micro-kernel set in use: avx512, avx2 or generic
}  // namespace cpu

}  // namespace umwelt::detail
