#pragma once
// The micro-kernels of the CPU conv3d_tiled entry, one set per instruction set.
// Each set lives in its own translation unit compiled with that ISA's -m flags
// (conv3d_tiled_<isa>.cpp); those units use no standard-library or TBB code, so
// no inline function compiled for AVX-512 can be merged into code that runs on
// a CPU without it. The driver (padding, weight packing, threads) is
// conv3d.cpp, compiled for the baseline.
#include <cstdint>

namespace umwelt::detail::cpu::tiled {

// The taps are walked as planes (c, kd), each kh x kw taps; a tile call sums
// planes [first_plane, end_plane), so callers can cut the taps into chunks
// whose weights stay in L1 while several tiles reuse them.
struct Geometry {
  std::int64_t first_plane, end_plane;  // planes c * kd_extent + kd to sum
  std::int64_t kd, kh, kw;              // kernel extent
  std::int64_t c_step, d_step, h_step;  // padded input strides of a channel, a depth tap and a kh tap
  std::int64_t dw, sw;                  // w dilation and w stride, in elements
};

// Sums the taps of `positions` outputs along w times kv * lanes output channels
// into tmp[p * kv * lanes + channel] — added to what tmp holds when `accumulate`
// (a later chunk of planes), else from zero. `in` points at the first tap
// (c = 0, kd = 0) of the first position, `w` at the packed weights
// [c][kd][kh][kw][kv * lanes] of the channel block.
using TileFn = void (*)(const Geometry&, const float* in, const float* w, float* tmp, bool accumulate);

struct Isa {
  const char* name;
  int lanes;                                  // floats per vector
  int max_kv;                                 // channel vectors per tile, 1..max_kv
  int (*max_positions)(int kv);               // positions per tile for kv vectors
  TileFn (*tile)(int kv, int positions, int stride);  // 1 <= positions <= max_positions(kv); stride along w
};

Isa isa_avx512();
Isa isa_avx2();
Isa isa_generic();

}  // namespace umwelt::detail::cpu::tiled
