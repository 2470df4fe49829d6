// Recordings read back exactly what was written; bad recordings and bad configs
// are refused with the file, the line or key, and the cause.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "scratch.hpp"
#include "umwelt/error.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/sim/aerial.hpp"
#include "umwelt/sim/config.hpp"
#include "umwelt/sim/lz.hpp"
#include "umwelt/sim/trail.hpp"

namespace fs = std::filesystem;
using namespace umwelt;
using namespace umwelt::sim;

namespace {
using test::bytes_of;
using test::temp_dir;

void put(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
}

// The message of the Error that f throws (empty when it does not throw).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

template <class T>
void expect_same(const std::vector<T>& a, const std::vector<T>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(a[i] == b[i])) FAIL() << what << " row " << i << ": " << a[i] << " != " << b[i];
}

void expect_same(const io::PointCloud& a, const io::PointCloud& b) {
  expect_same(a.x, b.x, "x"), expect_same(a.y, b.y, "y"), expect_same(a.z, b.z, "z");
  expect_same(a.origin_x, b.origin_x, "origin_x"), expect_same(a.origin_y, b.origin_y, "origin_y");
  expect_same(a.origin_z, b.origin_z, "origin_z");
  expect_same(a.intensity, b.intensity, "intensity"), expect_same(a.label, b.label, "label");
  expect_same(a.range, b.range, "range"), expect_same(a.timestamp, b.timestamp, "timestamp");
  expect_same(a.return_number, b.return_number, "return_number");
  expect_same(a.num_returns, b.num_returns, "num_returns");
}

struct Written {
  io::Recording rec;
  std::vector<io::PointCloud> frames;
};

Written write_aerial(const fs::path& dir, std::uint64_t seed, io::FrameFormat format = io::FrameFormat::ply) {
  AerialConfig c;
  c.pulse_rate = 3000;
  AerialSim s(c, seed, 3);
  io::RecordingWriter w(dir.string(), "aerial", seed, aerial_calibration(c), format);
  Written out;
  for (int k = 0; k < 3; ++k) {
    std::vector<io::Pose> poses;
    out.frames.push_back(s.scan(k, &poses));
    w.add_frame(out.frames.back(), k == 1 ? "middle" : "");
    w.add_poses(poses);
  }
  out.rec = w.finish();
  return out;
}
}  // namespace

TEST(Recording, ReadsBackBitExactly) {
  for (auto format : {io::FrameFormat::ply, io::FrameFormat::pcd}) {
    const fs::path d = temp_dir(format == io::FrameFormat::ply ? "rt_ply" : "rt_pcd");
    const Written w = write_aerial(d, 11, format);
    const io::Recording r = io::read_recording(d.string());
    EXPECT_EQ(r.scenario, "aerial");
    EXPECT_EQ(r.seed, 11u);
    EXPECT_TRUE(r.calibration == w.rec.calibration);
    ASSERT_EQ(r.poses.size(), w.rec.poses.size());
    for (std::size_t i = 0; i < r.poses.size(); ++i) ASSERT_TRUE(r.poses[i] == w.rec.poses[i]) << "pose " << i;
    ASSERT_EQ(r.frames.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_TRUE(r.frames[i] == w.rec.frames[i]) << "frame " << i;
      expect_same(io::read_frame(r, i), w.frames[i]);
    }
    EXPECT_EQ(r.frames[1].tag, "middle");
    EXPECT_GT(r.frames[2].t_start, r.frames[1].t_end);
  }
}

TEST(Recording, SameSeedSameFilesOtherSeedOther) {
  const fs::path a = temp_dir("seed_a"), b = temp_dir("seed_b"), c = temp_dir("seed_c");
  write_aerial(a, 5), write_aerial(b, 5), write_aerial(c, 6);
  for (const char* f : {"recording.json", "frames.csv", "poses.csv", "calibration.json", "frames/000002.ply"})
    EXPECT_EQ(bytes_of(a / f), bytes_of(b / f)) << f;
  EXPECT_NE(bytes_of(a / "frames/000002.ply"), bytes_of(c / "frames/000002.ply"));
}

