// maps::Mapper on every backend: fed frame by frame it builds the map a
// VoxelGrid driven directly builds (the placement rule, scroll_to, insert_scan,
// spilling), counts what it did, and at UTM coordinates builds the same map
// shifted by whole voxels.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "flight.hpp"
#include "support/backends.hpp"
#include "umwelt/maps/mapper.hpp"

namespace umwelt::test {
namespace {

using maps::VoxelCoord;
using maps::WorldPoint;

constexpr WorldPoint kUtm{589000.0, 4477000.0, 0.0};
constexpr VoxelCoord kUtmVoxels{2356000, 17908000, 0};  // kUtm / 0.25 m

std::map<VoxelCoord, std::uint32_t> active(const maps::VdbStore& store, const std::string& channel,
                                           const VoxelCoord& shift = {0, 0, 0}) {
  std::map<VoxelCoord, std::uint32_t> out;
  store.for_each_active(channel, [&](const VoxelCoord& v, std::uint32_t bits) {
    out[{v[0] - shift[0], v[1] - shift[1], v[2] - shift[2]}] = bits;
  });
  return out;
}

maps::MapperOptions small_roi(bool log_odds) {
  maps::MapperOptions o;
  o.dims = {96, 64, 48};  // 24 x 16 x 12 m: the 20 m flight scrolls and spills
  o.log_odds = log_odds;
  return o;
}

// Where the Mapper keeps the ROI for a frame without an explicit sensor: the
// per-axis lower median of its finite ray origins.
WorldPoint median_sensor(const std::vector<double>& origins) {
  WorldPoint m{};
  for (std::size_t a = 0; a < 3; ++a) {
    std::vector<double> v;
    for (std::size_t i = 0; i < origins.size(); i += 3)
      if (std::isfinite(origins[i]) && std::isfinite(origins[i + 1]) && std::isfinite(origins[i + 2]))
        v.push_back(origins[i + a]);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>((v.size() - 1) / 2), v.end());
    m[a] = v[(v.size() - 1) / 2];
  }
  return m;
}

maps::MapperFrame frame_of(const FlightFrame& f) {
  maps::MapperFrame m;
  m.points = f.points;
  m.origins = f.origins;
  return m;
}

class Mappers : public BackendTest {};

TEST_P(Mappers, FrameByFrameEqualsTheVoxelGridDrivenDirectly) {
  const auto flight = generated_flight(6, 1200, {0, 0, 0}, /*empty_frame=*/2);
  for (bool log_odds : {false, true}) {
    const maps::MapperOptions opt = small_roi(log_odds);
    maps::Mapper mapper(ctx(), opt);
    EXPECT_FALSE(mapper.started());
    EXPECT_THROW(mapper.grid(), Error);

    // The same by hand: the ROI's centre 0.3 of its height above the first
    // frame's lowest tenth of points, in x and y on the sensor (the median origin).
    std::vector<double> z;
    for (std::size_t i = 2; i < flight[0].points.size(); i += 3) z.push_back(flight[0].points[i]);
    std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 10), z.end());
    const double cz = z[z.size() / 10] + 0.3 * 48 * 0.25;
    maps::VdbStore store(0.25f);
    const WorldPoint s0 = median_sensor(flight[0].origins);
    maps::VoxelGrid direct(ctx(), WorldPoint{s0[0], s0[1], cz}, 0.25f, opt.dims,
                           maps::counter_channels(log_odds, log_odds));
    direct.set_store(&store);

    std::uint64_t points = 0, visits = 0, missed = 0;
    bool scrolled = false;
    for (std::size_t k = 0; k < flight.size(); ++k) {
      const maps::MapperFrameStats st = mapper.insert(frame_of(flight[k]));
      EXPECT_EQ(st.index, k);
      EXPECT_EQ(st.points, flight[k].points.size() / 3);
      if (flight[k].points.empty()) {
        EXPECT_FALSE(st.scrolled);
        EXPECT_EQ(st.rays, maps::VoxelGrid::ScanStats{}) << "an empty frame changes nothing";
        continue;
      }
      const WorldPoint sk = median_sensor(flight[k].origins);
      EXPECT_EQ(st.scrolled, direct.scroll_to({sk[0], sk[1], cz}, 96 / 8)) << k;
      scrolled = scrolled || st.scrolled;
      const auto want = direct.insert_scan(flight[k].points, flight[k].origins);
      EXPECT_EQ(st.rays, want) << "frame " << k;
      EXPECT_EQ(mapper.last_frame().rays, want);
      points += want[ops::kRaysIn];
      visits += want[ops::kPassVisits] + want[ops::kHitVisits];
      missed += want[ops::kMissedRoi];
    }
    EXPECT_TRUE(scrolled);
    const maps::MapperTotals& t = mapper.totals();
    EXPECT_EQ(t.frames, flight.size());
    EXPECT_EQ(t.points, points);
    EXPECT_EQ(t.visits, visits);
    EXPECT_EQ(t.missed, missed);
    EXPECT_EQ(t.dropped, 0u);
    EXPECT_GT(visits, 50000u);

