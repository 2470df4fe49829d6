// VdbStore on its own: dense <-> VDB round trips bit for bit, zeros clear,
// memory is reported, and a written .vdb opens in vdb_print (OpenVDB's own
// tool) and reads back exactly.
#include <gtest/gtest.h>

#include <bit>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "support/backends.hpp"
#include "support/compare.hpp"
#include "support/write_faults.hpp"
#include "umwelt/maps/vdb_store.hpp"

namespace umwelt::test {
namespace {

using maps::DenseBlock;
using maps::VdbStore;
using maps::VoxelBox;

DenseBlock random_block(const VoxelBox& box, DType dtype, std::mt19937& rng) {
  DenseBlock b;
  b.box = box;
  b.dtype = dtype;
  std::uniform_real_distribution<float> f(-5.f, 5.f);
  for (std::size_t i = 0; i < box.count(); ++i) {
    const std::uint32_t r = static_cast<std::uint32_t>(rng());
    std::uint32_t v = dtype == DType::f32 ? std::bit_cast<std::uint32_t>(f(rng)) : r;
    if (r % 4 == 0) v = 0u;
    if (dtype == DType::f32 && r % 17 == 0) v = 0x80000000u;  // -0.f is kept, not background
    b.bits.push_back(v);
  }
  return b;
}

TEST(VdbStore, DenseRoundTripIsExact) {
  std::mt19937 rng(1);
  VdbStore s(0.25f);
  const DenseBlock a = random_block({{-13, 5, -40}, {21, 17, 9}}, DType::u32, rng);
  const DenseBlock f = random_block({{100, -3, 7}, {8, 33, 5}}, DType::f32, rng);
  const DenseBlock i = random_block({{-3, -3, -3}, {6, 6, 6}}, DType::i32, rng);
  s.store("hits", a);
  s.store("log_odds", f);
  s.store("signed", i);
  EXPECT_TRUE(all_equal(s.load("hits", a.box).bits, a.bits));
  EXPECT_TRUE(all_equal(s.load("log_odds", f.box).bits, f.bits));
  EXPECT_TRUE(all_equal(s.load("signed", i.box).bits, i.bits));
  EXPECT_EQ(s.dtype("hits"), DType::u32);
  EXPECT_EQ(s.dtype("log_odds"), DType::f32);
  EXPECT_EQ(s.dtype("signed"), DType::i32);
  std::size_t nonzero = 0;
  for (auto v : a.bits) nonzero += v != 0u;
  EXPECT_EQ(s.active_voxels("hits"), nonzero);
  // A box overlapping the stored one: stored values where it was, zeros elsewhere.
  const VoxelBox wider{{-15, 5, -40}, {4, 1, 1}};
  const auto w = s.load("hits", wider).bits;
  EXPECT_EQ(w[0], 0u);
  EXPECT_EQ(w[1], 0u);
  EXPECT_EQ(w[2], a.at(-13, 5, -40));
  EXPECT_EQ(w[3], a.at(-12, 5, -40));
  // Storing zeros clears and frees.
  const std::uint64_t full = s.bytes();
  DenseBlock zeros = a;
  std::fill(zeros.bits.begin(), zeros.bits.end(), 0u);
  s.store("hits", zeros);
  EXPECT_EQ(s.active_voxels("hits"), 0u);
  EXPECT_TRUE(all_equal(s.load("hits", a.box).bits, zeros.bits));
  s.compact();
  EXPECT_LT(s.bytes(), full);
  EXPECT_TRUE(all_equal(s.load("hits", a.box).bits, zeros.bits));
  EXPECT_THROW(s.store("hits", f), Error);  // dtype clash
  // Unknown channels load as zeros.
  EXPECT_TRUE(all_equal(s.load("nothing", a.box).bits, zeros.bits));
}

TEST(VdbStore, PatchAroundAWorldPosition) {
  std::mt19937 rng(2);
  VdbStore s(0.5f);
  const DenseBlock a = random_block({{-40, -40, -40}, {80, 80, 80}}, DType::u32, rng);
  s.store("hits", a);
  const DenseBlock p = s.extract_patch("hits", {3.2f, -7.9f, 0.1f}, 32);
  // Voxel of (3.2, -7.9, 0.1) at 0.5 m is (6, -16, 0); the patch starts 16 below.
  EXPECT_EQ(p.box.lo, (maps::VoxelCoord{-10, -32, -16}));
  EXPECT_EQ(p.box.size, (std::array<std::uint32_t, 3>{32, 32, 32}));
  for (std::int64_t z = p.box.lo[2]; z < p.box.hi(2); z += 5)
    for (std::int64_t y = p.box.lo[1]; y < p.box.hi(1); y += 3)
      for (std::int64_t x = p.box.lo[0]; x < p.box.hi(0); ++x) ASSERT_EQ(p.at(x, y, z), a.at(x, y, z));
  std::printf("VdbStore: %zu active voxels of 80^3 in %llu bytes (memUsage)\n", s.active_voxels("hits"),
              static_cast<unsigned long long>(s.bytes()));
}

// openvdb::io::File::close() reports no failed write: the store's own writer must.
TEST(VdbStore, FailedWriteThrowsAndLeavesNoFile) {
  std::mt19937 rng(5);
  VdbStore s(0.25f);
  s.store("hits", random_block({{0, 0, 0}, {64, 64, 32}}, DType::u32, rng));
  const std::filesystem::path d = fresh_folder("vdb");
  std::filesystem::create_symlink("/dev/full", d / "map.vdb");
  const std::string full = (d / "map.vdb").string();
  expect_write_error([&] { s.write(full); }, full, "No space left on device");
  EXPECT_EQ(names_in(d), std::set<std::string>{"map.vdb"});
  const std::string half = (d / "half.vdb").string();
  {
    FileSizeLimit limit(16 * 1024);
    expect_write_error([&] { s.write(half); }, half, "File too large");
  }
  EXPECT_EQ(names_in(d), std::set<std::string>{"map.vdb"});  // no truncated half.vdb, no temporary file
  s.write(half);
  EXPECT_GT(std::filesystem::file_size(half), 16u * 1024);
  EXPECT_EQ(VdbStore::read(half).active_voxels("hits"), s.active_voxels("hits"));
}

TEST(VdbStore, WritesFilesThatVdbPrintOpensAndReadsThemBack) {
  std::mt19937 rng(3);
  VdbStore s(0.25f);
  const DenseBlock h = random_block({{-20, 0, 3}, {30, 12, 8}}, DType::u32, rng);
  const DenseBlock q = random_block({{-20, 0, 3}, {30, 12, 8}}, DType::u32, rng);
  const DenseBlock l = random_block({{5, 5, 5}, {9, 9, 9}}, DType::f32, rng);
  s.store("hits", h);
  s.store("passes", q);
  s.store("log_odds", l);
  const std::filesystem::path dir = UMWELT_MAPS_SCRATCH;
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "map.vdb").string();
  s.write(path);

