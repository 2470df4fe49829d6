// Recordings: frames + poses + calibration in a folder (docs/RECORDINGS.md).
#include "umwelt/io/recording.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "printable.hpp"
#include "umwelt/error.hpp"
#include "umwelt/file.hpp"

namespace umwelt::io {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
[[noreturn]] void fail(const std::string& what, const std::string& cause) {
  throw Error(ErrorCode::invalid_argument, what + ": " + cause);
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string slurp(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error(ErrorCode::io, path + ": not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::io, path + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// All or nothing (umwelt/file.hpp): a failed write throws, naming the file and the cause.
void spill(const std::string& path, const std::string& text) { write_file(path, text); }

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> f;
  std::string cur;
  for (char c : line) {
    if (c == sep) {
      f.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

// Splits on runs of spaces/tabs (TUM).
std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> f;
  std::istringstream s(line);
  std::string w;
  while (s >> w) f.push_back(w);
  return f;
}

double number(const std::string& s, const std::string& where) {
  double v = 0;
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e) fail(where, "`" + detail::printable(s) + "` is not a number");
  if (!std::isfinite(v)) fail(where, "`" + detail::printable(s) + "` is not finite");
  return v;
}

std::uint64_t count(const std::string& s, const std::string& where) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) fail(where, "`" + detail::printable(s) + "` is not a count");
  return v;
}

Pose pose_of(const std::vector<std::string>& f, const std::string& where) {
  if (f.size() != 8) fail(where, "expected 8 fields (t x y z qx qy qz qw), found " + std::to_string(f.size()));
  double v[8];
  for (int k = 0; k < 8; ++k) v[k] = number(f[std::size_t(k)], where);
  return {v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]};
}

// Poses come at increasing times (interpolation between them needs it): the last
// one read must be later than the one before.
void check_time_order(const std::vector<Pose>& poses, const std::string& where) {
  const std::size_t n = poses.size();
  if (n >= 2 && !(poses[n - 1].t > poses[n - 2].t))
    fail(where, "time " + fmt(poses[n - 1].t) + " is not after the previous pose's " + fmt(poses[n - 2].t) +
                    " (poses must come at increasing times)");
}

std::vector<std::string> lines_of_text(const std::string& text) {
  std::vector<std::string> l = split(text, '\n');
  if (!l.empty() && l.back().empty()) l.pop_back();
  return l;
}

json parse_json(const std::string& path) {
  try {
    return json::parse(slurp(path));
  } catch (const json::exception& e) {
    fail(path, "not valid JSON: " + detail::printable(e.what(), 300));  // its message quotes the bytes read
  }
}
}  // namespace

void write_poses_csv(const std::string& path, const std::vector<Pose>& poses) {
  std::string s = "t,x,y,z,qx,qy,qz,qw\n";
  for (const Pose& p : poses)
    s += fmt(p.t) + ',' + fmt(p.x) + ',' + fmt(p.y) + ',' + fmt(p.z) + ',' + fmt(p.qx) + ',' + fmt(p.qy) + ',' +
         fmt(p.qz) + ',' + fmt(p.qw) + '\n';
  spill(path, s);
}

std::vector<Pose> parse_poses_csv(const std::string& text, const std::string& what) {
  const auto lines = lines_of_text(text);
  if (lines.empty() || lines[0] != "t,x,y,z,qx,qy,qz,qw")
    fail(what, "line 1: expected the header `t,x,y,z,qx,qy,qz,qw`");
  std::vector<Pose> poses;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string where = what + ": line " + std::to_string(i + 1);
    poses.push_back(pose_of(split(lines[i], ','), where));
    check_time_order(poses, where);
  }
  return poses;
}

std::vector<Pose> read_poses_csv(const std::string& path) { return parse_poses_csv(slurp(path), path); }

void write_tum(const std::string& path, const std::vector<Pose>& poses) {
  std::string s = "# timestamp tx ty tz qx qy qz qw\n";
  for (const Pose& p : poses)
    s += fmt(p.t) + ' ' + fmt(p.x) + ' ' + fmt(p.y) + ' ' + fmt(p.z) + ' ' + fmt(p.qx) + ' ' + fmt(p.qy) + ' ' +
         fmt(p.qz) + ' ' + fmt(p.qw) + '\n';
  spill(path, s);
}

std::vector<Pose> parse_tum(const std::string& text, const std::string& what) {
  const auto lines = lines_of_text(text);
  std::vector<Pose> poses;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto w = words(lines[i]);
    if (w.empty() || w[0][0] == '#') continue;
    const std::string where = what + ": line " + std::to_string(i + 1);
    poses.push_back(pose_of(w, where));
    check_time_order(poses, where);
  }
  return poses;
}

