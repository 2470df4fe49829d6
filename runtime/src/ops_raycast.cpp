// Host side of the raycast family (umwelt/raycast.hpp): validate the grid
// geometry and views, build the parameter struct, split the launch.
#include "umwelt/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "backend.hpp"
#include "ops_support.hpp"
#include "umwelt/error.hpp"
#include "umwelt_raycast.h"

namespace umwelt::ops {
namespace {
namespace abi = umwelt::abi;

static_assert(kRayStats == UMW_STAT_COUNT && kTouchedOverflow == UMW_STAT_OVERFLOW && kPassVisits == UMW_STAT_PASSES);
static_assert(kRayHit == UMW_RAY_HIT && kRayTruncated == UMW_RAY_TRUNCATED && kRayMissed == UMW_RAY_MISSED);

using support::fail;
using support::launch;
using support::u32;

// A contiguous view of this context with one of the dtypes.
void check_view(Context& ctx, const Tensor& t, DType dtype, const std::string& op, const char* name) {
  if (!t.buffer().valid()) fail(op, std::string(name) + " has no buffer");
  if (detail::Access::impl(t.buffer())->owner.get() != &detail::Access::impl(ctx))
    fail(op, std::string(name) + " " + t.describe() + " belongs to another context");
  if (t.dtype() != dtype) fail(op, std::string(name) + " " + t.describe() + " has an unsupported dtype");
  if (!t.is_contiguous()) fail(op, std::string(name) + " " + t.describe() + " must be contiguous");
}

void check_channel(Context& ctx, const GridGeometry& g, const Tensor& t, DType dtype, const std::string& op,
                   const char* name) {
  check_view(ctx, t, dtype, op, name);
  if (t.numel() != g.storage_size())
    fail(op, std::string(name) + " " + t.describe() + " must hold the grid's storage_size() = " +
                 std::to_string(g.storage_size()) + " elements");
}

void check_stats(Context& ctx, const Tensor& stats, const std::string& op) {
  check_view(ctx, stats, DType::u32, op, "stats");
  if (stats.numel() < kRayStats)
    fail(op, "stats " + stats.describe() + " must hold " + std::to_string(kRayStats) + " counters");
}

std::uint32_t check_rays(Context& ctx, const Tensor& points, const Tensor* origins, const std::string& op) {
  check_view(ctx, points, DType::f32, op, "points");
  if (points.shape().size() != 2 || points.shape()[1] != 3) fail(op, "points " + points.describe() + " must be [n, 3]");
  const std::uint32_t n = u32(points.shape()[0], op, "ray count");
  u32(points.numel(), op, "point coordinates");
  if (origins) {
    check_view(ctx, *origins, DType::f32, op, "origins");
    if (origins->shape().size() != 2 || origins->shape()[1] != 3 ||
        (origins->shape()[0] != 1 && origins->shape()[0] != points.shape()[0]))
      fail(op, "origins " + origins->describe() + " must be [1, 3] or [n, 3] for points " + points.describe());
  }
  return n;
}

abi::RayParams ray_params(const GridGeometry& g, const Tensor& points, const Tensor* origins, const RayOptions* o,
                          const std::string& op) {
  const support::GridWords w = support::check_grid(g, op);
  abi::RayParams p{};
  p.roi_x = g.roi_min[0];
  p.roi_y = g.roi_min[1];
  p.roi_z = g.roi_min[2];
  p.inv_res = 1.0f / g.resolution;
  p.grid_x = w.x;
  p.grid_y = w.y;
  p.grid_z = w.z;
  p.pts_off = u32(points.offset(), op, "points offset");
  if (origins) {
    p.org_off = u32(origins->offset(), op, "origins offset");
    if (origins->shape()[0] == 1) p.flags |= UMW_RAYF_ORIGIN_ONE;
  }
  if (o) {
    if (!std::isfinite(o->min_range) || o->min_range < 0.f) fail(op, "min_range must be finite and >= 0");
    if (!std::isfinite(o->max_range) || o->max_range < 0.f) fail(op, "max_range must be finite and >= 0 (0: none)");
    p.r_min = ray_fixed_range(g, o->min_range);
    p.r_max = o->max_range > 0.f ? std::max<std::uint32_t>(1u, ray_fixed_range(g, o->max_range)) : 0u;
    if (o->ignore_endpoint) p.flags |= UMW_RAYF_IGNORE_END;
  }
  return p;
}


}  // namespace

std::uint32_t ray_fixed_range(const GridGeometry& g, float range) {
  const double inv_res = static_cast<double>(1.0f / g.resolution);
  const double r = std::floor(static_cast<double>(range) * inv_res * 32768.0);
  if (!(r > 0.0)) return 0u;
  return r >= 2147483647.0 ? 2147483647u : static_cast<std::uint32_t>(r);
}

Event ray_count(Context& ctx, const GridGeometry& g, const Tensor& points, const Tensor& origins,
                const RayOptions& o, const Tensor& hits, const Tensor& passes, const Tensor& stats,
                const ScanMarks* marks) {
  const std::string name = "ray_count";
  support::check_grid(g, name);
  const std::uint32_t n = check_rays(ctx, points, &origins, name);
  check_stats(ctx, stats, name);
  const bool counters = hits.buffer().valid() || passes.buffer().valid();
  if (counters) {
    check_channel(ctx, g, hits, DType::u32, name, "hits");
    check_channel(ctx, g, passes, DType::u32, name, "passes");
  } else if (!marks) {
    fail(name, "needs hits and passes, or marks");
  }
  if (marks) {
    check_channel(ctx, g, marks->marks, DType::u32, name, "marks");
    check_view(ctx, marks->touched, DType::u32, name, "touched");
    if (marks->scan < 1 || marks->scan >= (1u << 31)) fail(name, "scan must be 1 .. 2^31 - 1");
  }
  abi::RayParams p = ray_params(g, points, &origins, &o, name);
  p.stats_off = u32(stats.offset(), name, "stats offset");
  Event last;
  if (counters) {
    p.a_off = u32(hits.offset(), name, "hits offset");
    p.b_off = u32(passes.offset(), name, "passes offset");
    last = launch(ctx, "ray_count", {&points.buffer(), &origins.buffer(), &hits.buffer(), &passes.buffer(),
                                     &stats.buffer()},
                  p, n);
  }
  if (marks) {
    abi::RayParams m = p;
    m.a_off = u32(marks->marks.offset(), name, "marks offset");
    m.b_off = u32(marks->touched.offset(), name, "touched offset");
    m.c_off = u32(marks->touched.numel(), name, "touched capacity");
    m.extra = 2u * marks->scan;
    if (!counters) m.flags |= UMW_RAYF_STATS;
    last = launch(ctx, "ray_mark", {&points.buffer(), &origins.buffer(), &marks->marks.buffer(),
                                    &marks->touched.buffer(), &stats.buffer()},
                  m, n);
  }
  return last;
}

Event scan_logodds(Context& ctx, const GridGeometry& g, const ScanMarks& marks, const Tensor& stats,
                   const Tensor& logodds, const LogOddsParams& lp) {
  const std::string name = "scan_logodds";
  support::check_grid(g, name);
  check_channel(ctx, g, marks.marks, DType::u32, name, "marks");
  check_view(ctx, marks.touched, DType::u32, name, "touched");
  check_stats(ctx, stats, name);
  check_channel(ctx, g, logodds, DType::f32, name, "logodds");
  if (marks.scan < 1 || marks.scan >= (1u << 31)) fail(name, "scan must be 1 .. 2^31 - 1");
  for (float v : {lp.l_occ, lp.l_free, lp.l_min, lp.l_max})
    if (!std::isfinite(v)) fail(name, "log-odds parameters must be finite");
  if (!(lp.l_min <= lp.l_max)) fail(name, "l_min must not exceed l_max");
  abi::ScanLogoddsParams p{};
  p.scan2 = 2u * marks.scan;
  p.marks_off = u32(marks.marks.offset(), name, "marks offset");
  p.touched_off = u32(marks.touched.offset(), name, "touched offset");
  p.stats_off = u32(stats.offset(), name, "stats offset");
  p.logodds_off = u32(logodds.offset(), name, "logodds offset");
  p.touched_cap = u32(marks.touched.numel(), name, "touched capacity");
  p.l_occ = lp.l_occ;
  p.l_free = lp.l_free;
  p.l_min = lp.l_min;
  p.l_max = lp.l_max;
  const std::initializer_list<const Buffer*> bufs = {&marks.marks.buffer(), &marks.touched.buffer(), &stats.buffer(),
                                                     &logodds.buffer()};
  // The list pass does the work unless the list overflowed; then the full
  // pass does (each item of the other pass returns at once).
  p.size = u32(g.storage_size(), name, "grid storage size");
  p.full = 0;
  launch(ctx, "scan_logodds", bufs, p, std::max(1u, std::min(p.touched_cap, UMW_LOGODDS_ITEMS)));
  p.full = 1;
  return launch(ctx, "scan_logodds", bufs, p, std::min(p.size, UMW_LOGODDS_ITEMS));
}

Event point_count(Context& ctx, const GridGeometry& g, const Tensor& points, const Tensor& hits, const Tensor& stats) {
  const std::string name = "point_count";
  support::check_grid(g, name);
  const std::uint32_t n = check_rays(ctx, points, nullptr, name);
  check_channel(ctx, g, hits, DType::u32, name, "hits");
  check_stats(ctx, stats, name);
  abi::RayParams p = ray_params(g, points, nullptr, nullptr, name);
  p.a_off = u32(hits.offset(), name, "hits offset");
  p.stats_off = u32(stats.offset(), name, "stats offset");
  return launch(ctx, "point_count", {&points.buffer(), &hits.buffer(), &stats.buffer()}, p, n);
}

Event ray_visits(Context& ctx, const GridGeometry& g, const Tensor& points, const Tensor& origins,
                 const RayOptions& o, const Tensor& visits, const Tensor& info, const Tensor& stats) {
  const std::string name = "ray_visits";
  support::check_grid(g, name);
  const std::uint32_t n = check_rays(ctx, points, &origins, name);
  check_stats(ctx, stats, name);
  check_view(ctx, visits, DType::u32, name, "visits");
  check_view(ctx, info, DType::u32, name, "info");
  if (visits.shape().size() != 3 || visits.shape()[0] != n || visits.shape()[1] < 1 || visits.shape()[2] != 3)
    fail(name, "visits " + visits.describe() + " must be [n, max_visits >= 1, 3]");
  if (info.shape() != Shape{n, 2}) fail(name, "info " + info.describe() + " must be [n, 2]");
  u32(visits.numel(), name, "visits size");
  abi::RayParams p = ray_params(g, points, &origins, &o, name);
  p.a_off = u32(visits.offset(), name, "visits offset");
  p.b_off = u32(info.offset(), name, "info offset");
  p.stats_off = u32(stats.offset(), name, "stats offset");
  p.extra = static_cast<std::uint32_t>(visits.shape()[1]);
  return launch(ctx, "ray_visits",
                {&points.buffer(), &origins.buffer(), &visits.buffer(), &info.buffer(), &stats.buffer()}, p, n);
}

}  // namespace umwelt::ops
