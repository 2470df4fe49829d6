#pragma once
// The label family: per-pixel class log-probabilities of a camera image
// projected onto a 2.5-D elevation map (thesis section 5.3, Eq. 5.6), and the
// per-cell running sums and labels they build. Contract and rules: docs/LABELS.md.
//
// Per image:
//   label_frame_clear(frame)                 once, before the first image
//   label_project / label_project_ids        the image's pixels (one or more calls, any order)
//   label_merge(frame -> class_sums, counts, labels)   folds the frame in, clears it
// Every step is deterministic: the same sums on every backend, for any pixel
// or thread order (integer frame sums).
#include <array>
#include <cstdint>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/grid.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

inline constexpr std::uint32_t kLabelMaxClasses = 32;
inline constexpr float kLabelFixedScale = 256.f;             // frame sums: round(logp * 256), logp clamped to [-16, 0]
inline constexpr std::uint32_t kLabelUnknown = 0xFFFFFFFFu;  // label of a cell never observed
// Most pixels one projection call may add to a frame: |round(logp * 256)| <= 4096,
// so 2^19 of them cannot overflow an int32 sum. Merge after each image.
inline constexpr std::size_t kLabelMaxPixels = std::size_t{1} << 19;
inline constexpr std::size_t kLabelProjectionStats = 4;
// stats (u32 [>= 4], caller zeroes): 0 pixels projected onto a cell, 1 pixels whose ray met no surface
// (upwards / sky, beyond max_depth, left the ROI, only unknown cells), 2 bad pixels (a NaN or +-Inf
// log-probability, or an id >= classes: skipped), 3 rays that touched no cell of the ROI (counted in 1 too).

struct PinholeCamera {
  float fx = 0, fy = 0, cx = 0, cy = 0;       // in pixels of the projected image (the logp / ids W x H)
  std::array<float, 12> world_from_camera{};  // row-major 3x4 [R | t]; camera axes x right, y down, z forward;
                                              // world = the map's local frame (the frame of GridGeometry::roi_min)
};

struct LabelProjectionOptions {
  float max_depth = 40.f;     // metres along the optical axis; the ray is walked from the camera centre to depth max_depth
  std::uint32_t stride = 1;   // project pixels (i * stride, j * stride) only: a documented sub-grid
};

// logp: f32 [K, H, W] or [1, K, H, W], per-pixel log-probabilities (a log-softmax), K <= kLabelMaxClasses.
// max_z: the elevation map's f32 max_z (storage_size() of g, g.dims[2] == 1).
// frame: i32 [K + 1, g.storage_size()]: channels 0..K-1 the frame's fixed-point sums, channel K the
// number of pixels that landed in the cell; zero before the first call (label_frame_clear) and after each merge.
UMWELT_API Event label_project(Context& ctx, const GridGeometry& g, const Tensor& max_z, const Tensor& logp,
                               const PinholeCamera& camera, const Tensor& frame, const Tensor& stats,
                               const LabelProjectionOptions& options = {});
// The same with a label image (u32 [H, W], e.g. the simulator's oracle labels): the pixel's
// distribution is `confidence` on its label and (1 - confidence) / (K - 1) on the others
// (log computed on the host in double, passed as two fixed-point integers).
UMWELT_API Event label_project_ids(Context& ctx, const GridGeometry& g, const Tensor& max_z, const Tensor& ids,
                                   std::uint32_t classes, float confidence, const PinholeCamera& camera,
                                   const Tensor& frame, const Tensor& stats, const LabelProjectionOptions& options = {});
// Sets a frame (i32 [K + 1, cells]) to zero.
UMWELT_API Event label_frame_clear(Context& ctx, const Tensor& frame);
// Per cell: if the frame has pixels there, class_sums[k] += float(frame[k]) / 256 (Eq. 5.6's running
// sums of log-probabilities), counts += frame[K]; frame reset to 0; labels = argmax_k class_sums
// (ties: the lowest k) where counts > 0, else kLabelUnknown. class_sums f32 [K, storage], counts and
// labels u32 [storage]. K is taken from class_sums' first dim and must match frame's (K + 1).
UMWELT_API Event label_merge(Context& ctx, const GridGeometry& g, const Tensor& frame, const Tensor& class_sums,
                             const Tensor& counts, const Tensor& labels);

}  // namespace umwelt::ops
