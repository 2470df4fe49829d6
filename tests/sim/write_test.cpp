// Pictures (OpenCV encodes, umwelt writes) and GeoTIFF DEMs (GDAL writes a
// temporary file, checked and read back) on a failing device and half-way
// through: an error naming the file and the cause, and no truncated file.
#include <gtest/gtest.h>

#include "support/write_faults.hpp"
#include "umwelt/io/dem.hpp"
#include "umwelt/sim/picture.hpp"

namespace umwelt::test {
namespace {
namespace fs = std::filesystem;

void picture(const std::string& p) {
  std::vector<std::uint8_t> px(3 * 640 * 480);
  for (std::size_t i = 0; i < px.size(); ++i) px[i] = static_cast<std::uint8_t>(i * 2654435761u >> 13);  // no compression
  sim::write_png(p, px, 640, 480, 3);
}
void dem(const std::string& p) {
  io::Dem d;
  d.width = d.height = 256;
  d.resolution = 1;
  d.z.resize(256 * 256);
  for (std::size_t i = 0; i < d.z.size(); ++i) d.z[i] = float(i % 977) * 0.25f;
  io::write_geotiff(p, d);
}

TEST(SimWrites, FullDeviceAndHalfWay) {
  const fs::path d = fresh_folder("sim");
  for (const auto& entry : {std::pair{"p.png", &picture}, std::pair{"d.tif", &dem}}) {
    const char* name = entry.first;  // not structured bindings: clang 14 cannot capture those
    const auto write = entry.second;
    SCOPED_TRACE(name);
    const std::string full = (d / ("full-" + std::string(name))).string();
    fs::create_symlink("/dev/full", full);
    expect_write_error([&] { write(full); }, full, "");
    EXPECT_TRUE(fs::is_symlink(full));
    const std::string half = (d / name).string();
    {
      FileSizeLimit limit(32 * 1024);
      expect_write_error([&] { write(half); }, half, "");
    }
    EXPECT_FALSE(fs::exists(half));
    write(half);
    EXPECT_GT(fs::file_size(half), 32u * 1024);
  }
  EXPECT_EQ(names_in(d), (std::set<std::string>{"d.tif", "full-d.tif", "full-p.png", "p.png"}));
}

TEST(SimWrites, PictureErrorsSayWhy) {
  const fs::path d = fresh_folder("sim-why");
  fs::create_symlink("/dev/full", d / "p.png");
  expect_write_error([&] { picture((d / "p.png").string()); }, (d / "p.png").string(), "No space left on device");
  FileSizeLimit limit(32 * 1024);
  expect_write_error([&] { picture((d / "q.png").string()); }, (d / "q.png").string(), "File too large");
}

}  // namespace
}  // namespace umwelt::test
