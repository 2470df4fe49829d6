// The micro-kernels of conv3d_tiled, written once with GCC vector extensions
// and compiled per instruction set: conv3d_tiled_<isa>.cpp defines UMW_LANES,
// UMW_VECTOR_REGISTERS and UMW_ISA_FN, and CMake gives it that ISA's -m flags.
// No standard-library or TBB code here (see conv3d_tiled.hpp).
//
// A tile is KV vectors of L output channels times P neighbouring outputs along
// w: the P * KV accumulators stay in registers while the kernel walks the
// C * kD * kH * kW taps, loading KV weight vectors and broadcasting P inputs
// per tap, so each loaded value feeds several FMAs.
#include "conv3d_tiled.hpp"

namespace umwelt::detail::cpu::tiled {
namespace {

constexpr int L = UMW_LANES;
typedef float vf __attribute__((vector_size(L * sizeof(float))));

constexpr int kMaxKV = 4;
// Leave registers for the weights and the broadcast; at most 12 positions.
constexpr int positions_for(int kv) {
  const int fit = (UMW_VECTOR_REGISTERS - kv - 2) / kv;
  return fit < 12 ? fit : 12;
}

// SW: the w stride when it is 1 or 2 (the common cases: the P input offsets
// become constant displacements, leaving registers for the accumulators), 0
// when it is read from g.sw.
template <int KV, int P, int SW>
void tile(const Geometry& g, const float* in, const float* w, float* tmp, bool accumulate) {
  constexpr int block = KV * L;
  const std::int64_t sw = SW ? SW : g.sw;
  vf acc[P][KV];
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p)
#pragma GCC unroll 4
    for (int j = 0; j < KV; ++j) {
      acc[p][j] = vf{};
      if (accumulate) __builtin_memcpy(&acc[p][j], tmp + p * block + j * L, sizeof(vf));
    }
  for (std::int64_t plane = g.first_plane; plane < g.end_plane; ++plane) {
    const std::int64_t c = plane / g.kd, kd = plane - c * g.kd;
    for (std::int64_t kh = 0; kh < g.kh; ++kh) {
        const float* x = in + c * g.c_step + kd * g.d_step + kh * g.h_step;
        const float* wr = w + (plane * g.kh + kh) * g.kw * block;
        for (std::int64_t kw = 0; kw < g.kw; ++kw, x += g.dw, wr += block) {
          vf wv[KV];
#pragma GCC unroll 4
          for (int j = 0; j < KV; ++j) __builtin_memcpy(&wv[j], wr + j * L, sizeof(vf));
#pragma GCC unroll 16
          for (int p = 0; p < P; ++p) {
            // scalar * vector broadcasts the scalar (one vbroadcastss from memory);
            // `vf{} + scalar` would add 0.0 first, an extra dependent uop per input.
            const float xs = x[p * sw];
#pragma GCC unroll 4
            for (int j = 0; j < KV; ++j) acc[p][j] += xs * wv[j];
          }
        }
      }
  }
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p)
#pragma GCC unroll 4
    for (int j = 0; j < KV; ++j) __builtin_memcpy(tmp + p * block + j * L, &acc[p][j], sizeof(vf));
}

template <int KV, int SW, int... P>
struct Table {
  static constexpr TileFn fns[] = {&tile<KV, P, SW>...};
};

template <int KV, int SW, int... I>
constexpr const TileFn* table(std::integer_sequence<int, I...>) {
  return Table<KV, SW, (I + 1)...>::fns;
}

template <int KV>
TileFn tile_for_kv(int positions, int stride) {
  constexpr auto seq = std::make_integer_sequence<int, positions_for(KV)>{};
  if (stride == 1) return table<KV, 1>(seq)[positions - 1];
  if (stride == 2) return table<KV, 2>(seq)[positions - 1];
  return table<KV, 0>(seq)[positions - 1];
}

int max_positions(int kv) { return positions_for(kv); }

TileFn tile_for(int kv, int positions, int stride) {
  switch (kv) {
    case 1: return tile_for_kv<1>(positions, stride);
    case 2: return tile_for_kv<2>(positions, stride);
    case 3: return tile_for_kv<3>(positions, stride);
    default: return tile_for_kv<4>(positions, stride);
  }
}

}  // namespace

Isa UMW_ISA_FN() { return {UMW_ISA_NAME, L, kMaxKV, &max_positions, &tile_for}; }

}  // namespace umwelt::detail::cpu::tiled