TEST(Recording, WritesOverARecordingButNotIntoOtherFolders) {
  const fs::path d = temp_dir("overwrite");
  write_aerial(d, 1);
  put(d / "frames" / "000099.ply", "stale");
  write_aerial(d, 2);  // over the earlier recording: its frames go first
  EXPECT_FALSE(fs::exists(d / "frames" / "000099.ply"));
  EXPECT_EQ(io::read_recording(d.string()).seed, 2u);
  const fs::path other = temp_dir("other");
  put(other / "notes.txt", "mine");
  EXPECT_NE(error_of([&] { write_aerial(other, 1); }).find("is not empty and is not a recording"), std::string::npos);
  EXPECT_TRUE(fs::exists(other / "notes.txt"));
}

TEST(Recording, TumAndCsvPosesRoundTripExactly) {
  const fs::path d = temp_dir("tum");
  fs::create_directories(d);
  const std::vector<io::Pose> poses = {{0.1, 1.0 / 3, -2e-9, 1e6 + 0.25, 0, 0, 0.38268343236508978, 0.92387953251128674},
                                       {1e9 + 0.123456789, -0.0, 5, 6, 0.5, -0.5, 0.5, -0.5}};
  io::write_tum((d / "p.tum").string(), poses);
  io::write_poses_csv((d / "p.csv").string(), poses);
  for (const auto& back : {io::read_tum((d / "p.tum").string()), io::read_poses_csv((d / "p.csv").string())}) {
    ASSERT_EQ(back.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) EXPECT_TRUE(back[i] == poses[i]);
  }
  put(d / "bad.tum", "# ok\n1 2 3 4 5 6 7 8\n1 2 3 x 5 6 7 8\n");
  EXPECT_NE(error_of([&] { io::read_tum((d / "bad.tum").string()); }).find("bad.tum: line 3: `x` is not a number"),
            std::string::npos);
}

TEST(Recording, BadRecordingsNameFileAndCause) {
  const fs::path d = temp_dir("bad");
  write_aerial(d, 1);
  EXPECT_NE(error_of([&] { io::read_recording((d / "nothing").string()); }).find("not a recording"), std::string::npos);
  const std::string frames = bytes_of(d / "frames.csv");
  put(d / "frames.csv", frames + "3,frames/000003.ply,1,2,5\n");
  EXPECT_NE(error_of([&] { io::read_recording(d.string()); }).find("frames.csv: line 5: expected 6 fields"),
            std::string::npos);
  put(d / "frames.csv", frames + "3,../../etc/passwd,1,2,5,\n");
  EXPECT_NE(error_of([&] { io::read_recording(d.string()); }).find("is not a path inside the recording"),
            std::string::npos);
  put(d / "frames.csv", frames);
  const std::string poses = bytes_of(d / "poses.csv");
  put(d / "poses.csv", poses + "1,2,3\n");
  EXPECT_NE(error_of([&] { io::read_recording(d.string()); }).find("poses.csv: line"), std::string::npos);
  put(d / "poses.csv", poses);
  put(d / "calibration.json", "{\"sensor\": 3}");
  EXPECT_NE(error_of([&] { io::read_recording(d.string()); }).find("calibration.json"), std::string::npos);
  put(d / "recording.json", "{nope");
  EXPECT_NE(error_of([&] { io::read_recording(d.string()); }).find("recording.json: not valid JSON"), std::string::npos);
  // A frame whose point count disagrees with frames.csv.
  const fs::path e = temp_dir("bad_frame");
  const Written w = write_aerial(e, 1);
  fs::copy_file(e / "frames/000000.ply", e / "frames/000001.ply", fs::copy_options::overwrite_existing);
  const io::Recording r = io::read_recording(e.string());
  EXPECT_NE(error_of([&] { io::read_frame(r, 1); }).find("frames.csv says"), std::string::npos);
  EXPECT_NE(error_of([&] { io::read_frame(r, 7); }).find("frame 7 out of range"), std::string::npos);
}

