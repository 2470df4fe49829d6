// Our point-cloud files against independent implementations, run as child
// processes through tests/io/peers.py: Open3D (PLY, PCD) and laspy (LAS).
// Without a peer the tests skip, and fail under UMWELT_REQUIRE_PEERS=1 (CI).
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <sys/wait.h>

#include "cloud_util.hpp"
#include "support/backends.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/io/point_cloud.hpp"

namespace {
using namespace umwelt;
using io::PointCloud;
using test::scratch;

// Runs peers.py: its exit status (3: the peer's module is missing).
int run_peer(const std::string& args) {
  const std::string cmd = std::string(UMWELT_PYTHON) + " " + UMWELT_IO_PEERS_PY + " " + args;
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
// Skips the test when the peer is missing, or fails it under UMWELT_REQUIRE_PEERS=1.
#define PEER(args)                                                                                     \
  do {                                                                                                 \
    const int status_ = run_peer(args);                                                                \
    if (status_ == 3) {                                                                                \
      if (test::peers_required()) FAIL() << "UMWELT_REQUIRE_PEERS=1 but a peer is missing: " << args; \
      GTEST_SKIP() << "peer not installed";                                                            \
    }                                                                                                  \
    ASSERT_EQ(status_, 0) << "peers.py " << args;                                                      \
  } while (0)

// An n x cols float64 .npy written by peers.py.
std::vector<double> load_f64(const std::string& path, std::size_t& rows, std::size_t cols) {
  const io::NpyArray a = io::read_npy(path);
  EXPECT_EQ(a.type, io::NpyType::f64);
  EXPECT_EQ(a.shape.size(), 2u);
  EXPECT_EQ(a.shape.size() == 2 ? a.shape[1] : 0, cols);
  rows = a.shape.empty() ? 0 : a.shape[0];
  std::vector<double> v(a.bytes.size() / 8);
  std::memcpy(v.data(), a.bytes.data(), v.size() * 8);
  return v;
}

TEST(PeersOpen3d, ReadsOurPlyAndPcd) {
  test::Columns cols;
  cols.origin = false;
  const PointCloud c = test::random_cloud(300, 21, io::CoordType::f32, cols);
  const std::pair<std::string, void (*)(const std::string&, const PointCloud&)> files[] = {
      {"ours_le.ply", [](const std::string& p, const PointCloud& k) { io::write_ply(p, k, io::PlyFormat::binary_little_endian); }},
      {"ours_be.ply", [](const std::string& p, const PointCloud& k) { io::write_ply(p, k, io::PlyFormat::binary_big_endian); }},
      {"ours_ascii.ply", [](const std::string& p, const PointCloud& k) { io::write_ply(p, k, io::PlyFormat::ascii); }},
      {"ours_ascii.pcd", [](const std::string& p, const PointCloud& k) { io::write_pcd(p, k, io::PcdFormat::ascii); }},
      {"ours_binary.pcd", [](const std::string& p, const PointCloud& k) { io::write_pcd(p, k, io::PcdFormat::binary); }},
      {"ours_compressed.pcd",
       [](const std::string& p, const PointCloud& k) { io::write_pcd(p, k, io::PcdFormat::binary_compressed); }},
  };
  for (const auto& [name, write] : files) {
    SCOPED_TRACE(name);
    write(scratch(name), c);
    PEER("o3d-read " + scratch(name) + " " + scratch(name + ".npy"));
    std::size_t n = 0;
    const auto v = load_f64(scratch(name + ".npy"), n, 6);
    ASSERT_EQ(n, c.size());
    for (std::size_t i = 0; i < n; ++i) {
      // Binary f32 values are exact in Open3D's f64; ascii (9 digits) it parses as f64.
      const double tol = name.find("ascii") != std::string::npos ? 1e-5 : 0.0;
      ASSERT_NEAR(v[6 * i + 0], c.x[i], tol) << i;
      ASSERT_NEAR(v[6 * i + 1], c.y[i], tol) << i;
      ASSERT_NEAR(v[6 * i + 2], c.z[i], tol) << i;
      const double rgb[3] = {double(c.rgb[i] >> 16 & 255), double(c.rgb[i] >> 8 & 255), double(c.rgb[i] & 255)};
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(v[6 * i + 3 + k], rgb[k], 1e-6) << i;
    }
  }
}

TEST(PeersOpen3d, WeReadWhatOpen3dWrote) {
  PEER("o3d-write " + scratch(""));
  std::size_t n = 0;
  const auto v = load_f64(scratch("o3d.npy"), n, 6);
  ASSERT_EQ(n, 500u);
  for (const char* name : {"o3d.ply", "o3d.ascii.ply", "o3d.pcd", "o3d.ascii.pcd", "o3d.compressed.pcd"}) {
    SCOPED_TRACE(name);
    const PointCloud c = io::read_point_cloud(scratch(name));
    ASSERT_EQ(c.size(), n);
    ASSERT_EQ(c.rgb.size(), n);
    for (std::size_t i = 0; i < n; ++i) {
      // Open3D stores PCD coordinates as f32 and ascii at limited precision.
      const double tol = 1e-4;
      ASSERT_NEAR(c.x[i], v[6 * i + 0], tol) << i;
      ASSERT_NEAR(c.y[i], v[6 * i + 1], tol) << i;
      ASSERT_NEAR(c.z[i], v[6 * i + 2], tol) << i;
      const std::uint32_t want = std::uint32_t(v[6 * i + 3]) << 16 | std::uint32_t(v[6 * i + 4]) << 8 | std::uint32_t(v[6 * i + 5]);
      ASSERT_EQ(c.rgb[i], want) << i;
    }
  }
}

TEST(PeersLaspy, ReadsOurLas) {
  for (int minor : {2, 4})
    for (bool rgb : {false, true}) {
      test::Columns cols;
      cols.origin = cols.range = false;
      cols.rgb = rgb;
      const PointCloud c = test::random_cloud(400, 31, io::CoordType::f64, cols);
      const std::string name = "ours" + std::to_string(minor) + (rgb ? "rgb" : "") + ".las";
      SCOPED_TRACE(name);
      io::LasOptions o;
      o.minor_version = minor;
      io::write_las(scratch(name), c, o);
      PEER("las-read " + scratch(name) + " " + scratch(name + ".npy"));
      std::size_t n = 0;
      const auto v = load_f64(scratch(name + ".npy"), n, 9);
      ASSERT_EQ(n, c.size());
      for (std::size_t i = 0; i < n; ++i) {
        const double* r = &v[9 * i];
        ASSERT_NEAR(r[0], c.x[i], 0.0005 + 1e-9) << i;
        ASSERT_NEAR(r[1], c.y[i], 0.0005 + 1e-9) << i;
        ASSERT_NEAR(r[2], c.z[i], 0.0005 + 1e-9) << i;
        ASSERT_EQ(r[3], c.intensity[i]) << i;
        ASSERT_EQ(r[4], c.label[i]) << i;
        ASSERT_EQ(r[5], c.return_number[i]) << i;
        ASSERT_EQ(r[6], c.num_returns[i]) << i;
        ASSERT_EQ(r[7], c.timestamp[i]) << i;
        ASSERT_EQ(r[8], rgb ? double(c.rgb[i]) : 0.0) << i;
      }
    }
}

TEST(PeersLaspy, WeReadWhatLaspyWrote) {
  PEER("las-write " + scratch(""));
  for (int fmt : {0, 1, 2, 3, 6, 7, 8}) {
    const std::string base = scratch("laspy_fmt" + std::to_string(fmt));
    SCOPED_TRACE(base);
    std::size_t n = 0;
    const auto v = load_f64(base + ".npy", n, 9);
    const PointCloud c = io::read_point_cloud(base + ".las");
    ASSERT_EQ(c.size(), n);
    const bool time = fmt == 1 || fmt == 3 || fmt >= 6, rgb = fmt == 2 || fmt == 3 || fmt >= 7;
    EXPECT_EQ(c.timestamp.size(), time ? n : 0u);
    EXPECT_EQ(c.rgb.size(), rgb ? n : 0u);
    for (std::size_t i = 0; i < n; ++i) {
      const double* r = &v[9 * i];
      // Same integers, same scale and offset: the same doubles up to rounding of the multiply-add.
      ASSERT_NEAR(c.x[i], r[0], 1e-9) << i;
      ASSERT_NEAR(c.y[i], r[1], 1e-9) << i;
      ASSERT_NEAR(c.z[i], r[2], 1e-9) << i;
      ASSERT_EQ(c.intensity[i], r[3]) << i;
      ASSERT_EQ(c.label[i], r[4]) << i;
      ASSERT_EQ(c.return_number[i], r[5]) << i;
      ASSERT_EQ(c.num_returns[i], r[6]) << i;
      if (time) {
        ASSERT_EQ(c.timestamp[i], r[7]) << i;
      }
      if (rgb) {
        ASSERT_EQ(c.rgb[i], r[8]) << i;
      }
    }
  }
}

}  // namespace