std::vector<Pose> read_tum(const std::string& path) { return parse_tum(slurp(path), path); }

namespace {
// Every path a recording names stays inside its folder: relative, without a `..`
// component, and without control characters (a NUL would cut the path short).
void check_inside(const std::string& file, const std::string& where) {
  bool ok = !file.empty();
  for (unsigned char c : file) ok = ok && c >= 0x20 && c != 0x7f;
  const fs::path p(file);
  ok = ok && !p.is_absolute() && !p.has_root_name() && !p.has_root_directory();
  for (const fs::path& part : p) ok = ok && part != "..";
  if (ok) return;
  // control characters escaped: the message must not carry them
  fail(where, "file `" + detail::printable(file) + "` is not a path inside the recording");
}
}  // namespace

std::vector<ImageInfo> parse_images_csv(const std::string& text, const std::string& what) {
  const auto lines = lines_of_text(text);
  if (lines.empty() || lines[0] != "t,image,label_image")
    fail(what, "line 1: expected the header `t,image,label_image`");
  std::vector<ImageInfo> images;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string where = what + ": line " + std::to_string(i + 1);
    const auto f = split(lines[i], ',');
    if (f.size() != 3) fail(where, "expected 3 fields, found " + std::to_string(f.size()));
    check_inside(f[1], where);
    check_inside(f[2], where);
    images.push_back({number(f[0], where), f[1], f[2]});
  }
  return images;
}

std::vector<FrameInfo> parse_frames_csv(const std::string& text, const std::string& what) {
  const auto lines = lines_of_text(text);
  if (lines.empty() || lines[0] != "index,file,t_start,t_end,points,tag")
    fail(what, "line 1: expected the header `index,file,t_start,t_end,points,tag`");
  std::vector<FrameInfo> frames;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string where = what + ": line " + std::to_string(i + 1);
    const auto f = split(lines[i], ',');
    if (f.size() != 6) fail(where, "expected 6 fields, found " + std::to_string(f.size()));
    if (count(f[0], where) != i - 1) fail(where, "index " + detail::printable(f[0]) + " out of order");
    check_inside(f[1], where);
    frames.push_back({f[1], number(f[2], where), number(f[3], where), count(f[4], where), f[5]});
  }
  return frames;
}

RecordingWriter::RecordingWriter(const std::string& dir, const std::string& scenario, std::uint64_t seed,
                                 const Calibration& calibration, FrameFormat format)
    : format_(format) {
  rec_.dir = dir;
  rec_.scenario = scenario;
  rec_.seed = seed;
  rec_.calibration = calibration;
  std::error_code ec;
  // Into a new or empty folder, or over an earlier recording (whose files go first, so
  // no stale frame is left); never into a folder of other files.
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) fail(dir, "exists and is not a folder");
    if (is_recording(dir)) {
      fs::remove(fs::path(dir) / "recording.json", ec);  // first: a half-removed folder is no recording
      for (const char* f : {"frames", "images", "frames.csv", "poses.csv", "calibration.json", "images.csv"})
        fs::remove_all(fs::path(dir) / f, ec);
    } else if (!fs::is_empty(dir, ec)) {
      fail(dir, "exists, is not empty and is not a recording: choose a new or empty folder");
    }
  }
  check_writable_folder(dir);  // a folder that cannot be written fails here, not after the first frame
  fs::create_directories(fs::path(dir) / "frames", ec);
  if (ec) throw Error(ErrorCode::io, dir + ": cannot create the folder: " + ec.message());
}

void RecordingWriter::add_frame(const PointCloud& cloud, const std::string& tag) {
  if (tag.find_first_of(",\n\r") != std::string::npos) fail(rec_.dir, "frame tag `" + tag + "` holds a comma or newline");
  char name[32];
  const char* ext = format_ == FrameFormat::ply ? "ply" : format_ == FrameFormat::pcd ? "pcd" : "las";
  std::snprintf(name, sizeof name, "frames/%06zu.%s", rec_.frames.size(), ext);
  const std::string path = (fs::path(rec_.dir) / name).string();
  if (format_ == FrameFormat::ply) write_ply(path, cloud);
  else if (format_ == FrameFormat::pcd) write_pcd(path, cloud);
  else write_las(path, cloud);
  FrameInfo f;
  f.file = name;
  f.points = cloud.size();
  f.tag = tag;
  if (!cloud.timestamp.empty()) {
    f.t_start = f.t_end = cloud.timestamp[0];
    for (double t : cloud.timestamp) f.t_start = std::min(f.t_start, t), f.t_end = std::max(f.t_end, t);
  }
  rec_.frames.push_back(f);
}

