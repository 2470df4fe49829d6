/* gemm family: tiled, optionally batched matrix product with a fused
 * epilogue, out = act(alpha * a @ b + beta * c). One work-group per output
 * tile (geometry in umwelt_abi.h): each step stages BK k-values of the a and
 * b tiles in local memory, then every item updates its RM x RN register block.
 * Contract: docs/KERNELS.md. */
#include "umwelt_gemm.h"

#define TILE_M UMW_GEMM_TILE_M
#define TILE_N UMW_GEMM_TILE_N(UMW_WG)
#define TX (UMW_WG / UMW_GEMM_TY)
#define BK UMW_GEMM_BK
#if UMW_GEMM_RN != 4u
#error "gemm_tiled holds a float4 of columns per row"
#endif

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void gemm_tiled(__global const float* a, __global const float* b, __global const float* c, __global float* out,
                GemmParams p) {
  __local float as[BK * TILE_M]; /* [k][row] */
  __local float bs[BK * TILE_N]; /* [k][col] */
  const uint lid = (uint)get_local_id(0);
  /* base is a multiple of UMW_WG, so this is the same for the whole group */
  const uint group = (p.base + (uint)get_global_id(0)) / UMW_WG;
  if (group * UMW_WG >= p.items) return;
  const uint tiles_n = (p.n + TILE_N - 1u) / TILE_N;
  const uint tiles = ((p.m + TILE_M - 1u) / TILE_M) * tiles_n;
  const uint batch = group / tiles;
  const uint row0 = (group % tiles) / tiles_n * TILE_M, col0 = (group % tiles) % tiles_n * TILE_N;
  const uint tx = lid % TX, ty = lid / TX;
  const uint a0 = p.a_off + batch * p.a_sb, b0 = p.b_off + batch * p.b_sb;

  /* Each item owns 4 adjacent columns, one float4 per row: explicit vectors
   * are what CPU OpenCL devices (PoCL) turn into SIMD. */
  float4 acc[UMW_GEMM_RM];
  for (uint i = 0; i < UMW_GEMM_RM; ++i) acc[i] = (float4)(0.0f);

  for (uint k0 = 0; k0 < p.k; k0 += BK) {
    for (uint e = lid; e < BK * TILE_M; e += UMW_WG) {
      const uint kk = e / TILE_M, r = row0 + e % TILE_M;
      as[e] = (r < p.m && k0 + kk < p.k) ? a[a0 + r * p.a_sm + (k0 + kk) * p.a_sk] : 0.0f;
    }
    for (uint e = lid; e < BK * TILE_N; e += UMW_WG) {
      const uint kk = e / TILE_N, col = col0 + e % TILE_N;
      bs[e] = (col < p.n && k0 + kk < p.k) ? b[b0 + (k0 + kk) * p.b_sk + col * p.b_sn] : 0.0f;
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    for (uint kk = 0; kk < BK; ++kk) {
      const float4 br = vload4(0, bs + kk * TILE_N + tx * UMW_GEMM_RN);
      for (uint i = 0; i < UMW_GEMM_RM; ++i) acc[i] += as[kk * TILE_M + ty + i * UMW_GEMM_TY] * br;
    }
    barrier(CLK_LOCAL_MEM_FENCE);
  }

  const uint o0 = p.out_off + batch * p.m * p.n;
  for (uint i = 0; i < UMW_GEMM_RM; ++i) {
    const uint r = row0 + ty + i * UMW_GEMM_TY;
    if (r >= p.m) break;
    const float v4[4] = {acc[i].s0, acc[i].s1, acc[i].s2, acc[i].s3};
    for (uint j = 0; j < UMW_GEMM_RN; ++j) {
      const uint col = col0 + tx * UMW_GEMM_RN + j;
      if (col >= p.n) break;
      float v = p.alpha * v4[j];
      if (p.has_c) v += p.beta * c[p.c_off + batch * p.c_sb + r * p.c_sm + col * p.c_sn];
      out[o0 + r * p.n + col] = umw_activate(p.act, v, p.slope);
    }
  }
}

/* Thin products (few rows or columns), where a tile would be mostly padding:
 * one item per output element, its K products summed in k order (in 16
 * interleaved partial sums when both k-strides are 1). */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void gemm_small(__global const float* a, __global const float* b, __global const float* c, __global float* out,
                GemmParams p) {
  const uint o = p.base + (uint)get_global_id(0);
  if (o >= p.items) return;
  const uint col = o % p.n, r = (o / p.n) % p.m, batch = o / p.n / p.m;
  const uint a0 = p.a_off + batch * p.a_sb + r * p.a_sm, b0 = p.b_off + batch * p.b_sb + col * p.b_sn;
  float acc = 0.0f;
  uint k = 0;
  if (p.a_sk == 1u && p.b_sk == 1u) { /* a row and b column contiguous (dense layers): 16 partial sums */
    float16 acc16 = (float16)(0.0f);
    for (; k + 16u <= p.k; k += 16u) acc16 += vload16(0, a + a0 + k) * vload16(0, b + b0 + k);
    const float8 h8 = acc16.lo + acc16.hi;
    const float4 h4 = h8.lo + h8.hi;
    acc = (h4.s0 + h4.s1) + (h4.s2 + h4.s3);
  }
  for (; k < p.k; ++k) acc += a[a0 + k * p.a_sk] * b[b0 + k * p.b_sk];
  float v = p.alpha * acc;
  if (p.has_c) v += p.beta * c[p.c_off + batch * p.c_sb + r * p.c_sm + col * p.c_sn];
  out[p.out_off + o] = umw_activate(p.act, v, p.slope);
}
