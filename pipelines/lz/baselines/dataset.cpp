// Reading and checking a landing-zone dataset folder (docs/LZ.md, "Datasets").
#include "umwelt/lz_baselines/dataset.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "umwelt/error.hpp"
#include "umwelt/io/npy.hpp"

namespace umwelt::lz_baselines {
namespace {

std::string shape_text(const Shape& s) {
  std::ostringstream o;
  o << '[';
  for (std::size_t i = 0; i < s.size(); ++i) o << (i ? ", " : "") << s[i];
  o << ']';
  return o.str();
}

[[noreturn]] void bad(const std::string& path, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, path + ": " + why);
}

io::NpyF32 read_part(const std::filesystem::path& dir, const std::string& name) {
  const std::string path = (dir / name).string();
  if (!std::filesystem::exists(path))
    throw Error(ErrorCode::io, path + ": missing (a landing-zone dataset folder holds labels.npy, points.npy and "
                                      "input_<model>.npy; docs/LZ.md)");
  return io::read_npy_f32(path);
}

}  // namespace

Dataset read_dataset(const std::string& dir, const DatasetParts& parts) {
  const std::filesystem::path d(dir);
  if (!std::filesystem::is_directory(d)) throw Error(ErrorCode::io, dir + ": not a dataset folder (no such directory)");
  Dataset ds;
  ds.dir = dir;

  const std::string labels_path = (d / "labels.npy").string();
  io::NpyF32 labels = read_part(d, "labels.npy");
  if (labels.shape.size() != 1) bad(labels_path, "shape " + shape_text(labels.shape) + " is not [N]");
  ds.patches = labels.shape[0];
  for (std::size_t i = 0; i < labels.values.size(); ++i)
    if (labels.values[i] != 0.f && labels.values[i] != 1.f)
      bad(labels_path, "label " + std::to_string(i) + " is " + std::to_string(labels.values[i]) + ", not 0 or 1");
  ds.labels = std::move(labels.values);

  if (parts.input) {
    const std::string name = "input_" + parts.model + ".npy";
    const std::string path = (d / name).string();
    io::NpyF32 in = read_part(d, name);
    if (in.shape.size() != 5 || in.shape[1] != 1 || in.shape[2] != kGridSize || in.shape[3] != kGridSize ||
        in.shape[4] != kGridSize)
      bad(path, "shape " + shape_text(in.shape) + " is not [N, 1, 32, 32, 32] (32768 voxels per patch)");
    if (std::size_t(in.shape[0]) != ds.patches)
      bad(path, std::to_string(in.shape[0]) + " patches, but labels.npy has " + std::to_string(ds.patches));
    ds.input = std::move(in.values);
    ds.model = parts.model;
  }

  if (parts.points) {
    const std::string path = (d / "points.npy").string();
    io::NpyF32 p = read_part(d, "points.npy");
    if (p.shape.size() != 2 || p.shape[1] != 5)
      bad(path, "shape " + shape_text(p.shape) + " is not [M, 5] (patch, x, y, z, range)");
    const std::size_t m = std::size_t(p.shape[0]);
    // Group the rows by patch (a stable counting sort: file order kept within a patch).
    std::vector<std::size_t> count(ds.patches + 1, 0);
    for (std::size_t r = 0; r < m; ++r) {
      const float* row = &p.values[r * 5];
      const float idx = row[0];
      if (!(idx >= 0) || idx != std::floor(idx) || std::size_t(idx) >= ds.patches)
        bad(path, "row " + std::to_string(r) + ": patch index " + std::to_string(idx) + " is not one of 0.." +
                      std::to_string(ds.patches) + "-1 (labels.npy's N)");
      for (int c = 1; c < 5; ++c)
        if (!std::isfinite(row[c])) bad(path, "row " + std::to_string(r) + ": a coordinate or range is not finite");
      ++count[std::size_t(idx) + 1];
    }
    ds.point_begin.assign(ds.patches + 1, 0);
    for (std::size_t i = 0; i < ds.patches; ++i) ds.point_begin[i + 1] = ds.point_begin[i] + count[i + 1];
    std::vector<std::size_t> next(ds.point_begin.begin(), ds.point_begin.end() - 1);
    ds.points.resize(m);
    for (std::size_t r = 0; r < m; ++r) {
      const float* row = &p.values[r * 5];
      ds.points[next[std::size_t(row[0])]++] = Point{row[1], row[2], row[3], row[4]};
    }
  }
  return ds;
}

}  // namespace umwelt::lz_baselines