void RecordingWriter::add_image(const ImageInfo& image) {
  for (const std::string* f : {&image.file, &image.label_file})
    if (f->find_first_of(",\n\r") != std::string::npos) fail(rec_.dir, "image file `" + *f + "` holds a comma or newline");
  rec_.images.push_back(image);
}

void RecordingWriter::add_poses(const std::vector<Pose>& poses) {
  rec_.poses.insert(rec_.poses.end(), poses.begin(), poses.end());
}

const Recording& RecordingWriter::finish() {
  const fs::path d(rec_.dir);
  std::string frames = "index,file,t_start,t_end,points,tag\n";
  for (std::size_t i = 0; i < rec_.frames.size(); ++i) {
    const FrameInfo& f = rec_.frames[i];
    frames += std::to_string(i) + ',' + f.file + ',' + fmt(f.t_start) + ',' + fmt(f.t_end) + ',' +
              std::to_string(f.points) + ',' + f.tag + '\n';
  }
  spill((d / "frames.csv").string(), frames);
  write_poses_csv((d / "poses.csv").string(), rec_.poses);
  const Calibration& c = rec_.calibration;
  json cal = {{"sensor", c.sensor}, {"sensor_to_body", c.sensor_to_body}, {"parameters", c.parameters},
              {"label_names", c.label_names}};
  if (!c.transforms.empty()) cal["transforms"] = c.transforms;
  spill((d / "calibration.json").string(), cal.dump(2) + "\n");
  json r = {{"format", "umwelt-recording"}, {"version", 1},          {"scenario", rec_.scenario},
            {"seed", rec_.seed},            {"frames", "frames.csv"}, {"poses", "poses.csv"},
            {"calibration", "calibration.json"}};
  if (!rec_.images.empty()) {
    std::string images = "t,image,label_image\n";
    for (const ImageInfo& im : rec_.images) images += fmt(im.t) + ',' + im.file + ',' + im.label_file + '\n';
    spill((d / "images.csv").string(), images);
    r["images"] = "images.csv";
  }
  spill((d / "recording.json").string(), r.dump(2) + "\n");
  return rec_;
}

bool is_recording(const std::string& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::is_regular_file(fs::path(dir) / "recording.json", ec);
}

namespace {
// Typed access to the index files' JSON: every error names the file, the key and
// the type expected (and what was found), never a bare nlohmann message.
std::string found(const json& v) {
  if (v.is_array()) return "an array of " + std::to_string(v.size()) + " values";
  if (v.is_object()) return "an object";
  std::string d = v.dump();
  if (d.size() > 40) d = d.substr(0, 37) + "...";
  return "`" + d + "`";
}

[[noreturn]] void wrong(const std::string& file, const std::string& key, const std::string& expected,
                        const json& v) {
  fail(file, "`" + key + "`: expected " + expected + ", found " + found(v));
}

const json& member(const json& obj, const std::string& file, const std::string& key, const std::string& expected) {
  const auto it = obj.find(key);
  if (it == obj.end()) fail(file, "`" + key + "` is missing (expected " + expected + ")");
  return *it;
}

std::string string_at(const json& obj, const std::string& file, const std::string& key) {
  const json& v = member(obj, file, key, "a string");
  if (!v.is_string()) wrong(file, key, "a string", v);
  return v.get<std::string>();
}

// A file the recording names: a string, a path inside the folder.
std::string path_at(const json& obj, const std::string& file, const std::string& key) {
  const std::string f = string_at(obj, file, key);
  check_inside(f, file + ": `" + key + "`");
  return f;
}

double number_of(const json& v, const std::string& file, const std::string& key) {
  if (!v.is_number() || !std::isfinite(v.get<double>())) wrong(file, key, "a finite number", v);
  return v.get<double>();
}

std::array<double, 16> matrix_of(const json& v, const std::string& file, const std::string& key) {
  constexpr const char* kExpected = "an array of 16 numbers (a row-major 4x4 matrix)";
  if (!v.is_array() || v.size() != 16) wrong(file, key, kExpected, v);
  std::array<double, 16> m{};
  for (std::size_t i = 0; i < 16; ++i) m[i] = number_of(v[i], file, key + "[" + std::to_string(i) + "]");
  return m;
}

Calibration read_calibration(const std::string& file) {
  const json c = parse_json(file);
  if (!c.is_object()) fail(file, "expected a JSON object, found " + found(c));
  Calibration cal;
  cal.sensor = string_at(c, file, "sensor");
  cal.sensor_to_body = matrix_of(member(c, file, "sensor_to_body", "16 numbers"), file, "sensor_to_body");
  const json& params = member(c, file, "parameters", "an object of numbers");
  if (!params.is_object()) wrong(file, "parameters", "an object of numbers", params);
  for (const auto& [name, v] : params.items()) cal.parameters[name] = number_of(v, file, "parameters." + name);
  const json& labels = member(c, file, "label_names", "an array of strings");
  if (!labels.is_array()) wrong(file, "label_names", "an array of strings", labels);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!labels[i].is_string()) wrong(file, "label_names[" + std::to_string(i) + "]", "a string", labels[i]);
    cal.label_names.push_back(labels[i].get<std::string>());
  }
  if (c.contains("transforms")) {
    const json& t = c.at("transforms");
    if (!t.is_object()) wrong(file, "transforms", "an object of 4x4 matrices", t);
    for (const auto& [name, v] : t.items()) cal.transforms[name] = matrix_of(v, file, "transforms." + name);
  }
  return cal;
}
}  // namespace

