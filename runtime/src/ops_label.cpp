// Host side of the label family: argument checks and parameter structs.
// The rules the kernels follow: kernels/shared/umwelt_label.h and docs/LABELS.md.
#include <cmath>
#include <limits>
#include <vector>

#include "ops_support.hpp"
#include "umwelt/label_projection.hpp"
#include "umwelt/ops.hpp"
#include "umwelt_label.h"

namespace umwelt::ops {
namespace {
namespace abi = umwelt::abi;
using namespace support;

// The frame sums: up to kLabelMaxClasses + 1 planes of the grid's storage.
GridWords check_geometry(const GridGeometry& g, const std::string& name) {
  return check_grid_2d(g, name, kLabelMaxClasses + 1);
}

void check_classes(std::size_t k, const std::string& name, const char* what) {
  if (k < 1 || k > kLabelMaxClasses)
    fail(name, std::string(what) + ": " + std::to_string(k) + " classes, must be 1.." +
                   std::to_string(kLabelMaxClasses));
}

void check_cells(Context& ctx, const GridGeometry& g, const Tensor& t, DType dtype, const std::string& name,
                 const char* what) {
  check_owner(ctx, t, name, what);
  check_dtype(t, {dtype}, name, what);
  if (!t.is_contiguous() || t.numel() != g.storage_size())
    fail(name, std::string(what) + " " + t.describe() + " must be contiguous with the grid's " +
                   std::to_string(g.storage_size()) + " storage cells");
}

void check_frame(Context& ctx, const GridGeometry& g, const Tensor& frame, std::size_t k, const std::string& name) {
  check_owner(ctx, frame, name, "frame");
  check_dtype(frame, {DType::i32}, name, "frame");
  if (!frame.is_contiguous() || frame.shape() != Shape{k + 1, g.storage_size()})
    fail(name, "frame " + frame.describe() + " must be contiguous i32 [" + std::to_string(k + 1) + ", " +
                   std::to_string(g.storage_size()) + "] (K + 1 channels for K = " + std::to_string(k) + " classes)");
}

// A log-probability as the kernels' fixed point, computed in double.
std::int32_t fixed_log(double x) {
  const double c = std::min(0.0, std::max(-16.0, x));
  return static_cast<std::int32_t>(std::floor(c * double(kLabelFixedScale) + 0.5));
}

// What label_project and label_project_ids share: the checks of the map, the
// camera, the options, frame and stats, and the parameters they give.
abi::LabelProjectParams common(Context& ctx, const GridGeometry& g, const Tensor& max_z, std::size_t k,
                               std::size_t h, std::size_t w, const PinholeCamera& cam, const Tensor& frame,
                               const Tensor& stats, const LabelProjectionOptions& o, const std::string& name,
                               std::vector<float>& cam_words) {
  const GridWords words = check_geometry(g, name);
  check_cells(ctx, g, max_z, DType::f32, name, "max_z");
  check_frame(ctx, g, frame, k, name);
  check_owner(ctx, stats, name, "stats");
  check_dtype(stats, {DType::u32}, name, "stats");
  if (!stats.is_contiguous() || stats.numel() < kLabelProjectionStats)
    fail(name, "stats " + stats.describe() + " must be contiguous u32 with " +
                   std::to_string(kLabelProjectionStats) + " counters");
  for (float v : {cam.fx, cam.fy, cam.cx, cam.cy})
    if (!std::isfinite(v)) fail(name, "camera intrinsics fx, fy, cx, cy must be finite");
  for (float v : cam.world_from_camera)
    if (!std::isfinite(v)) fail(name, "camera world_from_camera must be finite");
  if (!(cam.fx > 0.f) || !(cam.fy > 0.f))
    fail(name, "camera fx and fy must be > 0, got " + std::to_string(cam.fx) + ", " + std::to_string(cam.fy));
  if (!(o.max_depth > 0.f) || !std::isfinite(o.max_depth))
    fail(name, "max_depth must be finite and > 0, got " + std::to_string(o.max_depth));
  if (o.stride < 1) fail(name, "stride must be >= 1");
  const std::size_t cols = (w + o.stride - 1) / o.stride, rows = (h + o.stride - 1) / o.stride;
  if (cols * rows > kLabelMaxPixels)
    fail(name, "image of " + std::to_string(w) + " x " + std::to_string(h) + " at stride " + std::to_string(o.stride) +
                   " projects " + std::to_string(cols * rows) + " pixels, more than the " +
                   std::to_string(kLabelMaxPixels) + " one frame sum can hold without overflow (merge between calls)");
  if (k * h * w > std::numeric_limits<std::uint32_t>::max() / 2)
    fail(name, "image of " + std::to_string(k * h * w) + " values exceeds what a kernel indexes");
  const auto& m = cam.world_from_camera;
  // R row-major, then t, 1/fx, 1/fy, cx, cy, max_depth (umwelt_label.h).
  cam_words = {m[0],        m[1],        m[2],   m[4],   m[5],       m[6], m[8], m[9], m[10], m[3], m[7], m[11],
               1.f / cam.fx, 1.f / cam.fy, cam.cx, cam.cy, o.max_depth};
  abi::LabelProjectParams p{};
  p.maxz_off = u32(max_z.offset(), name, "offset");
  p.frame_off = u32(frame.offset(), name, "offset");
  p.chan = u32(g.storage_size(), name, "cells");
  p.stats_off = u32(stats.offset(), name, "offset");
  p.grid_x = words.x;
  p.grid_y = words.y;
  p.grid_z = words.z;  // the one grid encoding (umwelt_grid.h); the 2-D walk does not read it
  p.classes = static_cast<std::uint32_t>(k);
  p.width = static_cast<std::uint32_t>(w);
  p.plane = static_cast<std::uint32_t>(w * h);
  p.stride = o.stride;
  p.cols = static_cast<std::uint32_t>(cols);
  p.roi_x = g.roi_min[0];
  p.roi_y = g.roi_min[1];
  p.roi_z = g.roi_min[2];
  p.inv_res = 1.f / g.resolution;
  p.zscale = std::ldexp(g.resolution, -UMW_RAY_FRAC_BITS);
  p.items = static_cast<std::uint32_t>(cols * rows);
  return p;
}

Event run(Context& ctx, const char* entry, const Tensor& max_z, const Tensor& pix, const Tensor& frame,
          const Tensor& stats, abi::LabelProjectParams p, const std::vector<float>& cam_words) {
  if (p.items == 0) return Event();
  // The camera words, then the max height per brick and per super-block of the map
  // (label_blocks), which let the walk pass over whole blocks (umwelt_label.h).
  const std::uint32_t dimx = abi::umw_grid_dim(p.grid_x), dimy = abi::umw_grid_dim(p.grid_y);
  const std::uint32_t bricks = abi::umw_grid_bricks(dimx) * abi::umw_grid_bricks(dimy),
                      supers = abi::umw_label_supers(dimx) * abi::umw_label_supers(dimy);
  Tensor cam = ctx.tensor(DType::f32, {cam_words.size() + bricks + supers});
  cam.slice(0, 0, cam_words.size()).upload(cam_words);  // blocking: the buffer stays alive with the dispatches
  abi::LabelBlocksParams b{};
  b.maxz_off = p.maxz_off;
  b.grid_x = p.grid_x;
  b.grid_y = p.grid_y;
  b.grid_z = p.grid_z;
  launch(ctx, "label_blocks", {&max_z.buffer(), &cam.buffer()}, b, bricks);
  b.level = 1;
  launch(ctx, "label_blocks", {&max_z.buffer(), &cam.buffer()}, b, supers);
  return launch(ctx, entry, {&max_z.buffer(), &pix.buffer(), &cam.buffer(), &frame.buffer(), &stats.buffer()}, p,
                p.items);
}

}  // namespace

Event label_project(Context& ctx, const GridGeometry& g, const Tensor& max_z, const Tensor& logp,
                    const PinholeCamera& camera, const Tensor& frame, const Tensor& stats,
                    const LabelProjectionOptions& options) {
  const std::string name = "label_project";
  check_owner(ctx, logp, name, "logp");
  check_dtype(logp, {DType::f32}, name, "logp");
  const Shape& s = logp.shape();
  if (!logp.is_contiguous() || !(s.size() == 3 || (s.size() == 4 && s[0] == 1)))
    fail(name, "logp " + logp.describe() + " must be contiguous f32 [K, H, W] or [1, K, H, W]");
  const std::size_t k = s[s.size() - 3], h = s[s.size() - 2], w = s[s.size() - 1];
  check_classes(k, name, "logp");
  std::vector<float> cam;
  abi::LabelProjectParams p = common(ctx, g, max_z, k, h, w, camera, frame, stats, options, name, cam);
  p.pix_off = u32(logp.offset(), name, "offset");
  return run(ctx, "label_project", max_z, logp, frame, stats, p, cam);
}

Event label_project_ids(Context& ctx, const GridGeometry& g, const Tensor& max_z, const Tensor& ids,
                        std::uint32_t classes, float confidence, const PinholeCamera& camera, const Tensor& frame,
                        const Tensor& stats, const LabelProjectionOptions& options) {
  const std::string name = "label_project_ids";
  check_owner(ctx, ids, name, "ids");
  check_dtype(ids, {DType::u32}, name, "ids");
  if (!ids.is_contiguous() || ids.shape().size() != 2)
    fail(name, "ids " + ids.describe() + " must be contiguous u32 [H, W]");
  check_classes(classes, name, "classes");
  if (classes < 2) fail(name, "classes must be >= 2 for a label image (confidence must lie in (1/K, 1))");
  if (!(confidence > 1.0 / classes) || !(confidence < 1.f))
    fail(name, "confidence " + std::to_string(confidence) + " must lie in (1/K, 1) = (" +
                   std::to_string(1.0 / classes) + ", 1)");
  std::vector<float> cam;
  abi::LabelProjectParams p =
      common(ctx, g, max_z, classes, ids.shape()[0], ids.shape()[1], camera, frame, stats, options, name, cam);
  p.pix_off = u32(ids.offset(), name, "offset");
  p.lp_hit = fixed_log(std::log(double(confidence)));
  p.lp_miss = fixed_log(std::log((1.0 - double(confidence)) / double(classes - 1)));
  return run(ctx, "label_project_ids", max_z, ids, frame, stats, p, cam);
}

Event label_frame_clear(Context& ctx, const Tensor& frame) {
  const std::string name = "label_frame_clear";
  check_owner(ctx, frame, name, "frame");
  check_dtype(frame, {DType::i32}, name, "frame");
  if (!frame.is_contiguous() || frame.shape().size() != 2 || frame.shape()[0] < 2 ||
      frame.shape()[0] > kLabelMaxClasses + 1)
    fail(name, "frame " + frame.describe() + " must be contiguous i32 [K + 1, cells], K in 1.." +
                   std::to_string(kLabelMaxClasses));
  return fill(ctx, frame, std::int32_t{0});
}

Event label_merge(Context& ctx, const GridGeometry& g, const Tensor& frame, const Tensor& class_sums,
                  const Tensor& counts, const Tensor& labels) {
  const std::string name = "label_merge";
  check_geometry(g, name);
  check_owner(ctx, class_sums, name, "class_sums");
  check_dtype(class_sums, {DType::f32}, name, "class_sums");
  if (!class_sums.is_contiguous() || class_sums.shape().size() != 2 || class_sums.shape()[1] != g.storage_size())
    fail(name, "class_sums " + class_sums.describe() + " must be contiguous f32 [K, " +
                   std::to_string(g.storage_size()) + "]");
  const std::size_t k = class_sums.shape()[0];
  check_classes(k, name, "class_sums");
  check_frame(ctx, g, frame, k, name);
  check_cells(ctx, g, counts, DType::u32, name, "counts");
  check_cells(ctx, g, labels, DType::u32, name, "labels");
  abi::LabelMergeParams p{};
  p.frame_off = u32(frame.offset(), name, "offset");
  p.chan = u32(g.storage_size(), name, "cells");
  p.classes = static_cast<std::uint32_t>(k);
  p.sums_off = u32(class_sums.offset(), name, "offset");
  p.counts_off = u32(counts.offset(), name, "offset");
  p.labels_off = u32(labels.offset(), name, "offset");
  return launch(ctx, "label_merge", {&frame.buffer(), &class_sums.buffer(), &counts.buffer(), &labels.buffer()}, p,
                p.chan);
}

}  // namespace umwelt::ops
