// Our PCD and PLY files against PCL (the reference implementation of PCD),
// both ways, including PCL's binary_compressed. Its own executable: PCL's
// headers compile slowly and pull in Boost.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <random>

#include "cloud_util.hpp"
#include "umwelt/io/point_cloud.hpp"

namespace {
using namespace umwelt;
using io::PointCloud;
using test::scratch;

PointCloud ours(unsigned seed) {
  test::Columns cols;
  cols.origin = cols.range = cols.returns = cols.time = false;  // PCL's point types have no such fields
  return test::random_cloud(400, seed, io::CoordType::f32, cols);
}

void expect_xyz_rgb_label(const PointCloud& c, const pcl::PointCloud<pcl::PointXYZRGBL>& p) {
  ASSERT_EQ(p.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_EQ(double(p[i].x), c.x[i]) << i;
    ASSERT_EQ(double(p[i].y), c.y[i]) << i;
    ASSERT_EQ(double(p[i].z), c.z[i]) << i;
    ASSERT_EQ(p[i].rgba & 0xffffffu, c.rgb[i]) << i;
    ASSERT_EQ(p[i].label, c.label[i]) << i;
  }
}

TEST(PeersPcl, ReadsOurPcd) {
  const PointCloud c = ours(41);
  for (auto f : {io::PcdFormat::ascii, io::PcdFormat::binary, io::PcdFormat::binary_compressed}) {
    const std::string path = scratch("ours_pcl_" + std::to_string(int(f)) + ".pcd");
    SCOPED_TRACE(path);
    io::write_pcd(path, c, f);
    pcl::PointCloud<pcl::PointXYZRGBL> rgbl;
    ASSERT_EQ(pcl::io::loadPCDFile(path, rgbl), 0);
    expect_xyz_rgb_label(c, rgbl);
    pcl::PointCloud<pcl::PointXYZI> xyzi;
    ASSERT_EQ(pcl::io::loadPCDFile(path, xyzi), 0);
    ASSERT_EQ(xyzi.size(), c.size());
    for (std::size_t i = 0; i < c.size(); ++i) ASSERT_EQ(xyzi[i].intensity, c.intensity[i]) << i;
  }
}

TEST(PeersPcl, ReadsOurPly) {
  const PointCloud c = ours(43);
  for (auto f : {io::PlyFormat::ascii, io::PlyFormat::binary_little_endian, io::PlyFormat::binary_big_endian}) {
    const std::string path = scratch("ours_pcl_" + std::to_string(int(f)) + ".ply");
    SCOPED_TRACE(path);
    io::write_ply(path, c, f);
    pcl::PointCloud<pcl::PointXYZRGB> rgb;
    ASSERT_EQ(pcl::io::loadPLYFile(path, rgb), 0);
    ASSERT_EQ(rgb.size(), c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
      ASSERT_EQ(double(rgb[i].x), c.x[i]) << i;
      ASSERT_EQ(double(rgb[i].z), c.z[i]) << i;
      ASSERT_EQ(rgb[i].rgba & 0xffffffu, c.rgb[i]) << i;
    }
    pcl::PointCloud<pcl::PointXYZI> xyzi;
    ASSERT_EQ(pcl::io::loadPLYFile(path, xyzi), 0);
    ASSERT_EQ(xyzi.size(), c.size());
    for (std::size_t i = 0; i < c.size(); ++i) ASSERT_EQ(xyzi[i].intensity, c.intensity[i]) << i;
  }
}

pcl::PointCloud<pcl::PointXYZRGBL> theirs(unsigned seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  pcl::PointCloud<pcl::PointXYZRGBL> p;
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointXYZRGBL q;
    q.x = u(rng);
    q.y = u(rng);
    q.z = u(rng);
    q.rgba = 0xff000000u | (rng() & 0xffffffu);
    q.label = rng() % 20;
    p.push_back(q);
  }
  // PCL writes NaN points of organised clouds as they are: we drop and count them.
  p[5].x = std::numeric_limits<float>::quiet_NaN();
  return p;
}

// PCL writes ascii floats with 8 significant digits.
void expect_read(const pcl::PointCloud<pcl::PointXYZRGBL>& p, const PointCloud& c, bool has_label, double tol) {
  ASSERT_EQ(c.size(), p.size() - 1);
  EXPECT_EQ(c.dropped_nonfinite, 1u);
  ASSERT_EQ(c.rgb.size(), c.size());
  for (std::size_t i = 0, j = 0; i < p.size(); ++i) {
    if (i == 5) continue;
    ASSERT_NEAR(c.x[j], double(p[i].x), tol) << i;
    ASSERT_NEAR(c.y[j], double(p[i].y), tol) << i;
    ASSERT_NEAR(c.z[j], double(p[i].z), tol) << i;
    ASSERT_EQ(c.rgb[j], p[i].rgba & 0xffffffu) << i;
    if (has_label) {
      ASSERT_EQ(c.label[j], p[i].label) << i;
    }
    ++j;
  }
}

TEST(PeersPcl, WeReadWhatPclWrote) {
  const auto p = theirs(5, 300);
  pcl::PCDWriter w;
  ASSERT_EQ(w.writeASCII(scratch("pcl_ascii.pcd"), p), 0);
  ASSERT_EQ(w.writeBinary(scratch("pcl_binary.pcd"), p), 0);
  ASSERT_EQ(w.writeBinaryCompressed(scratch("pcl_compressed.pcd"), p), 0);
  for (const char* name : {"pcl_ascii.pcd", "pcl_binary.pcd", "pcl_compressed.pcd"}) {
    SCOPED_TRACE(name);
    expect_read(p, io::read_point_cloud(scratch(name)), true, std::string(name).find("ascii") != std::string::npos ? 1e-4 : 0.0);
  }
  pcl::PLYWriter pw;
  ASSERT_EQ(pw.write(scratch("pcl_ascii.ply"), p, false), 0);
  ASSERT_EQ(pw.write(scratch("pcl_binary.ply"), p, true), 0);
  for (const char* name : {"pcl_ascii.ply", "pcl_binary.ply"}) {
    SCOPED_TRACE(name);
    expect_read(p, io::read_point_cloud(scratch(name)), true, std::string(name).find("ascii") != std::string::npos ? 1e-4 : 0.0);
  }
}

}  // namespace