Recording read_recording(const std::string& dir) {
  const fs::path d(dir);
  const std::string rpath = (d / "recording.json").string();
  if (!is_recording(dir)) fail(dir, "not a recording (no recording.json)");
  Recording rec;
  rec.dir = dir;
  const json r = parse_json(rpath);
  if (!r.is_object()) fail(rpath, "expected a JSON object, found " + found(r));
  if (string_at(r, rpath, "format") != "umwelt-recording") fail(rpath, "`format` is not \"umwelt-recording\"");
  const json& version = member(r, rpath, "version", "the integer 1");
  if (!version.is_number_integer()) wrong(rpath, "version", "the integer 1", version);
  if (version.get<std::int64_t>() != 1) fail(rpath, "version " + version.dump() + " is not supported (1 is)");
  rec.scenario = string_at(r, rpath, "scenario");
  const json& seed = member(r, rpath, "seed", "a non-negative integer");
  if (!seed.is_number_unsigned()) wrong(rpath, "seed", "a non-negative integer", seed);
  rec.seed = seed.get<std::uint64_t>();
  rec.calibration = read_calibration((d / path_at(r, rpath, "calibration")).string());
  rec.poses = read_poses_csv((d / path_at(r, rpath, "poses")).string());
  const std::string fpath = (d / path_at(r, rpath, "frames")).string();
  rec.frames = parse_frames_csv(slurp(fpath), fpath);
  if (r.contains("images")) {
    const std::string ipath = (d / path_at(r, rpath, "images")).string();
    rec.images = parse_images_csv(slurp(ipath), ipath);
  }
  return rec;
}

PointCloud read_frame(const Recording& rec, std::size_t i) {
  if (i >= rec.frames.size())
    fail(rec.dir, "frame " + std::to_string(i) + " out of range (" + std::to_string(rec.frames.size()) + " frames)");
  const FrameInfo& info = rec.frames[i];
  check_inside(info.file, rec.dir + ": frame " + std::to_string(i));
  const std::string path = (fs::path(rec.dir) / info.file).string();
  // Only a regular file: a directory or a device would be read as a stream of unknown size.
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw Error(ErrorCode::io, path + ": frame " + std::to_string(i) + " does not exist");
  if (!fs::is_regular_file(st))
    throw Error(ErrorCode::io, path + ": frame " + std::to_string(i) + " is not a regular file" +
                                   (fs::is_directory(st) ? " (a directory)" : ""));
  PointCloud c = read_point_cloud(path);
  // Points dropped for non-finite coordinates are still the frame's: frames.csv counts them.
  if (c.size() + c.dropped_nonfinite != info.points)
    fail(path, "holds " + std::to_string(c.size() + c.dropped_nonfinite) + " points (" +
                   std::to_string(c.dropped_nonfinite) + " of them dropped as non-finite), frames.csv says " +
                   std::to_string(info.points));
  return c;
}

std::optional<std::array<double, 3>> position_at(const std::vector<Pose>& poses, double t) {
  if (poses.empty() || !(t >= poses.front().t && t <= poses.back().t)) return std::nullopt;
  const auto after = std::upper_bound(poses.begin(), poses.end(), t, [](double v, const Pose& p) { return v < p.t; });
  if (after == poses.end()) return std::array<double, 3>{poses.back().x, poses.back().y, poses.back().z};
  const Pose& b = *after;
  const Pose& a = *(after - 1);
  const double w = (t - a.t) / (b.t - a.t);
  return std::array<double, 3>{a.x + w * (b.x - a.x), a.y + w * (b.y - a.y), a.z + w * (b.z - a.z)};
}

}  // namespace umwelt::io
