// Georeferenced coordinates on every backend: the same rays mapped near the
// origin and shifted by a UTM offset (+589 000 m, +4 477 000 m) give the same
// map, shifted by whole voxels: the VoxelGrid's counters and log-odds, its
// VDB store and the .vdb file written from it, and the ElevationMap. (In
// float32 world coordinates the offset alone has a 0.5 m step.)
#include <filesystem>
#include <map>
#include <memory>

#include "flight.hpp"
#include "support/backends.hpp"
#include "umwelt/maps/elevation_map.hpp"
#include "umwelt/maps/vdb_store.hpp"
#include "umwelt/maps/voxel_grid.hpp"

namespace umwelt::test {
namespace {

using maps::VoxelCoord;
using maps::WorldPoint;

constexpr WorldPoint kUtm{589000.0, 4477000.0, 0.0};
constexpr float kRes = 0.25f;
constexpr VoxelCoord kUtmVoxels{2356000, 17908000, 0};  // kUtm / kRes

using VoxelBits = std::map<VoxelCoord, std::uint32_t>;

// Every active voxel of a store's channel, moved back by `shift` voxels.
VoxelBits active(const maps::VdbStore& store, const std::string& channel, const VoxelCoord& shift = {0, 0, 0}) {
  VoxelBits out;
  store.for_each_active(channel, [&](const VoxelCoord& v, std::uint32_t bits) {
    out[{v[0] - shift[0], v[1] - shift[1], v[2] - shift[2]}] = bits;
  });
  return out;
}

maps::VoxelBox shifted(maps::VoxelBox b, const VoxelCoord& shift) {
  for (std::size_t a = 0; a < 3; ++a) b.lo[a] += shift[a];
  return b;
}

// The flight cast into a scrolling grid with a store attached (what leaves
// the ROI is spilled), then spilled whole.
struct GridRun {
  maps::VdbStore store{kRes};
  std::unique_ptr<maps::VoxelGrid> grid;
  std::vector<maps::VoxelGrid::ScanStats> stats;
};

std::unique_ptr<GridRun> run_grid(Context& ctx, const WorldPoint& offset) {
  auto run = std::make_unique<GridRun>();
  const auto flight = generated_flight(5, 1500, offset);
  const double cz = 4.0 + offset[2];  // the ROI spans z -1 .. 9 m: ground and roof
  run->grid = std::make_unique<maps::VoxelGrid>(ctx, WorldPoint{flight[0].sensor[0], flight[0].sensor[1], cz}, kRes,
                                                std::array<std::uint32_t, 3>{64, 56, 40}, maps::counter_channels(true, true));
  run->grid->set_store(&run->store);
  for (const FlightFrame& f : flight) {
    run->grid->scroll_to({f.sensor[0], f.sensor[1], cz}, 4);
    run->stats.push_back(run->grid->insert_scan(f.points, f.origins));
  }
  return run;
}

class Georeferenced : public BackendTest {};

TEST_P(Georeferenced, RayCastingAtUtmEqualsTheSameRaysAtTheOrigin) {
  const auto near = run_grid(ctx(), {0, 0, 0});
  const auto utm = run_grid(ctx(), kUtm);
  const maps::VoxelGrid &a = *near->grid, &b = *utm->grid;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(b.origin()[i], a.origin()[i] + kUtmVoxels[i]) << "axis " << i;
    EXPECT_EQ(b.world_origin()[i] - a.world_origin()[i], kUtm[i]) << "axis " << i;
  }
  // The device sees the same grid and the same rays.
  EXPECT_EQ(a.geometry().roi_min, b.geometry().roi_min);
  EXPECT_EQ(a.geometry().ring, b.geometry().ring);
  EXPECT_NE(a.geometry().ring, (std::array<std::uint32_t, 3>{0, 0, 0})) << "the grid should have scrolled";
  ASSERT_EQ(near->stats.size(), utm->stats.size());
  std::uint64_t visits = 0;
  for (std::size_t k = 0; k < near->stats.size(); ++k) {
    EXPECT_EQ(near->stats[k], utm->stats[k]) << "scan " << k;
    visits += near->stats[k][ops::kPassVisits] + near->stats[k][ops::kHitVisits];
  }
  EXPECT_GT(visits, 50000u);
  for (const char* ch : {"hits", "passes", "log_odds"}) {
    const auto da = a.read(ch, a.roi()).bits, db = b.read(ch, b.roi()).bits;
    EXPECT_EQ(da, db) << ch;
    std::size_t nonzero = 0;
    for (std::uint32_t v : da) nonzero += v != 0u;
    EXPECT_GT(nonzero, 1000u) << ch;
  }
  // A patch around the same world position (shifted) holds the same voxels.
  const WorldPoint c{12.3, 0.4, 6.1};
  const auto pa = maps::extract_patch(a, &near->store, "hits", c, 32);
  const auto pb = maps::extract_patch(b, &utm->store, "hits", {c[0] + kUtm[0], c[1] + kUtm[1], c[2] + kUtm[2]}, 32);
  EXPECT_EQ(pb.box, shifted(pa.box, kUtmVoxels));
  EXPECT_EQ(pa.bits, pb.bits);

