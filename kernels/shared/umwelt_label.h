/* umwelt label projection: per-pixel class log-probabilities of a camera
 * image projected onto a 2.5-D elevation map, shared by OpenCL C, GLSL and C++.
 * The rules are the ones docs/LABELS.md states; all three backends run these
 * functions, so every pixel lands in the same cell with the same integers.
 *
 * A pixel's ray goes from the camera centre t to t + max_depth * (R d),
 * d = ((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1), through the fixed point
 * and the 2-D walker of umwelt_ray.h exactly as umw_elev_ray walks a lidar ray.
 * It meets the surface in the first visited cell whose max_z is known and lies
 * at or above the ray's lowest height over its span in the cell; the walk
 * passes over whole blocks of cells that cannot meet it, with the same result.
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

/* The camera buffer (f32): UMW_LABEL_CAM_WORDS words, R row-major 3x3, t,
 * 1/fx, 1/fy, cx, cy, max_depth (too many for the push constants), then the
 * map's max height per brick and per super-block (label_blocks, below). */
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

/* ---- skipping blocks ------------------------------------------------------
 * Two levels of blocks of physical cells: bricks of 8 x 8 (the storage bricks,
 * umwelt_grid.h) and super-blocks of 64 x 64 (8 x 8 bricks), cut at the grid's
 * edge. After the camera words, the camera buffer holds per brick b (word
 * UMW_LABEL_CAM_WORDS + b) and then per super-block the largest known max_z
 * of its cells, -inf when it has none (the label_blocks entry, before each
 * projection). When the walk enters a block it computes, in closed form, the
 * step that leaves it; if the ray's lowest z over its span in the block (the
 * lower of its z at entry and at that step's crossing: z is monotone along the
 * ray) is above the block's max, no cell of the block can meet the surface
 * (each cell's lowest z is at least that, each max_z at most the block's), and
 * the walker jumps to the block's last cell on the ray: the same integer state
 * that stepping cell by cell reaches, so the same cells, the same result. */
#define UMW_LABEL_SUPER_SHIFT 6u

/* Super-blocks along an axis of dim cells. */
UMW_FN uint umw_label_supers(uint dim) { return (dim + 63u) >> UMW_LABEL_SUPER_SHIFT; }

/* The largest known max_z of brick `brick` (nbx bricks along x) of a dimx x
 * dimy 2-D grid, cells beyond the grid's edge not read; -inf when none is
 * known. NaN cells never meet the surface and are passed over. */
UMW_FN float umw_label_brick_max(UMW_LABEL_FLOATS maxz, uint maxz_off, uint brick, uint nbx, uint dimx, uint dimy) {
  const uint x0 = (brick % nbx) << UMW_BRICK_SHIFT, y0 = (brick / nbx) << UMW_BRICK_SHIFT;
  const uint nx = dimx - x0 < 8u ? dimx - x0 : 8u, ny = dimy - y0 < 8u ? dimy - y0 : 8u;
  const uint first = maxz_off + (brick << (UMW_BRICK_SHIFT + UMW_BRICK_SHIFT));
  float m = UMW_NEG_INF;
  for (uint j = 0u; j < ny; ++j)
    for (uint i = 0u; i < nx; ++i) {
      const float h = UMW_LABEL_AT(maxz, first + (j << UMW_BRICK_SHIFT) + i);
      m = h > m ? h : m;
    }
  return m;
}

/* The largest of the brick maxima (nbx x nby of them at bricks) that
 * super-block `sup` (nsx along x) covers. */
UMW_FN float umw_label_super_max(UMW_LABEL_FLOATS bricks, uint first, uint sup, uint nsx, uint nbx, uint nby) {
  const uint x0 = (sup % nsx) << 3u, y0 = (sup / nsx) << 3u;
  const uint nx = nbx - x0 < 8u ? nbx - x0 : 8u, ny = nby - y0 < 8u ? nby - y0 : 8u;
  float m = UMW_NEG_INF;
  for (uint j = 0u; j < ny; ++j)
    for (uint i = 0u; i < nx; ++i) {
      const float h = UMW_LABEL_AT(bricks, first + (y0 + j) * nbx + x0 + i);
      m = h > m ? h : m;
    }
  return m;
}