  const std::string listing = (dir / "vdb_print.txt").string();
  const std::string cmd = std::string(UMWELT_VDB_PRINT) + " -l '" + path + "' > '" + listing + "' 2>&1";
  if (std::string(UMWELT_VDB_PRINT).empty()) {
    if (peers_required()) FAIL() << "vdb_print not found (install libopenvdb-tools)";
    GTEST_SKIP() << "vdb_print not found";
  }
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(listing);
  std::stringstream text;
  text << in.rdbuf();
  const std::string out = text.str();
  for (const char* grid : {"Name: hits", "Name: passes", "Name: log_odds", "Tree_int32_5_4_3", "Tree_float_5_4_3"})
    EXPECT_NE(out.find(grid), std::string::npos) << grid << " not in:\n" << out;
  EXPECT_NE(out.find("voxel size: 0.25"), std::string::npos) << out;

  const VdbStore r = VdbStore::read(path);
  EXPECT_EQ(r.resolution(), 0.25f);
  EXPECT_EQ(r.channel_names(), (std::vector<std::string>{"hits", "log_odds", "passes"}));
  EXPECT_EQ(r.dtype("hits"), DType::u32);
  EXPECT_EQ(r.dtype("log_odds"), DType::f32);
  EXPECT_TRUE(all_equal(r.load("hits", h.box).bits, h.bits));
  EXPECT_TRUE(all_equal(r.load("passes", q.box).bits, q.bits));
  EXPECT_TRUE(all_equal(r.load("log_odds", l.box).bits, l.bits));
  EXPECT_THROW(VdbStore::read((dir / "missing.vdb").string()), Error);
}

}  // namespace
}  // namespace umwelt::test
