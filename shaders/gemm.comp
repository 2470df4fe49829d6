#version 450
// gemm family: the tiled matrix product of kernels/gemm.cl (same tiles, same
// k order). TILE_N depends on the work-group size, specialisation constant 0,
// so the shared arrays are sized per device at pipeline creation.
// Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "gemm_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_gemm_tiled)

const uint TILE_M = UMW_GEMM_TILE_M;
const uint TILE_N = UMW_GEMM_TILE_N(WG);
const uint TX = WG / UMW_GEMM_TY;
const uint BK = UMW_GEMM_BK;
shared float as[BK * TILE_M];  // [k][row]
shared float bs[BK * TILE_N];  // [k][col]

void main() {
  const uint lid = gl_LocalInvocationID.x;
  // base is a multiple of WG, so this is the same for the whole group
  const uint group = umw_item(p.base) / WG;
  if (group * WG >= p.items) return;
  Floats a = Floats(p.a_addr);
  Floats b = Floats(p.b_addr);
  const uint tiles_n = (p.n + TILE_N - 1u) / TILE_N;
  const uint tiles = ((p.m + TILE_M - 1u) / TILE_M) * tiles_n;
  const uint batch = group / tiles;
  const uint row0 = (group % tiles) / tiles_n * TILE_M, col0 = (group % tiles) % tiles_n * TILE_N;
  const uint tx = lid % TX, ty = lid / TX;
  const uint a0 = p.a_off + batch * p.a_sb, b0 = p.b_off + batch * p.b_sb;

  // Each item owns 4 adjacent columns, one vec4 per row (as kernels/gemm.cl).
  vec4 acc[UMW_GEMM_RM];
  for (uint i = 0; i < UMW_GEMM_RM; ++i) acc[i] = vec4(0.0);

  for (uint k0 = 0; k0 < p.k; k0 += BK) {
    for (uint e = lid; e < BK * TILE_M; e += WG) {
      const uint kk = e / TILE_M, r = row0 + e % TILE_M;
      as[e] = (r < p.m && k0 + kk < p.k) ? a.v[a0 + r * p.a_sm + (k0 + kk) * p.a_sk] : 0.0;
    }
    for (uint e = lid; e < BK * TILE_N; e += WG) {
      const uint kk = e / TILE_N, col = col0 + e % TILE_N;
      bs[e] = (col < p.n && k0 + kk < p.k) ? b.v[b0 + (k0 + kk) * p.b_sk + col * p.b_sn] : 0.0;
    }
    barrier();
    for (uint kk = 0; kk < BK; ++kk) {
      const uint at = kk * TILE_N + tx * 4u;
      const vec4 br = vec4(bs[at], bs[at + 1u], bs[at + 2u], bs[at + 3u]);
      for (uint i = 0; i < UMW_GEMM_RM; ++i) acc[i] += as[kk * TILE_M + ty + i * UMW_GEMM_TY] * br;
    }
    barrier();
  }

  Floats c = Floats(p.c_addr);
  Floats o = Floats(p.out_addr);
  const uint o0 = p.out_off + batch * p.m * p.n;
  for (uint i = 0; i < UMW_GEMM_RM; ++i) {
    const uint r = row0 + ty + i * UMW_GEMM_TY;
    if (r >= p.m) break;
    for (uint j = 0; j < 4u; ++j) {
      const uint col = col0 + tx * 4u + j;
      if (col >= p.n) break;
      float v = p.alpha * acc[i][j];
      if (p.has_c != 0u) v += p.beta * c.v[p.c_off + batch * p.c_sb + r * p.c_sm + col * p.c_sn];
      o.v[o0 + r * p.n + col] = umw_activate(p.act, v, p.slope);
    }
  }
}
#endif

#if defined(UMW_ENTRY_gemm_small)
// Thin products: one item per output element, as gemm_small in kernels/gemm.cl.
void main() {
  const uint o = umw_item(p.base);
  if (o >= p.items) return;
  Floats a = Floats(p.a_addr);
  Floats b = Floats(p.b_addr);
  const uint col = o % p.n, r = (o / p.n) % p.m, batch = o / p.n / p.m;
  const uint a0 = p.a_off + batch * p.a_sb + r * p.a_sm, b0 = p.b_off + batch * p.b_sb + col * p.b_sn;
  float acc = 0.0;
  for (uint k = 0; k < p.k; ++k) acc += a.v[a0 + k * p.a_sk] * b.v[b0 + k * p.b_sk];
  float v = p.alpha * acc;
  if (p.has_c != 0u) v += p.beta * Floats(p.c_addr).v[p.c_off + batch * p.c_sb + r * p.c_sm + col * p.c_sn];
  Floats(p.out_addr).v[p.out_off + o] = umw_activate(p.act, v, p.slope);
}
#endif
