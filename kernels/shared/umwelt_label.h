/* umwelt label projection: per-pixel class log-probabilities of a camera
 * image projected onto a 2.5-D elevation map, shared by OpenCL C, GLSL and C++.
 * The rules are the ones docs/LABELS.md states; all three backends run these
 * functions, so every pixel lands in the same cell with the same integers.
 *
 * A pixel's ray goes from the camera centre t to t + max_depth * (R d),
 * d = ((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1), through the fixed point
 * and the 2-D walker of umwelt_ray.h exactly as umw_elev_ray walks a lidar ray.
 * It meets the surface in the first visited cell whose max_z is known and lies
 * at or above the ray's lowest height over its span in the cell.
 *
 * Frame sums: i32 [K + 1, chan]: channel k < K the sum of the pixels'
 * round(clamp(logp_k, -16, 0) * 256), channel K the pixel count, added with
 * integer atomics (the frame does not depend on pixel or thread order).
 */
#ifndef UMWELT_LABEL_H
#define UMWELT_LABEL_H
#include "umwelt_elevation.h"

#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* Read-only float buffers: the map's max_z, the log-probabilities, the camera. */
#if defined(__OPENCL_VERSION__)
#define UMW_LABEL_FLOATS __global const float*
#define UMW_LABEL_AT(b, i) (b)[i]
#elif defined(__cplusplus)
#define UMW_LABEL_FLOATS const float*
#define UMW_LABEL_AT(b, i) (b)[i]
#else
#define UMW_LABEL_FLOATS Floats
#define UMW_LABEL_AT(b, i) (b).v[i]
#endif

#define UMW_LABEL_MAX_CLASSES 32u
#define UMW_LABEL_UNKNOWN 0xffffffffu

/* Bits of umw_label_ray's result; stats[k] counts pixels with bit k. */
#define UMW_LABEL_HIT 1u  /* projected onto a cell */
#define UMW_LABEL_NONE 2u /* met no surface */
#define UMW_LABEL_BAD 4u  /* NaN / Inf log-probability, or an id >= classes: skipped */
#define UMW_LABEL_MISS 8u /* the ray touched no cell of the ROI (NONE is set too) */
#define UMW_LABEL_STATS 4u

/* The camera buffer (f32, UMW_LABEL_CAM_WORDS): R row-major 3x3, t, 1/fx,
 * 1/fy, cx, cy, max_depth. Too many words for the push constants. */
#define UMW_LABEL_CAM_T 9u
#define UMW_LABEL_CAM_IFX 12u
#define UMW_LABEL_CAM_IFY 13u
#define UMW_LABEL_CAM_CX 14u
#define UMW_LABEL_CAM_CY 15u
#define UMW_LABEL_CAM_DEPTH 16u
#define UMW_LABEL_CAM_WORDS 17u

/* Fixed point of a finite log-probability: clamp to [-16, 0], then
 * floor(x * 256 + 0.5) (* 256 is exact; so is + 0.5 up to a floor-preserving
 * rounding near 0). |result| <= 4096. */
UMW_FN int umw_label_fixed(float x) {
  const float c = x < -16.0f ? -16.0f : (x > 0.0f ? 0.0f : x);
  UMW_PRECISE float s = c * 256.0f;
  UMW_PRECISE float h = s + 0.5f;
  return UMW_INT(UMW_FLOOR(h));
}

/* True when one of the `classes` values lp[off + k * plane] is NaN or Inf. */
UMW_FN bool umw_label_bad(UMW_LABEL_FLOATS lp, uint off, uint plane, uint classes) {
  bool bad = false;
  for (uint k = 0u; k < classes; ++k) {
    const float x = UMW_LABEL_AT(lp, off + k * plane);
    bad = bad || UMW_ISNAN(x) || UMW_ISINF(x);
  }
  return bad;
}

/* End point of pixel (u, v)'s ray on world axis a (row a of R): every product
 * and sum rounded on its own (never fused), so every backend gets the same bits. */
UMW_FN float umw_label_end(UMW_LABEL_FLOATS cam, uint a, float dx, float dy) {
  UMW_PRECISE float m0 = UMW_LABEL_AT(cam, 3u * a) * dx;
  UMW_PRECISE float m1 = UMW_LABEL_AT(cam, 3u * a + 1u) * dy;
  UMW_PRECISE float s = m0 + m1;
  UMW_PRECISE float rd = s + UMW_LABEL_AT(cam, 3u * a + 2u); /* d_z = 1 */
  UMW_PRECISE float m = UMW_LABEL_AT(cam, UMW_LABEL_CAM_DEPTH) * rd;
  UMW_PRECISE float e = UMW_LABEL_AT(cam, UMW_LABEL_CAM_T + a) + m;
  return e;
}

/* Camera-frame direction component of pixel coordinate u: (u + 0.5 - c) * inv_f. */
UMW_FN float umw_label_dir(uint u, float c, float inv_f) {
  UMW_PRECISE float a = UMW_FLOAT(u) + 0.5f; /* exact below 2^23 */
  UMW_PRECISE float b = a - c;
  UMW_PRECISE float d = b * inv_f;
  return d;
}

/* The ray of pixel (u, v): returns UMW_LABEL_HIT with the storage index of the
 * cell it meets in cell[0], else UMW_LABEL_NONE (| UMW_LABEL_MISS). maxz: the
 * map's max_z at maxz_off; rx, ry, rz, inv_res: the ROI's low corner and
 * 1 / resolution; zscale = resolution * 2^-15; gx, gy: the 2-D grid geometry. */
