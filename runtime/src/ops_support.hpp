#pragma once
// Helpers of the kernel calls (ops*.cpp): argument checks
// and the dispatch split to the device's limits.
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "access.hpp"
#include "backend.hpp"
#include "registry.hpp"
#include "umwelt/context.hpp"
#include "umwelt/error.hpp"
#include "umwelt/grid.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops::support {
using detail::Launch;

[[noreturn]] inline void fail(const std::string& op, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, op + ": " + why);
}

inline std::uint32_t u32(std::size_t v, const std::string& op, const char* what) {
  if (v > std::numeric_limits<std::uint32_t>::max())
    fail(op, std::string(what) + " " + std::to_string(v) + " exceeds the 2^32 elements a kernel indexes");
  return static_cast<std::uint32_t>(v);
}

inline void check_owner(Context& ctx, const Tensor& t, const std::string& op, const char* name) {
  if (!t.buffer().valid()) fail(op, std::string(name) + " has no buffer");
  if (detail::Access::impl(t.buffer())->owner.get() != &detail::Access::impl(ctx))
    fail(op, std::string(name) + " " + t.describe() + " belongs to another context");
}

inline void check_dtype(const Tensor& t, std::initializer_list<DType> allowed, const std::string& op, const char* name) {
  for (DType d : allowed)
    if (t.dtype() == d) return;
  fail(op, std::string(name) + " " + t.describe() + " has an unsupported dtype");
}

// The one check of a grid geometry that every grid, raycast and elevation op
// makes (runtime/src/grid.cpp; the limits: docs/RAYCAST.md), and the geometry
// encoded as the kernels' UMW_GRID_FIELDS (kernels/shared/umwelt_grid.h).
struct GridWords {
  std::uint32_t x, y, z;
};
GridWords check_grid(const GridGeometry& g, const std::string& op);
// check_grid for the 2-D map families (elevation, label): dims[2] == 1, ring[2] == 0,
// and `channels` planes of the storage still indexable with 32 bits.
GridWords check_grid_2d(const GridGeometry& g, const std::string& op, std::size_t channels);

// Enqueues `entry` over `items` invocations, split so no dispatch exceeds the
// device's work-group count limit. P starts with base, items.
template <class P>
Event launch(Context& ctx, std::string_view entry_name, std::initializer_list<const Buffer*> buffers, P params,
             std::uint32_t items) {
  const detail::KernelEntry& entry = detail::kernel_entry(entry_name);
  detail::BackendImpl& impl = detail::Access::impl(ctx);
  params.base = 0;
  params.items = items;
  Launch l;
  l.entry = &entry;
  for (const Buffer* b : buffers) l.buffers.push_back(detail::Access::shared_impl(*b));
  const std::uint64_t wg = impl.work_group_size();
  const std::uint64_t per_dispatch = std::max<std::uint64_t>(wg, std::uint64_t(impl.info().max_group_count[0]) * wg);
  std::vector<std::shared_ptr<detail::DispatchRecord>> records;
  for (std::uint64_t first = 0; first < items; first += per_dispatch) {
    params.base = static_cast<std::uint32_t>(first);
    l.params.resize(sizeof(P));
    std::memcpy(l.params.data(), &params, sizeof(P));
    l.first = static_cast<std::uint32_t>(first);
    l.count = static_cast<std::uint32_t>(std::min<std::uint64_t>(per_dispatch, items - first));
    records.push_back(impl.dispatch(l));
  }
  return detail::Access::make_event(ctx, std::move(records));
}

}  // namespace umwelt::ops::support
