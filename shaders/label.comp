#version 450
// label family: camera pixels' class log-probabilities projected onto a 2.5-D
// elevation map, with 32-bit integer atomic adds so a frame's sums do not
// depend on invocation order. Contract: docs/LABELS.md; the rules are in
// shared/umwelt_label.h.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "common.glsl"

layout(buffer_reference, std430, buffer_reference_align = 4) buffer LabelInts { int v[]; };
#include "umwelt_label.h"
#include "label_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_label_project) || defined(UMW_ENTRY_label_project_ids)
void count_stats(uint r) {
  for (uint k = 0u; k < UMW_LABEL_STATS; ++k)
    if (((r >> k) & 1u) != 0u) atomicAdd(Uints(p.stats_addr).v[p.stats_off + k], 1u);
}
#endif

#if defined(UMW_ENTRY_label_project)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint u = (i % p.cols) * p.stride, v = (i / p.cols) * p.stride;
  const uint off = p.pix_off + v * p.width + u;
  Floats lp = Floats(p.pix_addr);
  if (umw_label_bad(lp, off, p.plane, p.classes)) {
    count_stats(UMW_LABEL_BAD);
    return;
  }
  uint cell[1];
  cell[0] = 0u;
  const uint r = umw_label_ray(u, v, Floats(p.cam_addr), Floats(p.maxz_addr), p.maxz_off, p.roi_x, p.roi_y, p.roi_z,
                               p.inv_res, p.zscale, p.grid_x, p.grid_y, cell);
  if (r == UMW_LABEL_HIT) {
    LabelInts frame = LabelInts(p.frame_addr);
    const uint c = p.frame_off + cell[0];
    for (uint k = 0u; k < p.classes; ++k) atomicAdd(frame.v[c + k * p.chan], umw_label_fixed(lp.v[off + k * p.plane]));
    atomicAdd(frame.v[c + p.classes * p.chan], 1);
  }
  count_stats(r);
}
#endif

#if defined(UMW_ENTRY_label_project_ids)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint u = (i % p.cols) * p.stride, v = (i / p.cols) * p.stride;
  const uint id = Uints(p.pix_addr).v[p.pix_off + v * p.width + u];
  if (id >= p.classes) {
    count_stats(UMW_LABEL_BAD);
    return;
  }
  uint cell[1];
  cell[0] = 0u;
  const uint r = umw_label_ray(u, v, Floats(p.cam_addr), Floats(p.maxz_addr), p.maxz_off, p.roi_x, p.roi_y, p.roi_z,
                               p.inv_res, p.zscale, p.grid_x, p.grid_y, cell);
  if (r == UMW_LABEL_HIT) {
    LabelInts frame = LabelInts(p.frame_addr);
    const uint c = p.frame_off + cell[0];
    for (uint k = 0u; k < p.classes; ++k) atomicAdd(frame.v[c + k * p.chan], k == id ? p.lp_hit : p.lp_miss);
    atomicAdd(frame.v[c + p.classes * p.chan], 1);
  }
  count_stats(r);
}
#endif

#if defined(UMW_ENTRY_label_blocks)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  uint word[1];
  word[0] = 0u;
  const float m =
      umw_label_blocks_item(Floats(p.maxz_addr), p.maxz_off, Floats(p.cam_addr), p.level, i, p.grid_x, p.grid_y, word);
  Floats(p.cam_addr).v[word[0]] = m;
}
#endif

#if defined(UMW_ENTRY_label_merge)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  LabelInts frame = LabelInts(p.frame_addr);
  Floats sums = Floats(p.sums_addr);
  Uints counts = Uints(p.counts_addr);
  const uint f = p.frame_off + i;
  const int n = frame.v[f + p.classes * p.chan];
  uint count = counts.v[p.counts_off + i];
  if (n != 0) {
    for (uint k = 0u; k < p.classes; ++k) {
      const uint s = p.sums_off + k * p.chan + i;
      sums.v[s] = umw_label_accumulate(sums.v[s], frame.v[f + k * p.chan]);
      frame.v[f + k * p.chan] = 0;
    }
    frame.v[f + p.classes * p.chan] = 0;
    count += uint(n);
    counts.v[p.counts_off + i] = count;
  }
  uint best = UMW_LABEL_UNKNOWN;
  if (count > 0u) {
    best = 0u;
    float top = sums.v[p.sums_off + i];
    for (uint k = 1u; k < p.classes; ++k) {  // ties: the lowest class
      const float s = sums.v[p.sums_off + k * p.chan + i];
      if (s > top) {
        top = s;
        best = k;
      }
    }
  }
  Uints(p.labels_addr).v[p.labels_off + i] = best;
}
#endif
