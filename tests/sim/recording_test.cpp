// Recordings read back exactly what was written; bad recordings and bad configs
// are refused with the file, the line or key, and the cause.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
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
  for (const auto& [text, want] : bad) {
    const char* json = text;  // clang 14 cannot capture a structured binding
    EXPECT_NE(error_of([&] { parse_aerial_config(json, "c.json"); }).find(want), std::string::npos) << text;
  }
  EXPECT_NE(error_of([&] { load_aerial_config("/nonexistent/c.json"); }).find("/nonexistent/c.json: cannot open"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_lz_config(R"({"rock_min": 0.3, "rock_max": 0.2})", "l.json"); }).find("rock_min"),
            std::string::npos);
  EXPECT_EQ(parse_trail_config(R"({"image_width": 320, "beams": 32})", "t.json").image_width, 320);
  EXPECT_NE(error_of([&] { parse_trail_config(R"({"beams": 0})", "t.json"); }).find("`beams` = 0 is outside [1, 256]"),
            std::string::npos);
}

// Issue 10 §3: a bad point costs that point, never its frame or the recording;
// every path stays inside the folder; JSON errors name the file, key and type.
namespace {
// A 3-scan aerial recording whose frames `corrupt` edits before they are written.
template <class F>
Written write_corrupted(const fs::path& dir, F corrupt) {
  AerialConfig c;
  c.pulse_rate = 3000;
  AerialSim s(c, 4, 3);
  io::RecordingWriter w(dir.string(), "aerial", 4, aerial_calibration(c));
  Written out;
  for (int k = 0; k < 3; ++k) {
    std::vector<io::Pose> poses;
    out.frames.push_back(s.scan(k, &poses));
    corrupt(k, out.frames.back());
    w.add_frame(out.frames.back());
    w.add_poses(poses);
  }
  out.rec = w.finish();
  return out;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}
}  // namespace

TEST(RecordingBadPoints, NonFiniteCoordinatesCostOnePointEach) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const fs::path d = temp_dir("bad_points");
  const Written w = write_corrupted(d, [&](int k, io::PointCloud& p) {
    if (k == 0) p.origin_x[0] = nan;          // point 0 of frame 0: its origin
    if (k == 1) p.origin_x[0] = inf;          // point 0 of frame 1
    if (k == 2) p.x[3] = nan, p.z[5] = -inf;  // some points' x or z
  });
  const io::Recording r = io::read_recording(d.string());
  const std::size_t dropped[3] = {1, 1, 2};
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    io::PointCloud c;
    ASSERT_NO_THROW(c = io::read_frame(r, k));
    EXPECT_EQ(c.dropped_nonfinite, dropped[k]);
    EXPECT_EQ(c.size() + dropped[k], w.frames[k].size());
    EXPECT_EQ(c.size(), c.origin_x.size());
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_NE(c.warnings[0].find("dropped " + std::to_string(dropped[k]) + " points"), std::string::npos);
  }
  // The rows after a dropped one move up with their other columns.
  const io::PointCloud f0 = io::read_frame(r, 0);
  EXPECT_EQ(f0.x[0], w.frames[0].x[1]);
  EXPECT_EQ(f0.origin_x[0], w.frames[0].origin_x[1]);
  // frames.csv counts every point written: a count that disagrees still fails.
  put(d / "frames.csv", replaced(bytes_of(d / "frames.csv"), "," + std::to_string(w.frames[2].size()) + ",",
                                 "," + std::to_string(w.frames[2].size() - 2) + ","));
  EXPECT_NE(error_of([&] { io::read_frame(io::read_recording(d.string()), 2); }).find("2 of them dropped as non-finite"),
            std::string::npos);
}

TEST(RecordingBadPoints, AFramePathThatIsADirectoryIsAClearError) {
  const fs::path d = temp_dir("frame_dir");
  write_aerial(d, 1);
  fs::remove(d / "frames/000001.ply");
  fs::create_directory(d / "frames/000001.ply");
  const io::Recording r = io::read_recording(d.string());
  const std::string e = error_of([&] { io::read_frame(r, 1); });
  EXPECT_NE(e.find("frames/000001.ply: frame 1 is not a regular file (a directory)"), std::string::npos) << e;
  fs::remove(d / "frames/000001.ply");
  EXPECT_NE(error_of([&] { io::read_frame(r, 1); }).find("frame 1 does not exist"), std::string::npos);
  io::Recording outside = r;
  outside.frames[0].file = "/etc/passwd";
  EXPECT_NE(error_of([&] { io::read_frame(outside, 0); }).find("is not a path inside the recording"), std::string::npos);
}

TEST(RecordingBadPoints, EveryPathInRecordingJsonStaysInsideTheFolder) {
  const fs::path d = temp_dir("confined");
  write_aerial(d, 1);
  const std::string json = bytes_of(d / "recording.json");
  const std::pair<const char*, const char*> cases[] = {
      {"\"frames.csv\"", "\"/etc/passwd\""},       {"\"poses.csv\"", "\"../poses.csv\""},
      {"\"calibration.json\"", "\"a/../../c.json\""}, {"\"frames.csv\"", "\"\""},
      {"\"frames.csv\"", "\"frames.csv\\u0000x\""},
  };
  for (const auto& [from, to] : cases) {
    put(d / "recording.json", replaced(json, from, to));
    const std::string e = error_of([&] { io::read_recording(d.string()); });
    EXPECT_NE(e.find("recording.json: `"), std::string::npos) << to << ": " << e;
    EXPECT_NE(e.find("is not a path inside the recording"), std::string::npos) << to << ": " << e;
  }
  put(d / "recording.json", json);
  EXPECT_NO_THROW(io::read_recording(d.string()));
}