    // The grids agree, and so do the stores once both are spilled.
    const maps::VoxelGrid& g = mapper.grid();
    EXPECT_EQ(g.roi(), direct.roi());
    EXPECT_EQ(g.world_origin(), direct.world_origin());
    for (const auto& spec : direct.channels())
      EXPECT_EQ(g.read(spec.name, g.roi()).bits, direct.read(spec.name, direct.roi()).bits) << spec.name;
    mapper.spill();
    direct.spill();
    EXPECT_EQ(mapper.store().channel_names(), store.channel_names());
    for (const std::string& ch : store.channel_names()) EXPECT_EQ(active(mapper.store(), ch), active(store, ch)) << ch;
    EXPECT_GT(active(store, "hits").size(), 1000u);
  }
}

TEST_P(Mappers, AtUtmCoordinatesTheMapIsTheSameShiftedByWholeVoxels) {
  maps::Mapper near(ctx(), small_roi(true)), utm(ctx(), small_roi(true));
  const auto a = generated_flight(5, 1200), b = generated_flight(5, 1200, kUtm);
  for (std::size_t k = 0; k < a.size(); ++k) {
    const auto sa = near.insert(frame_of(a[k]));
    const auto sb = utm.insert(frame_of(b[k]));
    EXPECT_EQ(sa.rays, sb.rays) << "frame " << k;
    EXPECT_EQ(sa.scrolled, sb.scrolled) << "frame " << k;
  }
  EXPECT_EQ(near.totals().visits, utm.totals().visits);
  EXPECT_EQ(near.totals().missed, utm.totals().missed);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(utm.grid().origin()[i], near.grid().origin()[i] + kUtmVoxels[i]);
    EXPECT_EQ(utm.grid().world_origin()[i] - near.grid().world_origin()[i], kUtm[i]);
  }
  EXPECT_EQ(near.grid().geometry().roi_min, utm.grid().geometry().roi_min);
  near.spill();
  utm.spill();
  for (const char* ch : {"hits", "passes", "log_odds"}) {
    const auto want = active(near.store(), ch);
    EXPECT_GT(want.size(), 1000u) << ch;
    EXPECT_EQ(active(utm.store(), ch, kUtmVoxels), want) << ch;
  }
}

TEST_P(Mappers, ASensorPositionGivenExplicitlyPlacesTheRoi) {
  const auto flight = generated_flight(1, 500);
  maps::Mapper mapper(ctx(), small_roi(false));
  maps::MapperFrame f = frame_of(flight[0]);
  f.sensor = WorldPoint{100.0, -50.0, 20.0};
  f.time = 12.5;
  const auto st = mapper.insert(f);
  EXPECT_EQ(st.time, 12.5);
  // The centre voxel (origin + dims / 2) holds the given sensor position in x and y.
  EXPECT_EQ(mapper.grid().origin()[0] + 48, 400);
  EXPECT_EQ(mapper.grid().origin()[1] + 32, -200);
  EXPECT_GT(st.rays[ops::kMissedRoi], 0u) << "the rays lie 100 m away, outside the ROI";
}

// An ROI whose channels do not fit the budget is refused when the mapper is
// made, naming the ROI, what it needs and the budget, before any frame.
TEST_P(Mappers, AnRoiLargerThanTheBudgetIsRefusedUpFront) {
  ContextOptions o;
  o.backend = std::string(to_string(GetParam().backend));
  o.device_index = GetParam().index;
  o.memory_budget = std::uint64_t{20} << 20;
  Context c(o);
  maps::MapperOptions big;
  big.dims = {128, 128, 128};  // 2 counters of 4 bytes: 16 MiB, and a 16 MiB slab
  try {
    maps::Mapper m(c, big);
    ADD_FAILURE() << "a 16 MiB ROI was accepted under a 20 MiB budget";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::out_of_memory);
    const std::string what = e.what();
    EXPECT_NE(what.find("128x128x128 voxels needs 16 MiB"), std::string::npos) << what;
    EXPECT_NE(what.find("budget of 20 MiB"), std::string::npos) << what;
  }
  maps::MapperOptions fits;
  fits.dims = {64, 64, 64};  // 2 MiB and the slab
  maps::Mapper m(c, fits);
  EXPECT_FALSE(m.started());
}

TEST_P(Mappers, RefusesFramesThatAreNotTriples) {
  maps::Mapper mapper(ctx(), small_roi(false));
  const std::vector<double> pts{1, 2, 3, 4, 5, 6}, one{0, 0, 20}, bad{1, 2};
  maps::MapperFrame f;
  f.points = bad;
  f.origins = one;
  EXPECT_THROW(mapper.insert(f), Error);
  f.points = pts;
  f.origins = std::span<const double>(pts).first(5);
  EXPECT_THROW(mapper.insert(f), Error);
  f.origins = one;  // one sensor position for every ray is fine
  EXPECT_NO_THROW(mapper.insert(f));
  EXPECT_TRUE(mapper.started());
}

