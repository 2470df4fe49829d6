#pragma once
// A recording: a folder of point-cloud frames with the sensor's poses and its
// calibration, the one form in which simulated and real sensor streams reach the
// pipelines' command lines. Layout and field meanings: docs/RECORDINGS.md.
//
//   DIR/recording.json   what the folder is (scenario, seed, the other files)
//   DIR/frames.csv       index,file,t_start,t_end,points,tag  (one row per frame)
//   DIR/frames/NNNNNN.ply  the frames (binary little-endian PLY by default; PCD or LAS too)
//   DIR/poses.csv        t,x,y,z,qx,qy,qz,qw  (sensor poses in the world frame)
//   DIR/calibration.json sensor name, sensor_to_body 4x4, named parameters, label names,
//                        named transforms
//   DIR/images.csv       t,image,label_image  (optional: camera images and label images)
//
// Numbers are written with round-trip precision, so a recording reads back
// exactly what was written (binary frames bit for bit).
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/io/point_cloud.hpp"

namespace umwelt::io {

// A pose: time (s), position (m), orientation as a unit quaternion (world <- sensor).
struct Pose {
  double t = 0, x = 0, y = 0, z = 0, qx = 0, qy = 0, qz = 0, qw = 1;
  bool operator==(const Pose&) const = default;
};
UMWELT_API void write_poses_csv(const std::string& path, const std::vector<Pose>& poses);
UMWELT_API std::vector<Pose> read_poses_csv(const std::string& path);
// TUM RGB-D trajectory format: "timestamp tx ty tz qx qy qz qw" per line, '#' comments.
UMWELT_API void write_tum(const std::string& path, const std::vector<Pose>& poses);
UMWELT_API std::vector<Pose> read_tum(const std::string& path);
// The same from text in memory (`what` names it in errors); also the fuzz target's entry.
UMWELT_API std::vector<Pose> parse_poses_csv(const std::string& text, const std::string& what);
UMWELT_API std::vector<Pose> parse_tum(const std::string& text, const std::string& what);

struct Calibration {
  std::string sensor;                                  // e.g. "nodding line lidar"
  std::array<double, 16> sensor_to_body{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // row-major
  std::map<std::string, double> parameters;            // fov_deg, range_noise, ...
  std::vector<std::string> label_names;                // label id -> name
  // Further named rigid transforms, row-major 4x4 (e.g. "camera_from_lidar").
  std::map<std::string, std::array<double, 16>> transforms;
  bool operator==(const Calibration&) const = default;
};

struct FrameInfo {
  std::string file;       // relative to the recording folder
  double t_start = 0, t_end = 0;
  std::uint64_t points = 0;
  std::string tag;        // free text without commas (e.g. "safe" / "unsafe" for LZ patches)
  bool operator==(const FrameInfo&) const = default;
};

// A camera image and its per-pixel label image (8-bit label ids), both PNG.
struct ImageInfo {
  double t = 0;
  std::string file, label_file;  // relative to the recording folder
  bool operator==(const ImageInfo&) const = default;
};

struct Recording {
  std::string dir;        // where it was read from / written to
  std::string scenario;   // e.g. "aerial", "lz", or anything for real data
  std::uint64_t seed = 0;
  Calibration calibration;
  std::vector<Pose> poses;
  std::vector<FrameInfo> frames;
  std::vector<ImageInfo> images;  // optional (images.csv)
};

enum class FrameFormat { ply, pcd, las };

// Writes a recording frame by frame into a new or empty folder, or over an earlier
// recording (its files are removed first); a folder of other files is refused.
// finish() writes the index files; a writer destroyed without finish() leaves no
// recording.json (so a half-written folder is not mistaken for a recording).
class UMWELT_API RecordingWriter {
 public:
  RecordingWriter(const std::string& dir, const std::string& scenario, std::uint64_t seed,
                  const Calibration& calibration, FrameFormat format = FrameFormat::ply);
  // t_start / t_end: the frame's time span (defaults: the cloud's timestamp range).
  void add_frame(const PointCloud& cloud, const std::string& tag = "");
  void add_poses(const std::vector<Pose>& poses);
  // Registers an image the caller wrote into the folder (paths relative to it).
  void add_image(const ImageInfo& image);
  const std::string& dir() const { return rec_.dir; }
  const Recording& finish();

 private:
  Recording rec_;
  FrameFormat format_;
};

// frames.csv / images.csv from text (`what` names it in errors).
UMWELT_API std::vector<FrameInfo> parse_frames_csv(const std::string& text, const std::string& what);
UMWELT_API std::vector<ImageInfo> parse_images_csv(const std::string& text, const std::string& what);

// Reads the index files (not the frames); throws Error(invalid_argument) naming
// the file, the line or key (with the type expected) and the cause on anything
// malformed: every file named must lie inside `dir`, poses must come at
// increasing times.
UMWELT_API Recording read_recording(const std::string& dir);
// Reads frame i of a recording (a regular file inside its folder). Points with a
// non-finite coordinate are dropped and counted (PointCloud::dropped_nonfinite);
// the frame holds size() + dropped_nonfinite == frames.csv's count.
UMWELT_API PointCloud read_frame(const Recording& recording, std::size_t i);
// The sensor position at time t, linearly interpolated between the poses around
// it (in increasing time, as read_recording checks); none outside their span.
UMWELT_API std::optional<std::array<double, 3>> position_at(const std::vector<Pose>& poses, double t);
// True when DIR holds a recording.json.
UMWELT_API bool is_recording(const std::string& dir);

}  // namespace umwelt::io