TEST(RecordingBadPoints, JsonErrorsNameTheFileTheKeyAndTheType) {
  const fs::path d = temp_dir("json_types");
  write_aerial(d, 1);
  const std::string rec = bytes_of(d / "recording.json"), cal = bytes_of(d / "calibration.json");
  const io::Calibration good = io::read_recording(d.string()).calibration;
  nlohmann::json c = nlohmann::json::parse(cal);
  auto with = [&](const char* key, nlohmann::json v) {
    nlohmann::json e = c;
    e[key] = std::move(v);
    return e.dump();
  };
  const std::pair<std::string, const char*> bad_cal[] = {
      {with("sensor_to_body", {1, 0, 0, 0, 1, 0, 0, 0, 1}),
       "calibration.json: `sensor_to_body`: expected an array of 16 numbers (a row-major 4x4 matrix), found an array of 9 values"},
      {with("sensor_to_body", std::vector<std::string>(16, "1")),
       "calibration.json: `sensor_to_body[0]`: expected a finite number, found `\"1\"`"},
      {with("sensor", 3), "calibration.json: `sensor`: expected a string, found `3`"},
      {with("parameters", {{"fov_deg", "wide"}}), "calibration.json: `parameters.fov_deg`: expected a finite number"},
      {with("label_names", {"ground", 7}), "calibration.json: `label_names[1]`: expected a string, found `7`"},
      {with("transforms", {{"camera_from_lidar", {1, 2}}}), "calibration.json: `transforms.camera_from_lidar`: expected an array of 16"},
      {"[1, 2]", "calibration.json: expected a JSON object, found an array of 2 values"},
  };
  for (const auto& [text, want] : bad_cal) {
    put(d / "calibration.json", text);
    const std::string e = error_of([&] { io::read_recording(d.string()); });
    EXPECT_NE(e.find(want), std::string::npos) << e;
  }
  nlohmann::json missing = c;
  missing.erase("sensor_to_body");
  put(d / "calibration.json", missing.dump());
  EXPECT_NE(error_of([&] { io::read_recording(d.string()); }).find("calibration.json: `sensor_to_body` is missing"),
            std::string::npos);
  put(d / "calibration.json", cal);
  const std::pair<std::string, const char*> bad_rec[] = {
      {replaced(rec, "\"seed\": 1", "\"seed\": -1"), "recording.json: `seed`: expected a non-negative integer, found `-1`"},
      {replaced(rec, "\"version\": 1", "\"version\": \"1\""), "recording.json: `version`: expected the integer 1"},
      {replaced(rec, "\"scenario\": \"aerial\"", "\"scenario\": null"), "recording.json: `scenario`: expected a string, found `null`"},
      {replaced(rec, "\"frames\": \"frames.csv\"", "\"frames\": [1]"), "recording.json: `frames`: expected a string, found an array"},
  };
  for (const auto& [text, want] : bad_rec) {
    put(d / "recording.json", text);
    const std::string e = error_of([&] { io::read_recording(d.string()); });
    EXPECT_NE(e.find(want), std::string::npos) << e;
  }
  put(d / "recording.json", rec);
  EXPECT_TRUE(io::read_recording(d.string()).calibration == good);
}

TEST(RecordingBadPoints, PosesOutOfTimeOrderAreRefusedWithFileAndLine) {
  const fs::path d = temp_dir("pose_order");
  write_aerial(d, 1);
  std::string poses = bytes_of(d / "poses.csv");
  // Swap the times of lines 3 and 4 (poses 2 and 3).
  std::vector<std::string> lines;
  std::istringstream in(poses);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 4u);
  auto time_of = [](const std::string& l) { return l.substr(0, l.find(',')); };
  const std::string t2 = time_of(lines[2]), t3 = time_of(lines[3]);
  lines[2] = t3 + lines[2].substr(t2.size());
  lines[3] = t2 + lines[3].substr(t3.size());
  std::string swapped;
  for (const auto& l : lines) swapped += l + "\n";
  put(d / "poses.csv", swapped);
  const std::string e = error_of([&] { io::read_recording(d.string()); });
  EXPECT_NE(e.find("poses.csv: line 4: time " + t2 + " is not after the previous pose's " + t3), std::string::npos) << e;
  // A repeated time is not increasing either; TUM files the same.
  EXPECT_NE(error_of([&] { io::parse_poses_csv("t,x,y,z,qx,qy,qz,qw\n1,0,0,0,0,0,0,1\n1,0,0,0,0,0,0,1\n", "p.csv"); })
                .find("p.csv: line 3: time 1 is not after"),
            std::string::npos);
  EXPECT_NE(error_of([&] { io::parse_tum("# t\n2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", "p.tum"); }).find("p.tum: line 3: time 1"),
            std::string::npos);
}

TEST(RecordingBadPoints, PositionAtInterpolatesBetweenPoses) {
  const std::vector<io::Pose> poses = {{1, 0, 0, 10, 0, 0, 0, 1}, {3, 4, -2, 10, 0, 0, 0, 1}};
  const auto mid = io::position_at(poses, 2);
  ASSERT_TRUE(mid.has_value());
  EXPECT_EQ(*mid, (std::array<double, 3>{2, -1, 10}));
  EXPECT_EQ(*io::position_at(poses, 3), (std::array<double, 3>{4, -2, 10}));
  EXPECT_FALSE(io::position_at(poses, 0.5).has_value());
  EXPECT_FALSE(io::position_at(poses, std::numeric_limits<double>::quiet_NaN()).has_value());
  EXPECT_FALSE(io::position_at({}, 1).has_value());
}