/* Item i of label_blocks at `level` (0: bricks, 1: super-blocks, read from
 * the bricks' words of cam): its value, and in word[0] the camera buffer word
 * it goes to. gx, gy: the 2-D grid geometry. */
UMW_FN float umw_label_blocks_item(UMW_LABEL_FLOATS maxz, uint maxz_off, UMW_LABEL_FLOATS cam, uint level, uint i,
                                   uint gx, uint gy, UMW_INOUT uint word[1]) {
  const uint dimx = umw_grid_dim(gx), dimy = umw_grid_dim(gy);
  const uint nbx = umw_grid_bricks(dimx), nby = umw_grid_bricks(dimy);
  word[0] = UMW_LABEL_CAM_WORDS + (level == 0u ? i : nbx * nby + i);
  if (level == 0u) return umw_label_brick_max(maxz, maxz_off, i, nbx, dimx, dimy);
  return umw_label_super_max(cam, UMW_LABEL_CAM_WORDS, i, umw_label_supers(dimx), nbx, nby);
}

/* Axis a's part of leaving the current block (2^shift cells, cut at dim):
 * the number of steps m[0] up to and including the one that leaves the block
 * or the ROI, and that step's crossing numerator n[0]; returns false when the
 * axis leaves neither inside the block (it runs out of steps: the ray ends).
 * No loops (lavapipe). */
UMW_FN bool umw_label_axis_exit(UMW_RAY_REF ray, int a, uint dim, uint shift, UMW_INOUT int m[1],
                                UMW_INOUT umw_i64 n[1]) {
  const int p = UMW_INT(UMW_RAY(ray).phys[a]);
  const int size = 1 << shift;
  const int lo = p & ~(size - 1);
  const int hi = lo + size < UMW_INT(dim) ? lo + size : UMW_INT(dim);
  const int st = UMW_RAY(ray).step[a];
  const int k = st > 0 ? hi - p : p - lo + 1; /* steps to the block's edge */
  const int rem = UMW_RAY(ray).rem[a];
  m[0] = rem < k ? rem : k;
  const int taken = UMW_RAY(ray).rem0[a] - rem;
  n[0] = UMW_RAY(ray).num[a] + UMW_I64(taken + m[0] - 1) * UMW_I64(UMW_RAY_ONE);
  return st != 0 && rem > 0 && (rem >= k || UMW_RAY(ray).exits[a] != 0);
}

/* Steps axis o takes before the crossing n / d of the other axis: crossings
 * num_o + j * ONE (j from the first inside the ROI) at or before it when o is
 * y (ties: y first), strictly before it when o is x; less those taken, at
 * most those left. */
UMW_FN int umw_label_steps_before(UMW_RAY_REF ray, int o, umw_i64 n, umw_i64 d) {
  const umw_i64 x = n * UMW_RAY(ray).den[o] - UMW_RAY(ray).num[o] * d;
  const umw_i64 w = d * UMW_I64(UMW_RAY_ONE);
  umw_i64 c = UMW_I64(0);
  if (o == 1)
    c = x < UMW_I64(0) ? UMW_I64(0) : x / w + UMW_I64(1);
  else
    c = x <= UMW_I64(0) ? UMW_I64(0) : (x - UMW_I64(1)) / w + UMW_I64(1);
  c -= UMW_I64(UMW_RAY(ray).rem0[o] - UMW_RAY(ray).rem[o]);
  const umw_i64 left = UMW_I64(UMW_RAY(ray).rem[o]);
  c = c < UMW_I64(0) ? UMW_I64(0) : (c > left ? left : c);
  return UMW_INT(c);
}

/* The step that leaves the current block (2^shift cells): returns its axis
 * with its crossing n[0] / d[0] and in m[0] the steps that axis takes up to
 * and including it; -1 when the walk ends inside the block. */
