// The point-cloud readers and writers on their own: round trips, detection,
// NaN/Inf, truncated and malformed files, absurd sizes, LZF.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "cloud_util.hpp"
#include "umwelt/error.hpp"
#include "umwelt/io/point_cloud.hpp"

namespace {
using namespace umwelt;
using io::PointCloud;
using test::random_cloud;
using test::scratch;

std::vector<unsigned char> slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void spit(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// Every column equal (exactly: binary, or ascii at round-trip precision).
void expect_same(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.intensity, b.intensity);
  EXPECT_EQ(a.label, b.label);
  EXPECT_EQ(a.origin_x, b.origin_x);
  EXPECT_EQ(a.origin_y, b.origin_y);
  EXPECT_EQ(a.origin_z, b.origin_z);
  EXPECT_EQ(a.range, b.range);
  EXPECT_EQ(a.return_number, b.return_number);
  EXPECT_EQ(a.num_returns, b.num_returns);
  EXPECT_EQ(a.timestamp, b.timestamp);
  EXPECT_EQ(a.rgb, b.rgb);
}

// The Error a parse of these bytes throws (fails the test when none).
std::string parse_error(PointCloud (*parse)(const void*, std::size_t, const std::string&), const std::string& bytes) {
  try {
    parse(bytes.data(), bytes.size(), "bad.file");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << bytes.substr(0, 400);
  return "";
}

struct Case {
  const char* name;
  void (*write)(const std::string&, const PointCloud&);
};
const Case cases[] = {
    {"ply_ascii", [](const std::string& p, const PointCloud& c) { io::write_ply(p, c, io::PlyFormat::ascii); }},
    {"ply_le", [](const std::string& p, const PointCloud& c) { io::write_ply(p, c, io::PlyFormat::binary_little_endian); }},
    {"ply_be", [](const std::string& p, const PointCloud& c) { io::write_ply(p, c, io::PlyFormat::binary_big_endian); }},
    {"pcd_ascii", [](const std::string& p, const PointCloud& c) { io::write_pcd(p, c, io::PcdFormat::ascii); }},
    {"pcd_binary", [](const std::string& p, const PointCloud& c) { io::write_pcd(p, c, io::PcdFormat::binary); }},
    {"pcd_compressed", [](const std::string& p, const PointCloud& c) { io::write_pcd(p, c, io::PcdFormat::binary_compressed); }},
};

TEST(PointCloudIo, RoundTripEveryFormatAndColumnSet) {
  for (const Case& k : cases)
    for (auto t : {io::CoordType::f32, io::CoordType::f64})
      for (int subset = 0; subset < 3; ++subset) {
        test::Columns cols;
        if (subset == 1) cols = {false, true, false, false, true, false, true};  // labels, returns, colour
        if (subset == 2) cols = {false, false, false, false, false, false, false};  // xyz only
        const PointCloud c = random_cloud(1000, 7 + subset, t, cols);
        // A file name without a known extension: detection by content.
        const std::string path = scratch(std::string("rt_") + k.name + ".bin");
        k.write(path, c);
        SCOPED_TRACE(std::string(k.name) + (t == io::CoordType::f32 ? " f32" : " f64") + " subset " + std::to_string(subset));
        const PointCloud r = io::read_point_cloud(path);
        expect_same(c, r);
        EXPECT_EQ(r.coord_type, c.coord_type);
        EXPECT_EQ(r.dropped_nonfinite, 0u);
        EXPECT_TRUE(r.warnings.empty());
      }
}

TEST(PointCloudIo, BinaryBigEndianDiffersFromLittleButReadsTheSame) {
  const PointCloud c = random_cloud(50, 3);
  io::write_ply(scratch("le.ply"), c, io::PlyFormat::binary_little_endian);
  io::write_ply(scratch("be.ply"), c, io::PlyFormat::binary_big_endian);
  EXPECT_NE(slurp(scratch("le.ply")), slurp(scratch("be.ply")));
  expect_same(io::read_point_cloud(scratch("be.ply")), c);
}

TEST(PointCloudIo, LasRoundTripToItsScale) {
  for (int minor : {2, 4})
    for (bool rgb : {false, true}) {
      test::Columns cols;
      cols.origin = cols.range = false;  // LAS has no such fields
      cols.rgb = rgb;
      PointCloud c = random_cloud(2000, 11, io::CoordType::f64, cols);
      const std::string path = scratch("rt" + std::to_string(minor) + (rgb ? "rgb" : "") + ".las");
      io::LasOptions o;
      o.minor_version = minor;
      o.scale = 0.001;
      io::write_las(path, c, o);
      const PointCloud r = io::read_point_cloud(path);
      SCOPED_TRACE(path);
      ASSERT_EQ(r.size(), c.size());
      for (std::size_t i = 0; i < c.size(); ++i) {
        ASSERT_NEAR(r.x[i], c.x[i], 0.0005 + 1e-9);
        ASSERT_NEAR(r.y[i], c.y[i], 0.0005 + 1e-9);
        ASSERT_NEAR(r.z[i], c.z[i], 0.0005 + 1e-9);
      }
      EXPECT_EQ(r.intensity, c.intensity);
      EXPECT_EQ(r.label, c.label);
      EXPECT_EQ(r.return_number, c.return_number);
      EXPECT_EQ(r.num_returns, c.num_returns);
      EXPECT_EQ(r.timestamp, c.timestamp);
      EXPECT_EQ(r.rgb, c.rgb);
    }
}

TEST(PointCloudIo, NonFiniteCoordinatesAreDroppedAndCounted) {
  PointCloud c = random_cloud(20, 5);
  c.x[3] = std::numeric_limits<double>::quiet_NaN();
  c.y[7] = std::numeric_limits<double>::infinity();
  c.z[19] = -std::numeric_limits<double>::infinity();
  for (const Case& k : cases) {
    const std::string path = scratch(std::string("nan_") + k.name);
    k.write(path, c);
    const PointCloud r = io::read_point_cloud(path);
    SCOPED_TRACE(k.name);
    EXPECT_EQ(r.size(), 17u);
    EXPECT_EQ(r.dropped_nonfinite, 3u);
    ASSERT_EQ(r.warnings.size(), 1u);
    EXPECT_NE(r.warnings[0].find("dropped 3 points with NaN or Inf"), std::string::npos) << r.warnings[0];
    EXPECT_EQ(r.label.size(), 17u);
    EXPECT_EQ(r.x[3], c.x[4]);  // the rows after a dropped one move up, with their other columns
    EXPECT_EQ(r.label[3], c.label[4]);
  }
}

TEST(PointCloudIo, EveryTruncationOfABinaryFileIsAClearError) {
  const PointCloud c = random_cloud(40, 9);
  const std::pair<const char*, PointCloud (*)(const void*, std::size_t, const std::string&)> kinds[] = {
      {"ply_le", io::parse_ply}, {"pcd_binary", io::parse_pcd}, {"pcd_compressed", io::parse_pcd}};
  for (const auto& [name, parse] : kinds) {
    for (const Case& k : cases)
      if (std::string(k.name) == name) k.write(scratch("trunc"), c);
    const auto bytes = slurp(scratch("trunc"));
    for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
      const std::string s(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
      const std::string e = parse_error(parse, s);
      ASSERT_NE(e.find("bad.file: "), std::string::npos) << name << " cut " << cut << ": " << e;
    }
  }
  // LAS: cut inside the header and inside the points.
  io::write_las(scratch("trunc.las"), c);
  const auto las = slurp(scratch("trunc.las"));
  for (std::size_t cut : {std::size_t(0), std::size_t(100), std::size_t(226), las.size() - 1}) {
    const std::string e = parse_error(io::parse_las, std::string(las.begin(), las.begin() + std::ptrdiff_t(cut)));
    EXPECT_TRUE(e.find("truncated") != std::string::npos || e.find("signature") != std::string::npos) << e;
  }
}

TEST(PointCloudIo, MalformedHeadersNameTheCause) {
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  EXPECT_NE(parse_error(io::parse_ply, ply + "1 2 3\n").find("header says 2 vertices, the file has 1"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, ply + "1 2 3\n4 5\n").find("line 9 (vertex 1) has 2 values"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, ply + "1 2 3\n4 five 6\n").find("'five' is not a number"), std::string::npos);
  std::string t = ply;
  t.replace(t.find("float y"), 7, "float128 y");
  EXPECT_NE(parse_error(io::parse_ply, t).find("unknown property type 'float128'"), std::string::npos);
  t = ply;
  t.replace(t.find("property float z\n"), 17, "");
  EXPECT_NE(parse_error(io::parse_ply, t + "1 2\n3 4\n").find("no x, y and z"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, "ply\nformat ascii 1.0\nelement vertex 1\n").find("no end_header"), std::string::npos);
  // Binary: the byte offset where the vertices were expected.
  std::string b = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  const std::string e = parse_error(io::parse_ply, b + std::string(30, '\0'));
  EXPECT_NE(e.find("3 vertices of 12 bytes from byte " + std::to_string(b.size()) + ", the file has 30"), std::string::npos) << e;

  const std::string pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n";
  EXPECT_NE(parse_error(io::parse_pcd, pcd + "POINTS 3\nDATA ascii\n1 2 3\n").find("POINTS 3 != WIDTH x HEIGHT 2 x 1"), std::string::npos);
  std::string q = pcd;
  q.replace(q.find("TYPE F F F"), 10, "TYPE F Q F");
  EXPECT_NE(parse_error(io::parse_pcd, q + "DATA ascii\n").find("unknown field type 'Q' of y"), std::string::npos);
  q = pcd;
  q.replace(q.find("SIZE 4 4 4"), 10, "SIZE 4 3 4");
  EXPECT_NE(parse_error(io::parse_pcd, q + "DATA binary\n").find("field y has unknown type F3"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_pcd, pcd + "DATA ascii\n1 2 3\n").find("header says 2 points, the file has 1"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_pcd, pcd + "DATA lzma\n").find("unknown DATA kind 'lzma'"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_pcd, pcd).find("no DATA line"), std::string::npos);
}

TEST(PointCloudIo, AbsurdSizesAreRefusedBeforeAllocating) {
  // Would need exabytes; must fail on the size check, not in the allocator.
  const std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\n"
                          "property double x\nproperty double y\nproperty double z\nend_header\n";
  EXPECT_NE(parse_error(io::parse_ply, ply + "abc").find("vertices of 24 bytes"), std::string::npos);
  const std::string pcd = "FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nWIDTH 100000000000\nHEIGHT 1000\n";
  EXPECT_NE(parse_error(io::parse_pcd, pcd + "DATA binary\n").find("truncated"), std::string::npos);
  const std::string pcd2 = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100000000\nHEIGHT 1\nDATA binary_compressed\n";
  std::string sizes(8, '\0');
  const std::uint32_t packed = 10, plain = 1200000000;
  std::memcpy(sizes.data(), &packed, 4);
  std::memcpy(sizes.data() + 4, &plain, 4);
  EXPECT_NE(parse_error(io::parse_pcd, pcd2 + sizes + std::string(10, 'x')).find("is absurd"), std::string::npos);
  // LAS claiming 2^40 points of 20 bytes.
  io::write_las(scratch("absurd.las"), random_cloud(3, 1, io::CoordType::f64, {false, false, false, false, false, false, false}),
                {4, 0.01});
  auto las = slurp(scratch("absurd.las"));
  const std::uint64_t huge = std::uint64_t(1) << 40;
  std::memcpy(las.data() + 247, &huge, 8);
  EXPECT_NE(parse_error(io::parse_las, std::string(las.begin(), las.end())).find("1099511627776 points"), std::string::npos);
}

TEST(PointCloudIo, CompressedLasIsRefusedWithTheLaszipHint) {
  io::write_las(scratch("plain.las"), random_cloud(3, 1, io::CoordType::f64));
  auto las = slurp(scratch("plain.las"));
  las[104] |= 0x80;  // how LASzip marks its point data
  const std::string e = parse_error(io::parse_las, std::string(las.begin(), las.end()));
  EXPECT_NE(e.find("compressed LAS is not supported, decompress with laszip"), std::string::npos) << e;
  spit(scratch("x.laz"), "LASF");
  try {
    io::read_point_cloud(scratch("x.laz"));
    ADD_FAILURE() << "read a .laz";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("x.laz: compressed LAS is not supported"), std::string::npos);
  }
}

TEST(PointCloudIo, UnknownContentAndMissingFiles) {
  spit(scratch("junk.xyz"), "1 2 3\n");
  EXPECT_THROW(io::read_point_cloud(scratch("junk.xyz")), Error);
  try {
    io::read_point_cloud(scratch("does-not-exist.ply"));
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::io);
  }
}

