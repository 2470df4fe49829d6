#pragma once
// A landing-zone dataset folder (docs/LZ.md, "Datasets") as the baselines read it:
// the labels, one occupancy model's network inputs and the points, each checked
// against the contract and against the others (the same N patches).
#include <cstddef>
#include <string>
#include <vector>

#include "umwelt/export.hpp"

namespace umwelt::lz_baselines {

// The patch window of docs/LZ.md: 32^3 voxels of 0.05 m.
inline constexpr int kGridSize = 32;
inline constexpr std::size_t kVoxels = std::size_t(kGridSize) * kGridSize * kGridSize;
inline constexpr float kResolution = 0.05f;

struct Point {
  float x, y, z;  // m, in the window's frame (relative to its low corner)
  float range;    // m, from the sensor
};

struct Dataset {
  std::string dir;
  std::size_t patches = 0;  // N
  std::vector<float> labels;  // [N]: 1 = safe, 0 = unsafe
  // [N * 32768] (z, y, x per patch), empty unless asked for.
  std::vector<float> input;
  std::string model;  // the occupancy model of `input`
  // Every patch's points, patch by patch (in file order within a patch): patch i's
  // are points[point_begin[i] .. point_begin[i + 1]). Empty unless asked for.
  std::vector<Point> points;
  std::vector<std::size_t> point_begin;

  const float* input_of(std::size_t patch) const { return input.data() + patch * kVoxels; }
};

struct DatasetParts {
  bool input = true;   // input_<model>.npy
  bool points = true;  // points.npy
  std::string model = "density";
};

// Reads DIR/labels.npy and the parts asked for. Throws umwelt::Error naming the file
// and the cause when one is missing, has the wrong shape or disagrees with labels.npy
// on N, when a label is not 0 or 1, or when a point's patch index is not one of 0..N-1.
UMWELT_API Dataset read_dataset(const std::string& dir, const DatasetParts& parts = {});

}  // namespace umwelt::lz_baselines
