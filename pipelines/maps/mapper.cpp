#include "umwelt/maps/mapper.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "umwelt/error.hpp"

namespace umwelt::maps {
namespace {

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::invalid_argument, "Mapper: " + why); }

}  // namespace

Mapper::Mapper(Context& ctx, const MapperOptions& options) : ctx_(&ctx), options_(options), store_(options.resolution) {
  if (!options_.slack) options_.slack = options_.dims[0] / 8;
  // Refused here, before any frame, where the ROI's channels alone do not fit
  // what the budget leaves (the grid is made with the first frame).
  GridGeometry geom;
  geom.resolution = options_.resolution;
  geom.dims = options_.dims;
  // The channels, and one slab for moving voxels between the grid and the store.
  const std::uint64_t channels = VoxelGrid::bytes_for(geom, counter_channels(options_.log_odds, options_.log_odds));
  const std::uint64_t slab = std::uint64_t{VoxelGrid::store_slab_voxels} * 4u;
  const std::uint64_t need = channels + slab;
  const std::uint64_t budget = ctx.memory_budget(), used = ctx.bytes_in_use();
  if (need > (budget > used ? budget - used : 0)) {
    const auto mib = [](std::uint64_t b) { return std::to_string((b + (1u << 20) - 1) >> 20) + " MiB"; };
    throw Error(ErrorCode::out_of_memory,
                "Mapper: an ROI of " + std::to_string(geom.dims[0]) + "x" + std::to_string(geom.dims[1]) + "x" +
                    std::to_string(geom.dims[2]) + " voxels needs " + mib(channels) + " for its channels and " + mib(slab) + " to move them, but the " +
                    std::string(to_string(ctx.backend())) + " device's memory budget of " + mib(budget) + " (" +
                    (ctx.device().memory_source.empty() ? std::string("the device's memory") : ctx.device().memory_source) +
                    ", or UMWELT_MEMORY_BUDGET) leaves " + mib(budget > used ? budget - used : 0) +
                    ": choose a smaller ROI");
  }
}

const VoxelGrid& Mapper::grid() const {
  if (!grid_) fail("no grid before the first frame with points");
  return *grid_;
}

VoxelGrid& Mapper::grid() {
  if (!grid_) fail("no grid before the first frame with points");
  return *grid_;
}

namespace {
bool finite3(const double* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

// The per-axis lower median of the finite origins: a minority of absurd origins
// cannot move it, and it is one of the origins (exact, also at UTM coordinates).
std::optional<WorldPoint> median_origin(std::span<const double> origins) {
  std::array<std::vector<double>, 3> axis;
  for (std::size_t i = 0; i + 2 < origins.size(); i += 3)
    if (finite3(&origins[i]))
      for (std::size_t a = 0; a < 3; ++a) axis[a].push_back(origins[i + a]);
  if (axis[0].empty()) return std::nullopt;
  WorldPoint m{};
  for (std::size_t a = 0; a < 3; ++a) {
    const auto mid = axis[a].begin() + static_cast<std::ptrdiff_t>((axis[a].size() - 1) / 2);
    std::nth_element(axis[a].begin(), mid, axis[a].end());
    m[a] = *mid;
  }
  return m;
}
}  // namespace

MapperFrameStats Mapper::insert(const MapperFrame& frame) {
  const std::size_t n = frame.points.size() / 3;
  if (frame.points.size() % 3 != 0 || (frame.origins.size() != 3 && frame.origins.size() != frame.points.size()))
    fail("frame " + std::to_string(totals_.frames) + ": " + std::to_string(frame.points.size()) +
         " point values and " + std::to_string(frame.origins.size()) +
         " origin values; expected x, y, z triples and one origin per point or one for all");
  if (frame.sensor && !finite3(frame.sensor->data()))
    fail("frame " + std::to_string(totals_.frames) + ": the sensor position given is not finite");
  MapperFrameStats st;
  st.index = totals_.frames++;
  st.time = frame.time;
  st.points = n;
  // Where the ROI is kept: the position given, else the median of the finite origins,
  // never one ray's origin (one bad point must cost that point, not the frame).
  const std::optional<WorldPoint> sensor = n == 0 ? std::nullopt : frame.sensor ? frame.sensor : median_origin(frame.origins);
  const bool per_point = frame.origins.size() == frame.points.size();
  // The ground for placing the ROI: z of the rays whose every coordinate is finite.
  std::vector<double> z;
  if (n > 0 && sensor && !grid_) {
    z.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      if (finite3(&frame.points[3 * i]) && finite3(&frame.origins[per_point ? 3 * i : 0]))
        z.push_back(frame.points[3 * i + 2]);
  }
  if (n > 0 && (!sensor || (!grid_ && z.empty()))) {
    // No finite ray at all: nothing to place or cast; every ray is counted as dropped.
    st.rays[ops::kRaysIn] = static_cast<std::uint32_t>(n);
    st.rays[ops::kDroppedNonFinite] = static_cast<std::uint32_t>(n);
  } else if (n > 0) {
    const float res = options_.resolution;
    const std::array<std::uint32_t, 3>& dims = options_.dims;
    if (!grid_) {
      // The ROI's lowest fifth lies below the frame's lowest tenth of points (the ground).
      std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 10), z.end());
      centre_z_ = z[z.size() / 10] + 0.3 * double(dims[2]) * double(res);
      grid_ = std::make_unique<VoxelGrid>(*ctx_, WorldPoint{(*sensor)[0], (*sensor)[1], centre_z_}, res, dims,
                                          counter_channels(options_.log_odds, options_.log_odds));
      grid_->set_store(&store_);
    }
    st.scrolled = grid_->scroll_to({(*sensor)[0], (*sensor)[1], centre_z_}, *options_.slack);
    const auto t0 = std::chrono::steady_clock::now();
    // Rays with a non-finite or absurdly far end are dropped and counted by the kernels.
    st.rays = grid_->insert_scan(frame.points, frame.origins, options_.rays, options_.log_odds_params);
    st.cast_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  totals_.points += n;
  totals_.visits += std::uint64_t{st.rays[ops::kPassVisits]} + st.rays[ops::kHitVisits];
  totals_.dropped +=
      std::uint64_t{st.rays[ops::kDroppedNonFinite]} + st.rays[ops::kDroppedFar] + st.rays[ops::kDroppedZero];
  totals_.missed += st.rays[ops::kMissedRoi];
  totals_.cast_seconds += st.cast_seconds;
  last_ = st;
  return st;
}

void Mapper::spill() {
  if (grid_) grid_->spill();
}

}  // namespace umwelt::maps