UMW_FN int umw_label_block_exit(UMW_RAY_REF ray, uint dimx, uint dimy, uint shift, UMW_INOUT umw_i64 n[1],
                                UMW_INOUT umw_i64 d[1], UMW_INOUT int m[1]) {
  int mx[1];
  int my[1];
  umw_i64 nx[1];
  umw_i64 ny[1];
  mx[0] = 0; my[0] = 0; nx[0] = UMW_I64(0); ny[0] = UMW_I64(0);
  const bool ex = umw_label_axis_exit(ray, 0, dimx, shift, mx, nx);
  const bool ey = umw_label_axis_exit(ray, 1, dimy, shift, my, ny);
  if (!ex && !ey) return -1;
  /* x first only when its crossing is strictly earlier (the walker's ties: y) */
  const bool x_first = ex && (!ey || nx[0] * UMW_RAY(ray).den[1] < ny[0] * UMW_RAY(ray).den[0]);
  n[0] = x_first ? nx[0] : ny[0];
  d[0] = UMW_RAY(ray).den[x_first ? 0 : 1];
  m[0] = x_first ? mx[0] : my[0];
  return x_first ? 0 : 1;
}

/* umw_ray_step of the 2-D walk (z never steps: rem[2] == 0, s[2] == 0, so
 * e[1] and e[2] never change): the same decisions (ties: y) and results. */
UMW_FN int umw_label_step(UMW_RAY_REF ray, uint dimx, uint dimy) {
  const bool a0 = UMW_RAY(ray).rem[0] > 0;
  const bool a1 = UMW_RAY(ray).rem[1] > 0;
  if (!(a0 || a1)) return 2;
  const bool x_first = a0 && (!a1 || UMW_RAY(ray).e[0] < UMW_I64(0));
  const int a = x_first ? 0 : 1;
  UMW_RAY(ray).axis = a;
  UMW_RAY(ray).rem[a] -= 1;
  if (UMW_RAY(ray).rem[a] == 0 && UMW_RAY(ray).exits[a] != 0) return 0;
  UMW_RAY(ray).e[0] += x_first ? UMW_RAY(ray).s[1] : -UMW_RAY(ray).s[0];
  const uint dim = x_first ? dimx : dimy;
  uint ph = UMW_RAY(ray).phys[a] + UMW_UINT(UMW_RAY(ray).step[a]);
  ph = ph == dim ? 0u : ph;
  ph = ph == 0xffffffffu ? dim - 1u : ph;
  UMW_RAY(ray).phys[a] = ph;
  return 1;
}

/* Takes sx steps on x and sy on y at once, inside one block (no wrap): the
 * state umw_label_step reaches after those steps. */
UMW_FN void umw_label_skip(UMW_RAY_REF ray, int sx, int sy) {
  UMW_RAY(ray).rem[0] -= sx;
  UMW_RAY(ray).rem[1] -= sy;
  UMW_RAY(ray).e[0] += UMW_I64(sx) * UMW_RAY(ray).s[1] - UMW_I64(sy) * UMW_RAY(ray).s[0];
  UMW_RAY(ray).phys[0] = UMW_UINT(UMW_INT(UMW_RAY(ray).phys[0]) + UMW_RAY(ray).step[0] * sx);
  UMW_RAY(ray).phys[1] = UMW_UINT(UMW_INT(UMW_RAY(ray).phys[1]) + UMW_RAY(ray).step[1] * sy);
}

/* The walk's test of the current block (2^shift cells) with max height bm,
 * za the ray's z where it entered the current cell (q0z, q1z: the ray's z at
 * its ends): 0 when a cell of the block may meet the ray; else the block is
 * passed over: 1 when the walk goes on past it (the walker on the first cell
 * after it, za its entry z), 2 when the walk is over (it ends in the block or
 * leaves the ROI). */
