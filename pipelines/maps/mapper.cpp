#include "umwelt/maps/mapper.hpp"

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "umwelt/error.hpp"

namespace umwelt::maps {
namespace {

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::invalid_argument, "Mapper: " + why); }

}  // namespace

Mapper::Mapper(Context& ctx, const MapperOptions& options) : ctx_(&ctx), options_(options), store_(options.resolution) {
  if (!options_.slack) options_.slack = options_.dims[0] / 8;
}

const VoxelGrid& Mapper::grid() const {
  if (!grid_) fail("no grid before the first frame with points");
  return *grid_;
}

VoxelGrid& Mapper::grid() {
  if (!grid_) fail("no grid before the first frame with points");
  return *grid_;
}

MapperFrameStats Mapper::insert(const MapperFrame& frame) {
  const std::size_t n = frame.points.size() / 3;
  if (frame.points.size() % 3 != 0 || (frame.origins.size() != 3 && frame.origins.size() != frame.points.size()))
    fail("frame " + std::to_string(totals_.frames) + ": " + std::to_string(frame.points.size()) +
         " point values and " + std::to_string(frame.origins.size()) +
         " origin values; expected x, y, z triples and one origin per point or one for all");
  MapperFrameStats st;
  st.index = totals_.frames++;
  st.time = frame.time;
  st.points = n;
  if (n > 0) {
    const WorldPoint sensor =
        frame.sensor ? *frame.sensor : WorldPoint{frame.origins[0], frame.origins[1], frame.origins[2]};
    const float res = options_.resolution;
    const std::array<std::uint32_t, 3>& dims = options_.dims;
    if (!grid_) {
      // The ROI's lowest fifth lies below the frame's lowest tenth of points (the ground).
      std::vector<double> z(n);
      for (std::size_t i = 0; i < n; ++i) z[i] = frame.points[3 * i + 2];
      std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(n / 10), z.end());
      centre_z_ = z[n / 10] + 0.3 * double(dims[2]) * double(res);
      grid_ = std::make_unique<VoxelGrid>(*ctx_, WorldPoint{sensor[0], sensor[1], centre_z_}, res, dims,
                                          counter_channels(options_.log_odds, options_.log_odds));
      grid_->set_store(&store_);
    }
    st.scrolled = grid_->scroll_to({sensor[0], sensor[1], centre_z_}, *options_.slack);
    const auto t0 = std::chrono::steady_clock::now();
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