// Bytes of a recording's files that reach a message are escaped (\xNN), so a
// binary file in the wrong place cannot garble or drive the terminal.
TEST(Recording, FileBytesInMessagesArePrintable) {
  const fs::path d = temp_dir("bytes");
  write_aerial(d, 1);
  auto printable = [](const std::string& m) {
    return std::all_of(m.begin(), m.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
  };
  const std::string frames = bytes_of(d / "frames.csv");
  put(d / "frames.csv", frames + "3,frames/000003.ply,\x1b[2J\x9b,2,5,\n");
  std::string e = error_of([&] { io::read_recording(d.string()); });
  EXPECT_NE(e.find("`\\x1b[2J\\x9b` is not a number"), std::string::npos) << e;
  EXPECT_TRUE(printable(e)) << e;
  put(d / "frames.csv", frames);
  put(d / "recording.json", "{\"format\": \x9b[2J}");  // JSON's own message escapes only bytes < 0x20
  e = error_of([&] { io::read_recording(d.string()); });
  EXPECT_NE(e.find("recording.json: not valid JSON"), std::string::npos) << e;
  EXPECT_NE(e.find("\\x9b"), std::string::npos) << e;
  EXPECT_TRUE(printable(e)) << e;
}

TEST(Recording, ImagesAndTransformsRoundTrip) {
  const fs::path d = temp_dir("images");
  io::Calibration cal = trail_calibration(TrailConfig{});
  io::RecordingWriter w(d.string(), "trail", 2, cal);
  w.add_frame(io::PointCloud{});
  w.add_image({0.25, "images/000000.png", "images/000000_labels.png"});
  const io::Recording written = w.finish();
  const io::Recording r = io::read_recording(d.string());
  EXPECT_TRUE(r.calibration == cal);
  ASSERT_EQ(r.calibration.transforms.count("camera_from_lidar"), 1u);
  ASSERT_EQ(r.images.size(), 1u);
  EXPECT_TRUE(r.images[0] == written.images[0]);
  put(d / "images.csv", "t,image,label_image\n0.5,images/a.png\n");
  EXPECT_NE(error_of([&] { io::read_recording(d.string()); }).find("images.csv: line 2: expected 3 fields"),
            std::string::npos);
}

TEST(SimConfig, DefaultsAndBadInput) {
  const AerialConfig d = parse_aerial_config("{}", "c.json");
  EXPECT_EQ(d.altitude, AerialConfig{}.altitude);
  const AerialConfig c = parse_aerial_config(R"({"altitude": 60, "max_returns": 3, "trees_per_hectare": 10})", "c.json");
  EXPECT_EQ(c.altitude, 60);
  EXPECT_EQ(c.pulse.max_returns, 3);
  EXPECT_EQ(c.trees_per_hectare, 10);
  const LzConfig l = parse_lz_config(R"({"target_density": 1000})", "l.json");
  EXPECT_EQ(l.target_density, 1000);
  const std::pair<const char*, const char*> bad[] = {
      {"{", "c.json: not valid JSON"},
      {"[1]", "must be a JSON object"},
      {R"({"altitud": 50})", "unknown key `altitud`"},
      {R"({"altitude": "high"})", "`altitude` must be a number"},
      {R"({"altitude": 500})", "`altitude` = 500 is outside [20, 90]"},
      {R"({"max_returns": 2.5})", "`max_returns` must be an integer"},
      {R"({"nod_min_deg": 20, "nod_max_deg": 10})", "`nod_min_deg` is above `nod_max_deg`"},
  };
  for (const auto& [text, want] : bad)
    EXPECT_NE(error_of([&] { parse_aerial_config(text, "c.json"); }).find(want), std::string::npos) << text;
  EXPECT_NE(error_of([&] { load_aerial_config("/nonexistent/c.json"); }).find("/nonexistent/c.json: cannot open"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_lz_config(R"({"rock_min": 0.3, "rock_max": 0.2})", "l.json"); }).find("rock_min"),
            std::string::npos);
  EXPECT_EQ(parse_trail_config(R"({"image_width": 320, "beams": 32})", "t.json").image_width, 320);
  EXPECT_NE(error_of([&] { parse_trail_config(R"({"beams": 0})", "t.json"); }).find("`beams` = 0 is outside [1, 256]"),
            std::string::npos);
}