UMW_FN int umw_label_pass(UMW_RAY_REF ray, uint dimx, uint dimy, uint shift, float bm, UMW_INOUT umw_i64 za[1],
                          umw_i64 q0z, umw_i64 q1z, float rz, float zscale) {
  const bool known = bm > UMW_NEG_INF;
  /* entering at or below the block's max: no need for the exit */
  if (known && umw_elev_height(UMW_INT(za[0]), rz, zscale) <= bm) return 0;
  umw_i64 n[1];
  umw_i64 d[1];
  int m[1];
  n[0] = UMW_I64(0); d[0] = UMW_I64(1); m[0] = 0;
  const int a = umw_label_block_exit(ray, dimx, dimy, shift, n, d, m);
  const umw_i64 zx = a < 0 ? q1z : umw_ray_at(q0z, q1z - q0z, n[0], d[0]);
  /* za is above the max: the ray's lowest point in the block is where it leaves */
  if (known && umw_elev_height(UMW_INT(zx), rz, zscale) <= bm) return 0;
  if (a < 0) return 2;
  /* to the block's last cell on the ray: the steps before the one that leaves */
  const int other = umw_label_steps_before(ray, 1 - a, n[0], d[0]);
  umw_label_skip(ray, a == 0 ? m[0] - 1 : other, a == 0 ? other : m[0] - 1);
  za[0] = zx;
  return umw_label_step(ray, dimx, dimy) == 1 ? 1 : 2; /* the step out of the block (0: out of the ROI) */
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
  umw_i64 za[1];
  za[0] = umw_ray_at(q0[2], dz, ray.t_in[0], ray.t_in[1]); /* z where the walk entered the current cell */
  const uint nsx = umw_label_supers(dimx);
  const uint supers = UMW_LABEL_CAM_WORDS + nbx * nby; /* the super-blocks' words */
  /* One loop with no loops inside (lavapipe's 65535-iteration limit, see umw_elev_ray). */
  int k = 1;
  uint sup = 0xffffffffu, brick = 0xffffffffu; /* the blocks of the last cell tested */
  while (k == 1) {
    /* entering a block: pass over it when no cell of it can meet the ray */
    const uint sb = (ray.phys[1] >> UMW_LABEL_SUPER_SHIFT) * nsx + (ray.phys[0] >> UMW_LABEL_SUPER_SHIFT);
    if (sb != sup) {
      sup = sb;
      const int r = umw_label_pass(UMW_RAY_ADDR(ray), dimx, dimy, UMW_LABEL_SUPER_SHIFT,
                                   UMW_LABEL_AT(cam, supers + sb), za, q0[2], q1[2], rz, zscale);
      if (r == 2) return UMW_LABEL_NONE;
      if (r == 1) continue;
    }
    const uint b = (ray.phys[1] >> UMW_BRICK_SHIFT) * nbx + (ray.phys[0] >> UMW_BRICK_SHIFT);
    if (b != brick) {
      brick = b;
      const int r = umw_label_pass(UMW_RAY_ADDR(ray), dimx, dimy, UMW_BRICK_SHIFT,
                                   UMW_LABEL_AT(cam, UMW_LABEL_CAM_WORDS + b), za, q0[2], q1[2], rz, zscale);
      if (r == 2) return UMW_LABEL_NONE;
      if (r == 1) continue;
    }
    const uint c = umw_ray_cell(UMW_RAY_ADDR(ray), nbx, nby, 0u);
    k = umw_label_step(UMW_RAY_ADDR(ray), dimx, dimy);
    const umw_i64 zb = k == 2 ? q1[2]
                              : umw_ray_at(q0[2], dz, umw_ray_crossing_num(UMW_RAY_ADDR(ray)),
                                           umw_ray_crossing_den(UMW_RAY_ADDR(ray)));
    const float h = UMW_LABEL_AT(maxz, maxz_off + c);
    /* the ray's lowest height in the cell, as the elevation merge converts heights */
    if (h > UMW_NEG_INF && umw_elev_height(UMW_INT(za[0] < zb ? za[0] : zb), rz, zscale) <= h) {
      cell[0] = c;
      return UMW_LABEL_HIT;
    }
    za[0] = zb;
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
/* label_blocks: level 0, one item per storage brick i: cam[UMW_LABEL_CAM_WORDS
 * + i] = umw_label_brick_max; level 1 (after level 0), one item per
 * super-block i: the word after the bricks' = umw_label_super_max. */
#define UMW_FIELDS_LabelBlocksParams(U, I, F) U(base) U(items) U(maxz_off) UMW_GRID_FIELDS(U) U(level)
UMW_PARAMS(LabelBlocksParams)
/* label_merge: one item per storage cell (chan of them). */
#define UMW_FIELDS_LabelMergeParams(U, I, F) \
  U(base) U(items) U(frame_off) U(chan) U(classes) U(sums_off) U(counts_off) U(labels_off)
UMW_PARAMS(LabelMergeParams)

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_LABEL_H */
