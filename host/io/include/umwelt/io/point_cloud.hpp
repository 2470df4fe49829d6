#pragma once
// Point clouds as columns, and their files: PLY (ascii, binary little/big
// endian), PCD (ascii, binary, binary_compressed) and LAS 1.2-1.4 (point
// formats 0-3 and 6-8, uncompressed). Field mapping, limits and errors:
// docs/FORMATS.md.
//
// Every reader parses a byte buffer whose size it checks before touching it:
// a bad file is an Error(ErrorCode::invalid_argument) naming the file, the
// element or byte offset and the cause, never a crash or an out-of-bounds
// read. Points whose x, y, z or ray origin (origin_x/y/z) is NaN or Inf are
// dropped and counted.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "umwelt/export.hpp"

namespace umwelt::io {

// How the coordinates are (or are to be) stored in a file. In memory they are
// always f64; f32 -> f64 -> f32 is exact, so binary files round-trip bit-exactly.
enum class CoordType { f32, f64 };

// One point per row; x, y, z always present. An optional column is either
// empty (absent) or holds exactly size() values.
struct UMWELT_API PointCloud {
  std::vector<double> x, y, z;
  CoordType coord_type = CoordType::f32;

  std::vector<float> intensity;         // intensity / reflectance
  std::vector<std::uint32_t> label;     // semantic label (LAS: classification)
  std::vector<double> origin_x, origin_y, origin_z;  // ray origin (sensor position)
  std::vector<float> range;             // sensor-to-point distance
  std::vector<std::uint8_t> return_number, num_returns;  // 1-based, as in LAS
  std::vector<double> timestamp;        // seconds (LAS: GPS time)
  std::vector<std::uint32_t> rgb;       // 0x00RRGGBB, 8 bits per channel

  // What the reader noticed but did not refuse (dropped non-finite points,
  // trailing bytes). dropped_nonfinite counts the points not in the columns.
  std::size_t dropped_nonfinite = 0;
  std::vector<std::string> warnings;

  std::size_t size() const { return x.size(); }
  bool has_origin() const { return !origin_x.empty(); }
  // Throws Error(invalid_argument) unless every non-empty column has size() rows.
  void check_columns(const std::string& what) const;
};

enum class PlyFormat { ascii, binary_little_endian, binary_big_endian };
enum class PcdFormat { ascii, binary, binary_compressed };

// `what` names the source in errors (a path, or "<memory>").
UMWELT_API PointCloud parse_ply(const void* data, std::size_t size, const std::string& what);
UMWELT_API PointCloud parse_pcd(const void* data, std::size_t size, const std::string& what);
UMWELT_API PointCloud parse_las(const void* data, std::size_t size, const std::string& what);

// Chooses the reader by the file's first bytes ("ply", "LASF", a PCD header),
// then by extension (.ply, .pcd, .las; .laz is refused with a clear message).
UMWELT_API PointCloud read_point_cloud(const std::string& path);

// Writers; ascii is written with round-trip precision (17 / 9 significant digits).
UMWELT_API void write_ply(const std::string& path, const PointCloud& cloud,
                          PlyFormat format = PlyFormat::binary_little_endian);
UMWELT_API void write_pcd(const std::string& path, const PointCloud& cloud, PcdFormat format = PcdFormat::binary);

struct LasOptions {
  // 1.2 writes point formats 0-3, 1.4 formats 6-8 (chosen from the columns present).
  int minor_version = 2;
  double scale = 0.001;  // the coordinate quantum; the offset is the cloud's minimum
};
UMWELT_API void write_las(const std::string& path, const PointCloud& cloud, const LasOptions& options = {});

// LZF as PCD's binary_compressed uses it (exposed for tests and the fuzz target).
UMWELT_API std::vector<unsigned char> lzf_compress(const unsigned char* in, std::size_t n);
// Decompresses into exactly `out_size` bytes; false on any malformed stream.
UMWELT_API bool lzf_decompress(const unsigned char* in, std::size_t n, unsigned char* out, std::size_t out_size);

}  // namespace umwelt::io
