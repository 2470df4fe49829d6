// Every host/io writer on a failing device (a symlink to /dev/full in the target
// folder) and half-way through (a file-size limit): it throws naming the file
// and the cause, and leaves no truncated or temporary file (umwelt/file.hpp).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "cloud_util.hpp"
#include "support/write_faults.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/io/point_cloud.hpp"
#include "umwelt/io/recording.hpp"

namespace umwelt::test {
namespace {
namespace fs = std::filesystem;

// Each writer of a file, by name.
struct Writer {
  const char* name;
  void (*write)(const std::string& path);
};
const io::PointCloud& cloud() {
  static const io::PointCloud c = random_cloud(20000, 7);  // ~1 MB in every format
  return c;
}
const Writer kWriters[] = {
    {"a.npy", [](const std::string& p) { io::write_npy(p, {200, 1000}, std::vector<float>(200000, 1.5f)); }},
    {"a.ply", [](const std::string& p) { io::write_ply(p, cloud()); }},
    {"b.ply", [](const std::string& p) { io::write_ply(p, cloud(), io::PlyFormat::ascii); }},
    {"a.pcd", [](const std::string& p) { io::write_pcd(p, cloud()); }},
    {"b.pcd", [](const std::string& p) { io::write_pcd(p, cloud(), io::PcdFormat::binary_compressed); }},
    {"c.pcd", [](const std::string& p) { io::write_pcd(p, cloud(), io::PcdFormat::ascii); }},
    {"a.las", [](const std::string& p) { io::write_las(p, cloud()); }},
    {"poses.csv", [](const std::string& p) { io::write_poses_csv(p, std::vector<io::Pose>(30000)); }},
    {"truth.tum", [](const std::string& p) { io::write_tum(p, std::vector<io::Pose>(30000)); }},
};

TEST(Writes, FullDeviceThroughASymlinkThrowsNamingTheFile) {
  const fs::path d = fresh_folder("io-full");
  for (const Writer& w : kWriters) {
    SCOPED_TRACE(w.name);
    fs::create_symlink("/dev/full", d / w.name);
    const std::string p = (d / w.name).string();
    expect_write_error([&] { w.write(p); }, p, "No space left on device");
    EXPECT_TRUE(fs::is_symlink(p));
  }
  EXPECT_EQ(names_in(d).size(), std::size(kWriters));  // no temporary file left
}

TEST(Writes, HalfWayLeavesTheEarlierFileAsItWas) {
  const fs::path d = fresh_folder("io-limit");
  for (const Writer& w : kWriters) {
    SCOPED_TRACE(w.name);
    const std::string p = (d / w.name).string();
    {
      std::ofstream(p) << "earlier";
    }
    {
      FileSizeLimit limit(64 * 1024);
      expect_write_error([&] { w.write(p); }, p, "File too large");
    }
    EXPECT_EQ(slurp(p), "earlier");
    w.write(p);  // and without the limit it is written
    EXPECT_GT(fs::file_size(p), 64u * 1024);
  }
  EXPECT_EQ(names_in(d).size(), std::size(kWriters));
}

TEST(Writes, RecordingWhoseIndexCannotBeWrittenIsNoRecording) {
  const fs::path d = fresh_folder("io-recording") / "rec";
  io::RecordingWriter w(d.string(), "test", 1, io::Calibration{});
  w.add_frame(random_cloud(100, 3));
  w.add_poses({io::Pose{}});
  fs::create_symlink("/dev/full", d / "frames.csv");
  expect_write_error([&] { w.finish(); }, (d / "frames.csv").string(), "No space left on device");
  EXPECT_FALSE(io::is_recording(d.string()));  // recording.json comes last
  fs::remove(d / "frames.csv");
  w.finish();
  EXPECT_TRUE(io::is_recording(d.string()));
  EXPECT_EQ(io::read_recording(d.string()).frames.size(), 1u);
}

}  // namespace
}  // namespace umwelt::test