TEST(PointCloudIo, PlyElementsBeforeTheVerticesAreSkipped) {
  // A face element with lists first, then the vertices; and a float "rgb"-less colour as red/green/blue.
  std::string b = "ply\nformat binary_big_endian 1.0\nelement face 2\nproperty list uchar int vertex_indices\n"
                  "element vertex 1\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\n"
                  "property uchar green\nproperty uchar blue\nproperty short extra\nend_header\n";
  auto be = [](double v) {
    std::string s(8, '\0');
    std::memcpy(s.data(), &v, 8);
    return std::string(s.rbegin(), s.rend());
  };
  b += std::string("\x01\0\0\0\x07", 5) + std::string("\x02\0\0\0\x01\0\0\0\x02", 9);
  b += be(1.5) + be(-2.25) + be(1e10) + "\x10\x20\x30" + "zz";
  const PointCloud c = io::parse_ply(b.data(), b.size(), "faces.ply");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.x[0], 1.5);
  EXPECT_EQ(c.y[0], -2.25);
  EXPECT_EQ(c.z[0], 1e10);
  ASSERT_EQ(c.rgb.size(), 1u);
  EXPECT_EQ(c.rgb[0], 0x102030u);
  // An element of no properties and an absurd count is skipped at once; a fixed one is checked.
  std::string empty = b;
  empty.insert(empty.find("element face"), "element nothing 18446744073709551615\n");
  EXPECT_EQ(io::parse_ply(empty.data(), empty.size(), "empty.ply").size(), 1u);
  std::string fixed = b;
  fixed.insert(fixed.find("element face"), "element pad 1000000000\nproperty int pad\n");
  EXPECT_NE(parse_error(io::parse_ply, fixed).find("truncated in element pad"), std::string::npos);
  // A list that claims more than the file holds.
  std::string bad = b;
  bad[bad.find("end_header\n") + 11] = '\x7f';
  EXPECT_NE(parse_error(io::parse_ply, bad).find("runs past the end"), std::string::npos);
}

