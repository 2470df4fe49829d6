/* label family: class log-probabilities of camera pixels projected onto a
 * 2.5-D elevation map and merged into per-cell running sums. Contract:
 * docs/LABELS.md; the per-pixel and per-cell rules are in shared/umwelt_label.h.
 * 32-bit integer atomic adds (OpenCL 1.1 atomic_add on int) make a frame's
 * sums independent of the order in which work-items run. */
#pragma OPENCL FP_CONTRACT OFF
#include "umwelt_label.h"

/* Counts a pixel's result bits in the stats. */
void label_count(__global uint* stats, uint stats_off, uint r) {
  for (uint k = 0u; k < UMW_LABEL_STATS; ++k)
    if ((r >> k) & 1u) atomic_inc(&stats[stats_off + k]);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void label_project(__global const float* maxz, __global const float* lp, __global const float* cam, __global int* frame,
                   __global uint* stats, LabelProjectParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint u = (i % p.cols) * p.stride, v = (i / p.cols) * p.stride;
  const uint off = p.pix_off + v * p.width + u;
  if (umw_label_bad(lp, off, p.plane, p.classes)) {
    label_count(stats, p.stats_off, UMW_LABEL_BAD);
    return;
  }
  uint cell[1];
  cell[0] = 0u;
  const uint r = umw_label_ray(u, v, cam, maxz, p.maxz_off, p.roi_x, p.roi_y, p.roi_z, p.inv_res, p.zscale, p.grid_x,
                               p.grid_y, cell);
  if (r == UMW_LABEL_HIT) {
    const uint c = p.frame_off + cell[0];
    for (uint k = 0u; k < p.classes; ++k) atomic_add(&frame[c + k * p.chan], umw_label_fixed(lp[off + k * p.plane]));
    atomic_inc(&frame[c + p.classes * p.chan]);
  }
  label_count(stats, p.stats_off, r);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void label_project_ids(__global const float* maxz, __global const uint* ids, __global const float* cam,
                       __global int* frame, __global uint* stats, LabelProjectParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint u = (i % p.cols) * p.stride, v = (i / p.cols) * p.stride;
  const uint id = ids[p.pix_off + v * p.width + u];
  if (id >= p.classes) {
    label_count(stats, p.stats_off, UMW_LABEL_BAD);
    return;
  }
  uint cell[1];
  cell[0] = 0u;
  const uint r = umw_label_ray(u, v, cam, maxz, p.maxz_off, p.roi_x, p.roi_y, p.roi_z, p.inv_res, p.zscale, p.grid_x,
                               p.grid_y, cell);
  if (r == UMW_LABEL_HIT) {
    const uint c = p.frame_off + cell[0];
    for (uint k = 0u; k < p.classes; ++k) atomic_add(&frame[c + k * p.chan], k == id ? p.lp_hit : p.lp_miss);
    atomic_inc(&frame[c + p.classes * p.chan]);
  }
  label_count(stats, p.stats_off, r);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void label_blocks(__global const float* maxz, __global float* cam, LabelBlocksParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  uint word[1];
  word[0] = 0u;
  const float m = umw_label_blocks_item(maxz, p.maxz_off, cam, p.level, i, p.grid_x, p.grid_y, word);
  cam[word[0]] = m;
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void label_merge(__global int* frame, __global float* sums, __global uint* counts, __global uint* labels,
                 LabelMergeParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint f = p.frame_off + i;
  const int n = frame[f + p.classes * p.chan];
  uint count = counts[p.counts_off + i];
  if (n != 0) {
    for (uint k = 0u; k < p.classes; ++k) {
      const uint s = p.sums_off + k * p.chan + i;
      sums[s] = umw_label_accumulate(sums[s], frame[f + k * p.chan]);
      frame[f + k * p.chan] = 0;
    }
    frame[f + p.classes * p.chan] = 0;
    count += (uint)n;
    counts[p.counts_off + i] = count;
  }
  uint best = UMW_LABEL_UNKNOWN;
  if (count > 0u) {
    best = 0u;
    float top = sums[p.sums_off + i];
    for (uint k = 1u; k < p.classes; ++k) { /* ties: the lowest class */
      const float s = sums[p.sums_off + k * p.chan + i];
      if (s > top) {
        top = s;
        best = k;
      }
    }
  }
  labels[p.labels_off + i] = best;
}
