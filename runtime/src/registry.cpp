#include "registry.hpp"

#include <string>

#include "embedded.hpp"
#include "umwelt/error.hpp"
#include "umwelt_abi.h"
#include "umwelt_ray.h"
#include "umwelt_raycast.h"

namespace umwelt::detail {
namespace {
namespace abi = umwelt::abi;

constexpr KernelEntry elementwise[] = {
    {"elementwise", "fill", 1, sizeof(abi::FillParams), cpu::fill},
    {"elementwise", "copy", 2, sizeof(abi::CopyParams), cpu::copy},
    {"elementwise", "unary", 2, sizeof(abi::ElementwiseParams), cpu::unary},
    {"elementwise", "binary", 3, sizeof(abi::ElementwiseParams), cpu::binary},
};
constexpr KernelEntry reduce[] = {
    {"reduce", "reduce_blocks", 4, sizeof(abi::ReduceBlocksParams), cpu::reduce_blocks},
    {"reduce", "reduce_axis", 3, sizeof(abi::ReduceAxisParams), cpu::reduce_axis},
};
constexpr KernelEntry scatter_add[] = {
    {"scatter_add", "scatter_add", 4, sizeof(abi::ScatterAddParams), cpu::scatter_add},
};
constexpr KernelEntry conv3d[] = {
    {"conv3d", "conv3d_direct", 4, sizeof(abi::Conv3dParams), cpu::conv3d_direct},
    {"conv3d", "conv3d_tiled", 4, sizeof(abi::Conv3dParams), cpu::conv3d_tiled},
};
constexpr KernelEntry pool3d[] = {
    {"pool3d", "pool3d", 2, sizeof(abi::Pool3dParams), cpu::pool3d},
    {"pool3d", "global_avgpool", 2, sizeof(abi::GlobalPoolParams), cpu::global_avgpool},
};
constexpr KernelEntry gemm[] = {
    {"gemm", "gemm_tiled", 4, sizeof(abi::GemmParams), cpu::gemm_tiled},
    {"gemm", "gemm_small", 4, sizeof(abi::GemmParams), cpu::gemm_small},
};
constexpr KernelEntry softmax[] = {
    {"softmax", "softmax", 2, sizeof(abi::SoftmaxParams), cpu::softmax},
    {"softmax", "softmax_wide", 2, sizeof(abi::SoftmaxParams), cpu::softmax_wide},
};
constexpr KernelEntry occupancy_input[] = {
    {"occupancy_input", "occupancy_input", 3, sizeof(abi::ElementwiseParams), cpu::occupancy_input},
};
constexpr KernelEntry elevation[] = {
    {"elevation", "elevation_rays", 4, sizeof(abi::ElevationRaysParams), cpu::elevation_rays},
    {"elevation", "elevation_merge", 3, sizeof(abi::ElevationMergeParams), cpu::elevation_merge},
};
constexpr KernelEntry grid[] = {
    {"grid", "grid_fill", 1, sizeof(abi::GridBoxParams), cpu::grid_fill},
    {"grid", "grid_read", 2, sizeof(abi::GridBoxParams), cpu::grid_read},
    {"grid", "grid_write", 2, sizeof(abi::GridBoxParams), cpu::grid_write},
};
constexpr KernelEntry raycast[] = {
    {"raycast", "ray_count", 5, sizeof(abi::RayParams), cpu::ray_count},
    {"raycast", "ray_mark", 5, sizeof(abi::RayParams), cpu::ray_mark},
    {"raycast", "ray_visits", 5, sizeof(abi::RayParams), cpu::ray_visits},
    {"raycast", "point_count", 3, sizeof(abi::RayParams), cpu::point_count},
    {"raycast", "scan_logodds", 4, sizeof(abi::ScanLogoddsParams), cpu::scan_logodds},
};
constexpr KernelFamily families[] = {
    {"elementwise", elementwise},
    {"reduce", reduce},
    {"scatter_add", scatter_add},
    {"conv3d", conv3d},
    {"pool3d", pool3d},
    {"gemm", gemm},
    {"softmax", softmax},
    {"occupancy_input", occupancy_input},
    {"elevation", elevation, true},
    {"grid", grid},
    {"raycast", raycast, true},
};

// Push constants hold 8-byte addresses plus the parameters; 128 bytes is the
// minimum every Vulkan device guarantees.
constexpr bool fits_push_constants() {
  for (const auto& f : families)
    for (const auto& e : f.entries)
      if (e.buffer_count * 8 + e.params_size > 128) return false;
  return true;
}
static_assert(fits_push_constants(), "kernel parameters exceed 128 bytes of push constants");

}  // namespace

std::span<const KernelFamily> kernel_families() { return families; }

const KernelEntry& kernel_entry(std::string_view name) {
  for (const auto& f : families)
    for (const auto& e : f.entries)
      if (e.name == name) return e;
  throw Error(ErrorCode::invalid_argument, "no kernel entry named `" + std::string(name) + "`");
}

const EmbeddedFile& embedded_file(std::string_view name) {
  for (const auto& f : embedded_files())
    if (name == f.name) return f;
  throw Error(ErrorCode::kernel_build, "`" + std::string(name) + "` was not embedded in this build");
}

}  // namespace umwelt::detail