// Every element is checked to the end of the file, also those after the vertices:
// valid vertices followed by a malformed face are an error, not a silent success.
TEST(PointCloudIo, PlyElementsAfterTheVerticesAreChecked) {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                           "0 0 0\n1 0 0\n0 1 0\n";
  const std::string good = head + "3 0 1 2\n3 2 1 0\n";
  EXPECT_EQ(io::parse_ply(good.data(), good.size(), "good.ply").size(), 3u);
  const std::string negative = head + "3 0 1 2\n-1 2 1 0\n";
  EXPECT_NE(parse_error(io::parse_ply, negative).find("bad.file: line 14 (face 1): list 'vertex_indices' has a negative count (-1)"),
            std::string::npos)
      << parse_error(io::parse_ply, negative);
  EXPECT_NE(parse_error(io::parse_ply, head + "3 0 1 2\n").find("truncated: element face 1 missing"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, head + "3 0 1 2\n4 0 1 2\n").find("has count 4, the line has 3 values"),
            std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, head + "3 0 1 2\n3 0 1 2 9\n").find("has 5 values, the header declares 4"),
            std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, head + "3 0 1 2\n3 0 one 2\n").find("'one' is not a number"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, head + "3 0 1 2\n2.5 0 1\n").find("not a whole number"), std::string::npos);
  // Lines past the last element are a warning, as bytes past it are in binary files.
  const std::string extra = good + "7 7 7\n";
  const PointCloud c = io::parse_ply(extra.data(), extra.size(), "extra.ply");
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_NE(c.warnings[0].find("1 lines after the last element ignored"), std::string::npos) << c.warnings[0];

  // Binary: a signed list count below zero, and a list past the end, after the vertices.
  std::string b = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                  "property float z\nelement face 1\nproperty list char int vertex_indices\nend_header\n";
  b += std::string(12, '\0');
  EXPECT_NE(parse_error(io::parse_ply, b + "\xff").find("list 'vertex_indices' in element face 0 at byte"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, b + "\xff").find("has a negative count (-1)"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, b + "\x02" + std::string(4, '\0')).find("runs past the end"), std::string::npos);
  EXPECT_NE(parse_error(io::parse_ply, b).find("truncated in element face 0"), std::string::npos);
  const std::string ok = b + "\x01" + std::string(4, '\0');
  EXPECT_EQ(io::parse_ply(ok.data(), ok.size(), "ok.ply").warnings.size(), 0u);
}

