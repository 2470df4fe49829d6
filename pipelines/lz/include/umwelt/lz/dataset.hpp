#pragma once
// Landing-zone patches as network inputs (thesis 4.4, docs/LZ.md): the 32^3
// window of 0.05 m voxels around a patch, made from the patch's rays by the
// maps' own VoxelGrid (the ray casting and occupancy kernels the real-time
// detector runs too, so training and inference see the same input), and
// datasets of simulated patches for training and evaluation.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/maps/voxel_grid.hpp"
#include "umwelt/ops.hpp"

namespace umwelt::lz {

// The cube a network sees: size^3 voxels of `resolution`, centred in x and y on
// the patch, from `below_ground` under its nominal ground height upwards.
struct UMWELT_API PatchWindow {
  std::uint32_t size = 32;
  double resolution = 0.05;
  double below_ground = 0.4;
  double extent() const { return size * resolution; }
  // The window's global voxel box for a patch centred on (x, y) with nominal
  // ground height z (world metres; the low corner rounded to whole voxels).
  maps::VoxelBox box(double x, double y, double ground_z) const;
};

// "density", "logodds", "hit" (the file names of docs/LZ.md) and back; an
// unknown name is an error naming it.
UMWELT_API std::string model_name(ops::OccupancyModel model);
UMWELT_API ops::OccupancyModel parse_model(const std::string& name);

// The network inputs of one patch: its rays cast scan by scan into a grid of
// the window's size (hits and passes per ray, log-odds once per scan).
class UMWELT_API PatchVoxelizer {
 public:
  explicit PatchVoxelizer(Context& ctx, PatchWindow window = {});
  // points / origins: x, y, z triples (world metres) in a frame where the
  // window is centred on x = y = 0 and the nominal ground is z = 0.
  // scan_ends: the ray index where each scan ends, increasing, the last equal
  // to the ray count. Replaces what an earlier call cast.
  maps::VoxelGrid::ScanStats voxelize(std::span<const double> points, std::span<const double> origins,
                                      std::span<const std::size_t> scan_ends);
  // The [size^3] (z, y, x) network input of the last voxelize() for a model.
  std::vector<float> input(ops::OccupancyModel model) const;
  const PatchWindow& window() const { return window_; }

 private:
  Context* ctx_;
  PatchWindow window_;
  maps::VoxelGrid grid_;
};

// `umwelt lz dataset`: simulated patches of the Table 4.1 sweep written as
// docs/LZ.md describes.
struct DatasetOptions {
  std::string out;
  std::size_t patches = 200;
  std::uint64_t seed = 1;
  std::string split = "all";  // all | train | validation: which obstacle models (sim::LzSplit)
  std::vector<ops::OccupancyModel> models{ops::OccupancyModel::density};
  PatchWindow window;
  double shift_xy = 0.1, shift_z = 0.05;    // m: uniform jitter of the window (translation augmentation)
  std::function<void(std::size_t done)> progress;  // after each patch
};
struct DatasetSummary {
  std::size_t patches = 0, safe = 0, points = 0;  // points: those inside the windows
  double seconds = 0;
};
UMWELT_API DatasetSummary write_dataset(Context& ctx, const DatasetOptions& options);

}  // namespace umwelt::lz
