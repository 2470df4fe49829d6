// Host side of the elevation family: argument checks and parameter structs.
// The rules the kernels follow: kernels/shared/umwelt_elevation.h and
// docs/ELEVATION.md.
#include "umwelt/elevation.hpp"

#include <cmath>
#include <limits>

#include "ops_support.hpp"
#include "umwelt/ops.hpp"
#include "umwelt_elevation.h"

namespace umwelt::ops {
namespace {
namespace abi = umwelt::abi;
using namespace support;

// The grid check every grid op makes, and what a 2-D elevation grid adds.
GridWords check_geometry(const GridGeometry& g, const std::string& name) {
  return check_grid_2d(g, name, kElevationScanChannels);
}

void check_map(Context& ctx, const GridGeometry& g, const Tensor& t, const std::string& name, const char* what) {
  check_owner(ctx, t, name, what);
  check_dtype(t, {DType::f32}, name, what);
  if (!t.is_contiguous() || t.numel() != g.storage_size())
    fail(name, std::string(what) + " " + t.describe() + " must be contiguous with the grid's " +
                   std::to_string(g.storage_size()) + " storage cells");
}

void check_scan(Context& ctx, const GridGeometry& g, const Tensor& t, const std::string& name) {
  check_owner(ctx, t, name, "scan");
  check_dtype(t, {DType::i32}, name, "scan");
  if (!t.is_contiguous() || t.shape() != Shape{kElevationScanChannels, g.storage_size()})
    fail(name, "scan " + t.describe() + " must be contiguous i32 [3, " + std::to_string(g.storage_size()) + "]");
}

}  // namespace

float elevation_height(const GridGeometry& g, std::int32_t q) {
  return abi::umw_elev_height(q, g.roi_min[2], std::ldexp(g.resolution, -UMW_RAY_FRAC_BITS));
}

std::uint32_t elevation_fixed_range(const GridGeometry& g, float metres) {
  if (!(metres > 0.f) || std::isinf(metres)) return 0;
  const double v = std::floor(double(metres) * double(1.f / g.resolution) * double(UMW_RAY_ONE));
  if (v < 1.0) return 1;
  if (v > double(std::numeric_limits<std::int32_t>::max())) return 0;  // beyond any ray the grid accepts
  return static_cast<std::uint32_t>(v);
}

Event elevation_scan_clear(Context& ctx, const Tensor& scan) {
  const std::string name = "elevation_scan_clear";
  check_owner(ctx, scan, name, "scan");
  check_dtype(scan, {DType::i32}, name, "scan");
  if (!scan.is_contiguous() || scan.shape().size() != 2 || scan.shape()[0] != kElevationScanChannels)
    fail(name, "scan " + scan.describe() + " must be contiguous i32 [3, cells]");
  Event ev = fill(ctx, scan.slice(0, 0, 1), std::int32_t{UMW_ELEV_NONE_LO});
  ev.append(fill(ctx, scan.slice(0, 1, 2), std::int32_t{UMW_ELEV_NONE_HI}));
  ev.append(fill(ctx, scan.slice(0, 2, 3), std::int32_t{UMW_ELEV_NONE_LO}));
  return ev;
}

Event elevation_map_clear(Context& ctx, const Tensor& min_z, const Tensor& max_z) {
  const std::string name = "elevation_map_clear";
  for (const Tensor* t : {&min_z, &max_z}) {
    check_owner(ctx, *t, name, t == &min_z ? "min_z" : "max_z");
    check_dtype(*t, {DType::f32}, name, t == &min_z ? "min_z" : "max_z");
  }
  Event ev = fill(ctx, min_z, std::numeric_limits<float>::infinity());
  ev.append(fill(ctx, max_z, -std::numeric_limits<float>::infinity()));
  return ev;
}

Event elevation_rays(Context& ctx, const GridGeometry& g, const Tensor& points, const Tensor& origins,
                     const Tensor& scan, const Tensor& stats, const ElevationRayOptions& o) {
  const std::string name = "elevation_rays";
  const GridWords w = check_geometry(g, name);
  check_owner(ctx, points, name, "points");
  check_owner(ctx, origins, name, "origins");
  check_owner(ctx, stats, name, "stats");
  check_dtype(points, {DType::f32}, name, "points");
  check_dtype(origins, {DType::f32}, name, "origins");
  check_dtype(stats, {DType::u32}, name, "stats");
  check_scan(ctx, g, scan, name);
  if (!points.is_contiguous() || points.shape().size() != 2 || points.shape()[1] != 3)
    fail(name, "points " + points.describe() + " must be contiguous f32 [N, 3]");
  const std::size_t n = points.shape()[0];
  if (!origins.is_contiguous() || origins.shape().size() != 2 || origins.shape()[1] != 3 ||
      (origins.shape()[0] != n && origins.shape()[0] != 1))
    fail(name,
         "origins " + origins.describe() + " must be contiguous f32 [N, 3] or [1, 3] for points " + points.describe());
  if (!stats.is_contiguous() || stats.numel() < kElevationStats)
    fail(name,
         "stats " + stats.describe() + " must be contiguous u32 with " + std::to_string(kElevationStats) + " counters");
  if (!(o.min_range >= 0.f) || std::isinf(o.min_range) || !(o.max_range >= 0.f))
    fail(name, "min_range must be finite and >= 0, max_range >= 0");
  if (o.max_range > 0.f && o.min_range >= o.max_range) fail(name, "min_range must be below max_range");
  if (n == 0) return Event();
  u32(n * 3, name, "point coordinates");
  abi::ElevationRaysParams p{};
  p.pts_off = u32(points.offset(), name, "offset");
  p.org_off = u32(origins.offset(), name, "offset");
  p.org_stride = origins.shape()[0] == 1 ? 0u : 3u;
  p.scan_off = u32(scan.offset(), name, "offset");
  p.chan = u32(g.storage_size(), name, "cells");
  p.stats_off = u32(stats.offset(), name, "offset");
  p.roi_x = g.roi_min[0];
  p.roi_y = g.roi_min[1];
  p.roi_z = g.roi_min[2];
  p.inv_res = 1.f / g.resolution;
  p.grid_x = w.x;
  p.grid_y = w.y;
  p.grid_z = w.z;
  p.rmin = elevation_fixed_range(g, o.min_range);
  if (o.min_range > 0.f && p.rmin == 0) fail(name, "min_range " + std::to_string(o.min_range) + " exceeds any ray");
  p.rmax = elevation_fixed_range(g, o.max_range);
  return launch(ctx, "elevation_rays", {&points.buffer(), &origins.buffer(), &scan.buffer(), &stats.buffer()}, p,
                u32(n, name, "ray count"));
}

Event elevation_merge(Context& ctx, const GridGeometry& g, const Tensor& scan, const Tensor& min_z,
                      const Tensor& max_z) {
  const std::string name = "elevation_merge";
  check_geometry(g, name);
  check_scan(ctx, g, scan, name);
  check_map(ctx, g, min_z, name, "min_z");
  check_map(ctx, g, max_z, name, "max_z");
  abi::ElevationMergeParams p{};
  p.scan_off = u32(scan.offset(), name, "offset");
  p.chan = u32(g.storage_size(), name, "cells");
  p.min_off = u32(min_z.offset(), name, "offset");
  p.max_off = u32(max_z.offset(), name, "offset");
  p.z0 = g.roi_min[2];
  p.zscale = std::ldexp(g.resolution, -UMW_RAY_FRAC_BITS);
  return launch(ctx, "elevation_merge", {&scan.buffer(), &min_z.buffer(), &max_z.buffer()}, p, p.chan);
}

}  // namespace umwelt::ops