// Bytes of the file that reach a message are escaped (\xNN) and long runs cut, so
// a binary file cannot garble or drive the terminal.
TEST(PointCloudIo, FileBytesInMessagesArePrintable) {
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  const std::string e = parse_error(io::parse_ply, ply + "1 \x1b[2J\x07 3\n");
  EXPECT_NE(e.find("'\\x1b[2J\\x07' is not a number"), std::string::npos) << e;
  const std::string keyword = parse_error(io::parse_ply, "ply\nformat ascii 1.0\n" + std::string(500, '\x9b') + "\n");
  EXPECT_NE(keyword.find("unknown header keyword '\\x9b\\x9b"), std::string::npos) << keyword;
  EXPECT_NE(keyword.find("... (500 bytes)'"), std::string::npos) << keyword;
  EXPECT_LT(keyword.size(), 400u);
  const std::string pcd = parse_error(io::parse_pcd, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F \x1b[0m\n");
  EXPECT_NE(pcd.find("unknown field type '\\x1b[0m' of z"), std::string::npos) << pcd;
  for (const std::string& m : {e, keyword, pcd})
    for (char ch : m) EXPECT_TRUE(ch >= 0x20 && ch < 0x7f) << int(ch) << " in " << m;
}

TEST(Lzf, RoundTripAndCorruptStreams) {
  std::mt19937 rng(3);
  for (std::size_t n : {0, 1, 2, 3, 31, 32, 33, 1000, 100000}) {
    std::vector<unsigned char> in(n);
    for (std::size_t i = 0; i < n; ++i) in[i] = static_cast<unsigned char>(i % 50 == 0 ? rng() : i / 300);
    const auto packed = io::lzf_compress(in.data(), n);
    std::vector<unsigned char> out(n);
    ASSERT_TRUE(io::lzf_decompress(packed.data(), packed.size(), out.data(), n)) << n;
    EXPECT_EQ(out, in);
    if (n >= 1000) {
      EXPECT_LT(packed.size(), n / 2);  // repetitive data does compress
    }
    if (n > 0) {
      EXPECT_FALSE(io::lzf_decompress(packed.data(), packed.size(), out.data(), n - 1));
      EXPECT_FALSE(io::lzf_decompress(packed.data(), packed.size() - 1, out.data(), n));
    }
  }
  const unsigned char backref_before_start[] = {0x20, 0x05};  // copies from before the output
  unsigned char out[8];
  EXPECT_FALSE(io::lzf_decompress(backref_before_start, 2, out, 3));
}

}  // namespace