  // The VDB store, in memory and as written and read back: the same voxels,
  // shifted by the whole-voxel offset.
  near->grid->spill();
  utm->grid->spill();
  const std::filesystem::path dir = std::filesystem::path(UMWELT_MAPS_SCRATCH) / "georeferenced";
  std::filesystem::create_directories(dir);
  const std::string name = GetParam().name;
  near->store.write((dir / (name + "_near.vdb")).string());
  utm->store.write((dir / (name + "_utm.vdb")).string());
  const maps::VdbStore near_file = maps::VdbStore::read((dir / (name + "_near.vdb")).string());
  const maps::VdbStore utm_file = maps::VdbStore::read((dir / (name + "_utm.vdb")).string());
  EXPECT_EQ(near->store.channel_names(), utm->store.channel_names());
  EXPECT_EQ(utm_file.channel_names(), near->store.channel_names());
  for (const std::string& ch : near->store.channel_names()) {
    const VoxelBits want = active(near->store, ch);
    if (ch != "marks") {
      EXPECT_GT(want.size(), 1000u) << ch;
    }
    EXPECT_EQ(active(utm->store, ch, kUtmVoxels), want) << ch;
    EXPECT_EQ(active(near_file, ch), want) << ch;
    EXPECT_EQ(active(utm_file, ch, kUtmVoxels), want) << ch;
  }
}

TEST_P(Georeferenced, ElevationMapAtUtmEqualsTheSameRaysAtTheOrigin) {
  std::vector<std::unique_ptr<maps::ElevationMap>> maps_at;
  std::vector<std::vector<maps::ElevationMap::ScanStats>> stats(2);
  for (const WorldPoint& offset : {WorldPoint{0, 0, 0}, kUtm}) {
    const auto flight = generated_flight(5, 1500, offset);
    auto m = std::make_unique<maps::ElevationMap>(ctx(), WorldPoint{flight[0].sensor[0], flight[0].sensor[1], offset[2]},
                                                  kRes, 96, 88);
    for (const FlightFrame& f : flight) {
      m->scroll_to({f.sensor[0], f.sensor[1], 0.0}, 4);
      stats[maps_at.size()].push_back(m->insert_scan(f.points, f.origins));
    }
    maps_at.push_back(std::move(m));
  }
  const maps::ElevationMap &a = *maps_at[0], &b = *maps_at[1];
  EXPECT_EQ(b.roi(), shifted(a.roi(), kUtmVoxels));
  EXPECT_EQ(b.world_origin()[0] - a.world_origin()[0], kUtm[0]);
  EXPECT_EQ(b.world_origin()[1] - a.world_origin()[1], kUtm[1]);
  EXPECT_EQ(a.world_origin()[2], 0.0) << "heights stay world z";
  EXPECT_EQ(a.geometry().roi_min, b.geometry().roi_min);
  EXPECT_NE(a.geometry().ring, (std::array<std::uint32_t, 3>{0, 0, 0})) << "the map should have scrolled";
  EXPECT_EQ(stats[0], stats[1]);
  const auto amax = a.max_z(a.roi()), bmax = b.max_z(b.roi()), amin = a.min_z(a.roi()), bmin = b.min_z(b.roi());
  ASSERT_EQ(amax.size(), bmax.size());
  std::size_t known = 0;
  float top = -INFINITY;
  for (std::size_t i = 0; i < amax.size(); ++i) {
    ASSERT_EQ(std::bit_cast<std::uint32_t>(amax[i]), std::bit_cast<std::uint32_t>(bmax[i])) << "max_z cell " << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(amin[i]), std::bit_cast<std::uint32_t>(bmin[i])) << "min_z cell " << i;
    known += std::isfinite(amax[i]);
    if (std::isfinite(amax[i])) top = std::max(top, amax[i]);
  }
  EXPECT_GT(known, amax.size() / 3);
  EXPECT_GT(top, 6.0f) << "the roof is in the map, at world height";
}

UMWELT_INSTANTIATE_BACKENDS(Georeferenced);

}  // namespace
}  // namespace umwelt::test
