#include "umwelt/maps/elevation_map.hpp"

#include <bit>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "umwelt/error.hpp"
#include "umwelt/ops.hpp"

namespace umwelt::maps {
namespace {

std::vector<ChannelSpec> height_channels(std::vector<ChannelSpec> extra) {
  constexpr float inf = std::numeric_limits<float>::infinity();
  std::vector<ChannelSpec> c{{"min_z", DType::f32, std::bit_cast<std::uint32_t>(inf)},
                             {"max_z", DType::f32, std::bit_cast<std::uint32_t>(-inf)}};
  c.insert(c.end(), extra.begin(), extra.end());
  return c;
}

// The centre cell's corner at z = 0, so that heights stay world z.
WorldPoint default_origin(const WorldPoint& center, float resolution) {
  const double r = resolution;
  return {std::floor(center[0] / r) * r, std::floor(center[1] / r) * r, 0.0};
}

}  // namespace

ElevationMap::ElevationMap(Context& ctx, const WorldPoint& center, float resolution, std::uint32_t cells_x,
                           std::uint32_t cells_y, const std::optional<WorldPoint>& world_origin,
                           std::vector<ChannelSpec> extra)
    : grid_(ctx, center, resolution, {cells_x, cells_y, 1u}, height_channels(std::move(extra)),
            world_origin ? *world_origin : default_origin(center, resolution)) {
  scan_ = ctx.tensor(DType::i32, {ops::kElevationScanChannels, grid_.geometry().storage_size()});
  stats_ = ctx.tensor(DType::u32, {ops::kElevationStats});
  ops::elevation_scan_clear(ctx, scan_);
}

ElevationMap::ScanStats ElevationMap::insert_scan(const Tensor& points, const Tensor& origins,
                                                  const ops::ElevationRayOptions& options) {
  Context& ctx = grid_.context();
  ops::fill(ctx, stats_, 0u);
  ops::elevation_rays(ctx, geometry(), points, origins, scan_, stats_, options);
  ops::elevation_merge(ctx, geometry(), scan_, grid_.channel("min_z"), grid_.channel("max_z"));
  const auto v = stats_.download<std::uint32_t>();
  ScanStats out{};
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = v[i];
  return out;
}

ElevationMap::ScanStats ElevationMap::insert_scan(std::span<const double> points, std::span<const double> origins,
                                                  const ops::ElevationRayOptions& options) {
  if (points.size() % 3 != 0 || origins.size() % 3 != 0 || origins.empty())
    throw Error(ErrorCode::invalid_argument, "ElevationMap: insert_scan takes x, y, z triples: " +
                                                 std::to_string(points.size()) + " point and " +
                                                 std::to_string(origins.size()) + " origin values");
  if (points.empty()) return ScanStats{};
  Context& ctx = grid_.context();
  Tensor p = ctx.tensor(DType::f32, {points.size() / 3, 3}), o = ctx.tensor(DType::f32, {origins.size() / 3, 3});
  p.upload(local_f32(points, world_origin()));
  o.upload(local_f32(origins, world_origin()));
  return insert_scan(p, o, options);
}

}  // namespace umwelt::maps
