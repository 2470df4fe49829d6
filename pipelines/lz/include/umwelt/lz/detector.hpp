#pragma once
// The real-time landing-zone detector of thesis 4.4.2 (Figure 4.15): an area of
// interest (10 x 10 m by default) cut into 1 x 1 m patches. Each scan's rays go
// into one dense VoxelGrid over the area (the maps' ray casting: hits, passes,
// log-odds); then every patch whose window the scan's rays crossed is cut out of
// the grid on the device (ops::grid_read into one batch), turned into network
// input (ops::occupancy_input) and classified by a VoxNet-style network; the
// patch's safety probability is the latest evaluation on all the data so far, so
// the assessment sharpens as the vehicle gathers points. docs/LZ.md.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/lz/dataset.hpp"
#include "umwelt/maps/voxel_grid.hpp"
#include "umwelt/nn.hpp"
#include "umwelt/voxnet/classifier.hpp"

namespace umwelt::lz {

struct DetectorOptions {
  double x0 = -5, y0 = -5;  // world metres: the area's low corner
  double size = 10;         // m: the area is size x size
  double patch = 1;         // m: patch edge (size must be a whole number of patches)
  double ground_z = 0;      // m: the area's nominal ground height (the windows' reference)
  PatchWindow window;       // what the network sees around each patch's centre
  ops::OccupancyModel model = ops::OccupancyModel::density;
  ops::RayOptions rays;
  // Largest batch of windows classified at once (more go in several batches).
  std::size_t max_batch = 100;
};

class UMWELT_API AreaDetector {
 public:
  // The network must take [N, 1, S, S, S] with S = options.window.size and give
  // [N, 2] probabilities (class 1 = safe); anything else is refused, naming the shapes.
  AreaDetector(Context& ctx, nn::Graph network, const DetectorOptions& options);

  struct ScanReport {
    std::size_t rays = 0;               // rays given
    std::size_t dropped = 0;            // rays dropped (NaN/Inf, far, zero length): counted, not fatal
    std::size_t patches_evaluated = 0;  // windows classified after this scan
    double cast_ms = 0, classify_ms = 0;
  };
  // points / origins: x, y, z triples of world metres (origins: one per point).
  ScanReport insert_scan(std::span<const double> points, std::span<const double> origins);
  // Classifies every patch now (e.g. to time a full re-evaluation).
  ScanReport evaluate_all();

  std::size_t patches_x() const { return nx_; }
  std::size_t patches_y() const { return ny_; }
  // Safety probability of patch (i, j) (x, y order), NaN until its window saw a ray.
  float safety(std::size_t i, std::size_t j) const { return safety_[j * nx_ + i]; }
  const std::vector<float>& safety() const { return safety_; }  // j * patches_x() + i
  std::uint32_t evaluations(std::size_t i, std::size_t j) const { return evaluations_[j * nx_ + i]; }
  // The patch with the highest safety probability (NaN p when none was evaluated).
  struct Best {
    std::size_t i = 0, j = 0;
    float p = std::numeric_limits<float>::quiet_NaN();
  };
  Best best() const;
  // World centre of patch (i, j).
  std::array<double, 2> centre(std::size_t i, std::size_t j) const;
  const maps::VoxelGrid& grid() const { return grid_; }
  voxnet::Classifier& classifier() { return classifier_; }

 private:
  ScanReport classify(const std::vector<std::size_t>& patches);
  Context* ctx_;
  DetectorOptions opt_;
  voxnet::Classifier classifier_;
  maps::VoxelGrid grid_;
  std::size_t nx_ = 0, ny_ = 0;
  std::vector<float> safety_;
  std::vector<std::uint32_t> evaluations_;
  Tensor batch_grid_, batch_passes_;  // [max_batch, S, S, S] windows cut from the grid
};

}  // namespace umwelt::lz