// Issue 10 §3: a NaN, Inf or 3e38 coordinate in point 0 of frame 0 or frame 1
// costs that one ray. With a NaN/Inf the map equals the map of the same flight
// without that point (the same median, the same ground); with 3e38 (finite, so
// it is among the origins the median is taken of) in frame 1 too; in frame 0 its
// point is among the ground candidates, so only the placement in x, y is exact.
TEST_P(Mappers, ABadCoordinateCostsThatRayNotTheFrame) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const auto flight = generated_flight(4, 1200);
  std::uint64_t clean_visits = 0;
  {
    maps::Mapper clean(ctx(), small_roi(false));
    for (const auto& f : flight) clean.insert(frame_of(f));
    clean_visits = clean.totals().visits;
  }
  struct Case {
    double value;
    std::size_t coordinate;  // 0: origin x, 1: point x, 2: point z
  };
  for (const Case c : {Case{nan, 0}, Case{inf, 0}, Case{-inf, 0}, Case{3e38, 0}, Case{nan, 1}, Case{inf, 2}})
    for (std::size_t k : {0u, 1u}) {
      SCOPED_TRACE("value " + std::to_string(c.value) + " coordinate " + std::to_string(c.coordinate) + " frame " +
                   std::to_string(k));
      auto bad = flight, without = flight;
      if (c.coordinate == 0) bad[k].origins[0] = c.value;
      else bad[k].points[c.coordinate == 1 ? 0 : 2] = c.value;
      without[k].points.erase(without[k].points.begin(), without[k].points.begin() + 3);
      without[k].origins.erase(without[k].origins.begin(), without[k].origins.begin() + 3);
      maps::Mapper mb(ctx(), small_roi(false)), mw(ctx(), small_roi(false));
      for (std::size_t f = 0; f < flight.size(); ++f) {
        maps::MapperFrameStats sb, sw;
        ASSERT_NO_THROW(sb = mb.insert(frame_of(bad[f])));
        sw = mw.insert(frame_of(without[f]));
        EXPECT_EQ(sb.rays[ops::kRaysIn], flight[f].points.size() / 3);
        const std::uint32_t dropped = sb.rays[ops::kDroppedNonFinite] + sb.rays[ops::kDroppedFar];
        EXPECT_EQ(dropped, f == k ? 1u : 0u) << "frame " << f;
        const bool exact = std::isnan(c.value) || std::isinf(c.value) || k == 1;
        if (!exact) continue;
        sb.rays[ops::kRaysIn] -= f == k;
        sb.rays[ops::kDroppedNonFinite] = sb.rays[ops::kDroppedFar] = 0;
        EXPECT_EQ(sb.rays, sw.rays) << "frame " << f;
        EXPECT_EQ(sb.scrolled, sw.scrolled) << "frame " << f;
      }
      EXPECT_EQ(mb.totals().dropped, 1u);
      EXPECT_EQ(mb.grid().origin()[0], mw.grid().origin()[0]);
      EXPECT_EQ(mb.grid().origin()[1], mw.grid().origin()[1]);
      EXPECT_LE(std::abs(mb.grid().origin()[2] - mw.grid().origin()[2]), 1);
      EXPECT_GT(mb.totals().visits, clean_visits * 9 / 10);
      if (std::isnan(c.value) || std::isinf(c.value) || k == 1) {
        EXPECT_EQ(mb.totals().visits, mw.totals().visits);
        mb.spill();
        mw.spill();
        EXPECT_EQ(active(mb.store(), "hits"), active(mw.store(), "hits"));
      }
    }
}

TEST_P(Mappers, AFrameWithoutAFiniteRayChangesNothingAndCountsItsRays) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto flight = generated_flight(2, 300);
  for (std::size_t i = 0; i < flight[0].origins.size(); i += 3) flight[0].origins[i + 1] = nan;
  maps::Mapper mapper(ctx(), small_roi(false));
  const auto st = mapper.insert(frame_of(flight[0]));
  EXPECT_FALSE(mapper.started()) << "nothing to place the ROI by";
  EXPECT_EQ(st.rays[ops::kRaysIn], 300u);
  EXPECT_EQ(st.rays[ops::kDroppedNonFinite], 300u);
  EXPECT_EQ(st.rays[ops::kPassVisits] + st.rays[ops::kHitVisits], 0u);
  const auto next = mapper.insert(frame_of(flight[1]));  // the next frame places it
  EXPECT_TRUE(mapper.started());
  EXPECT_GT(next.rays[ops::kHitVisits], 0u);
  EXPECT_EQ(mapper.totals().dropped, 300u);
  // One sensor position for every ray, not finite: every ray counted, the map unchanged.
  const std::vector<double> one{0, nan, 20};
  maps::MapperFrame f = frame_of(flight[1]);
  f.origins = one;
  const auto all = mapper.insert(f);
  EXPECT_EQ(all.rays[ops::kDroppedNonFinite], 300u);
  EXPECT_FALSE(all.scrolled);
  // A sensor position given explicitly must be finite.
  f = frame_of(flight[1]);
  f.sensor = WorldPoint{0, nan, 20};
  EXPECT_THROW(mapper.insert(f), Error);
}

UMWELT_INSTANTIATE_BACKENDS(Mappers);

}  // namespace
}  // namespace umwelt::test