UMW_FN uint umw_label_ray(uint u, uint v, UMW_LABEL_FLOATS cam, UMW_LABEL_FLOATS maxz, uint maxz_off, float rx, float ry,
                          float rz, float inv_res, float zscale, uint gx, uint gy, UMW_INOUT uint cell[1]) {
  const float dx = umw_label_dir(u, UMW_LABEL_AT(cam, UMW_LABEL_CAM_CX), UMW_LABEL_AT(cam, UMW_LABEL_CAM_IFX));
  const float dy = umw_label_dir(v, UMW_LABEL_AT(cam, UMW_LABEL_CAM_CY), UMW_LABEL_AT(cam, UMW_LABEL_CAM_IFY));
  const float px = umw_label_end(cam, 0u, dx, dy);
  const float py = umw_label_end(cam, 1u, dx, dy);
  const float pz = umw_label_end(cam, 2u, dx, dy);
  umw_i64 q0[3];
  umw_i64 q1[3];
  for (int a = 0; a < 3; ++a) { /* set by umw_ray_prepare unless the ray is dropped */
    q0[a] = UMW_I64(0);
    q1[a] = UMW_I64(0);
  }
  const uint prep = umw_ray_prepare(px, py, pz, UMW_LABEL_AT(cam, UMW_LABEL_CAM_T), UMW_LABEL_AT(cam, UMW_LABEL_CAM_T + 1u),
                                    UMW_LABEL_AT(cam, UMW_LABEL_CAM_T + 2u), rx, ry, rz, inv_res, 0u, 0u, q0, q1);
  if ((prep & UMW_RAY_DROPPED) != 0u) return UMW_LABEL_NONE | UMW_LABEL_MISS; /* far from the ROI, or zero length */
  const umw_i64 dz = q1[2] - q0[2];
  const uint dimx = umw_grid_dim(gx), dimy = umw_grid_dim(gy);
  /* The 2-D walk over x-y cells with the 3-D parameter t, as umw_elev_ray. */
  UmwRay ray;
  if (umw_ray_begin(UMW_RAY_ADDR(ray), q0[0], q0[1], UMW_I64(0), q1[0], q1[1], UMW_I64(0), dimx, dimy, 1u,
                    umw_grid_ring(gx), umw_grid_ring(gy), 0u) == 0)
    return UMW_LABEL_NONE | UMW_LABEL_MISS;
  const uint nbx = umw_grid_bricks(dimx), nby = umw_grid_bricks(dimy);
  umw_i64 za = umw_ray_at(q0[2], dz, ray.t_in[0], ray.t_in[1]); /* z where the walk entered the current cell */
  /* One loop with no loops inside (lavapipe's 65535-iteration limit, see umw_elev_ray). */
  int k = 1;
  while (k == 1) {
    const uint c = umw_ray_cell(UMW_RAY_ADDR(ray), nbx, nby, 0u);
    k = umw_ray_step(UMW_RAY_ADDR(ray), dimx, dimy, 1u);
    const umw_i64 zb = k == 2 ? q1[2]
                              : umw_ray_at(q0[2], dz, umw_ray_crossing_num(UMW_RAY_ADDR(ray)),
                                           umw_ray_crossing_den(UMW_RAY_ADDR(ray)));
    const float h = UMW_LABEL_AT(maxz, maxz_off + c);
    /* the ray's lowest height in the cell, as the elevation merge converts heights */
    if (h > UMW_NEG_INF && umw_elev_height(UMW_INT(za < zb ? za : zb), rz, zscale) <= h) {
      cell[0] = c;
      return UMW_LABEL_HIT;
    }
    za = zb;
  }
  return UMW_LABEL_NONE;
}

/* Merge of one frame sum into a running class sum: float(f) * (1 / 256), then
 * the add, each rounded on its own. */
UMW_FN float umw_label_accumulate(float sum, int f) {
  UMW_PRECISE float m = UMW_FLOAT(f) * 0.00390625f;
  UMW_PRECISE float s = sum + m;
  return s;
}

/* label_project / label_project_ids: one item per projected pixel (u, v) =
 * ((i % cols) * stride, (i / cols) * stride) of a width-wide image; pix_off:
 * the log-probabilities (class k of pixel (u, v) at pix_off + k * plane +
 * v * width + u) or the ids (pix_off + v * width + u); lp_hit / lp_miss: the
 * ids' fixed-point log-probabilities of their class and of every other;
 * frame: classes + 1 channels of chan cells at frame_off. */
#define UMW_FIELDS_LabelProjectParams(U, I, F)                                                                 \
  U(base) U(items) U(maxz_off) U(pix_off) U(frame_off) U(chan) U(stats_off) UMW_GRID_FIELDS(U) U(classes) \
  U(width) U(plane) U(stride) U(cols) I(lp_hit) I(lp_miss) F(roi_x) F(roi_y) F(roi_z) F(inv_res) F(zscale)
UMW_PARAMS(LabelProjectParams)
/* label_merge: one item per storage cell (chan of them). */
#define UMW_FIELDS_LabelMergeParams(U, I, F) \
  U(base) U(items) U(frame_off) U(chan) U(classes) U(sums_off) U(counts_off) U(labels_off)
UMW_PARAMS(LabelMergeParams)

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_LABEL_H */
