// CPU implementations of conv3d_direct and conv3d_tiled. conv3d_direct: Each output element sums its terms in
// the devices' order (c, kd, kh, kw); a whole output row (all ow) advances
// together, so the innermost loop runs over contiguous outputs and vectorises
// for unit stride. This is the correct baseline, not the fast path.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "conv3d_tiled.hpp"
#include "gemm.hpp"
#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_conv3d.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

// Smallest ow >= 0 with ow * s + offset >= 0, and one past the largest with
// ow * s + offset < limit (offset may be negative).
void valid_range(int offset, int s, int limit, int count, int& lo, int& hi) {
  lo = offset >= 0 ? 0 : (-offset + s - 1) / s;
  hi = limit - 1 - offset < 0 ? 0 : std::min(count, (limit - 1 - offset) / s + 1);
  lo = std::min(lo, hi);
}

__attribute__((target_clones("avx512f", "avx2", "default")))
void accumulate_row(float* __restrict acc, const float* __restrict in, float wv, int lo, int hi, int stride, int first) {
  for (int ow = lo; ow < hi; ++ow) acc[ow] += in[ow * stride + first] * wv;
}
}  // namespace

void conv3d_direct(const CpuCall& c) {
  const auto& p = params<abi::Conv3dParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  const float* w = buffer<const float>(c, 1) + p.w_off;
  const float* bias = buffer<const float>(c, 2) + p.b_off;
  float* out = buffer<float>(c, 3) + p.out_off;
  const int sd = int(abi::umw_geo_stride(p.geo_d)), sh = int(abi::umw_geo_stride(p.geo_h)), sw = int(abi::umw_geo_stride(p.geo_w));
  const int pd = int(abi::umw_geo_pad(p.geo_d)), ph = int(abi::umw_geo_pad(p.geo_h)), pw = int(abi::umw_geo_pad(p.geo_w));
  const int dd = int(abi::umw_geo_dilation(p.geo_d)), dh = int(abi::umw_geo_dilation(p.geo_h)), dw = int(abi::umw_geo_dilation(p.geo_w));
  const std::uint32_t ow_n = p.out_w;
  const std::uint64_t in_plane = std::uint64_t(p.in_d) * p.in_h * p.in_w;
  const std::uint64_t w_block = std::uint64_t(p.k_d) * p.k_h * p.k_w;
  // Rows of ow_n outputs; a dispatch range always covers whole rows except
  // possibly at its ends, which are handled by clipping [begin, end).
  const std::uint32_t first_row = c.begin / ow_n, last_row = (c.end + ow_n - 1) / ow_n;
  const std::uint32_t grain = std::max<std::uint32_t>(1, 256 / std::max<std::uint32_t>(1, p.channels));
  parallel_range(first_row, last_row, grain, [&](std::uint32_t r0, std::uint32_t r1) {
    std::vector<float> acc(ow_n);
    for (std::uint32_t row = r0; row < r1; ++row) {
      std::uint32_t r = row;
      const int oh = int(r % p.out_h); r /= p.out_h;
      const int od = int(r % p.out_d); r /= p.out_d;
      const std::uint32_t k = r % p.out_channels;
      const std::uint32_t n = r / p.out_channels;
      const std::uint32_t cg = p.channels / p.groups, c0 = k / (p.out_channels / p.groups) * cg;
      std::fill(acc.begin(), acc.end(), 0.f);
      for (std::uint32_t ch = 0; ch < cg; ++ch) {
        const float* in_c = in + (std::uint64_t(n) * p.channels + c0 + ch) * in_plane;
        const float* w_c = w + (std::uint64_t(k) * cg + ch) * w_block;
        for (int kd = 0; kd < int(p.k_d); ++kd) {
          const int id = od * sd - pd + kd * dd;
          if (id < 0 || id >= int(p.in_d)) continue;
          for (int kh = 0; kh < int(p.k_h); ++kh) {
            const int ih = oh * sh - ph + kh * dh;
            if (ih < 0 || ih >= int(p.in_h)) continue;
            const float* in_row = in_c + (std::uint64_t(id) * p.in_h + std::uint64_t(ih)) * p.in_w;
            const float* w_row = w_c + (std::uint64_t(kd) * p.k_h + std::uint64_t(kh)) * p.k_w;
            for (int kw = 0; kw < int(p.k_w); ++kw) {
              const int first = kw * dw - pw;  // iw = ow * sw + first
              int lo, hi;
              valid_range(first, sw, int(p.in_w), int(ow_n), lo, hi);
              accumulate_row(acc.data(), in_row, w_row[kw], lo, hi, sw, first);
            }
          }
        }
      }
      const std::uint32_t o0 = row * ow_n;
      const std::uint32_t b = std::max(c.begin, o0), e = std::min(c.end, o0 + ow_n);
      for (std::uint32_t o = b; o < e; ++o) {
        float v = acc[o - o0];
        if (p.flags & 1u) v += bias[k];
        out[o] = abi::umw_activate((p.flags >> 8) & 255u, v, p.slope);
      }
    }
  });
}

}  // namespace umwelt::detail::cpu

// ---- conv3d_tiled: register-tiled direct convolution (conv3d_tiled.hpp) ----
namespace umwelt::detail::cpu {
namespace {

// The widest micro-kernel set this CPU runs; UMWELT_CPU_ISA=avx2|generic asks
// for a narrower one (tests use it to cover every set on one machine).
const tiled::Isa& tiled_isa() {
  static const tiled::Isa isa = [] {
    const char* env = std::getenv("UMWELT_CPU_ISA");
    const std::string want = env ? env : "";
#if defined(__x86_64__) || defined(__i386__)
    if ((want.empty() || want == "avx512") && __builtin_cpu_supports("avx512f")) return tiled::isa_avx512();
    if ((want.empty() || want == "avx512" || want == "avx2") && __builtin_cpu_supports("avx2") &&
        __builtin_cpu_supports("fma"))
      return tiled::isa_avx2();
#endif
    return tiled::isa_generic();
  }();
  return isa;
}

}  // namespace

namespace {

// An uninitialised float buffer whose data starts on a 64-byte boundary, so
// the micro-kernels' vector loads and stores never straddle two cache lines.
// (Its users write every element they read: zero-filling it first was a pass
// over, and page faults on, the packed weights of every call.)
struct AlignedFloats {
  explicit AlignedFloats(std::size_t n) : storage(new float[n + 16]) {
    const auto misaligned = reinterpret_cast<std::uintptr_t>(storage.get()) / sizeof(float) % 16;
    data = storage.get() + (16 - misaligned) % 16;
  }
  std::unique_ptr<float[]> storage;
  float* data;
};

// One output row of one channel from the tile buffer, whose channels are
// `block` apart: out[q] = act(t[q * block] + add). The activation is chosen
// outside the loop and written without branches: outputs are negative about
// half the time, so `v < 0 ? slope * v : v` as a branch mispredicted on every
// other element (it took 45% of LZ1 at batch 100).
// In the anonymous namespace: an exported target_clones function gets an ifunc
// that the dynamic loader resolves before a sanitizer runtime is up (the
// clang fuzz build crashed at load).
__attribute__((target_clones("avx512f", "avx2", "default")))
void store_row(const float* __restrict t, std::int64_t block, std::int64_t count, float* __restrict out, float add,
               std::uint32_t act, float slope) {
  if (act == UMW_ACT_RELU) {
    for (std::int64_t q = 0; q < count; ++q) out[q] = std::max(t[q * block] + add, 0.f);
  } else if (act == UMW_ACT_LEAKY_RELU) {
    // max(v, 0) + slope * min(v, 0): the same value for every v, NaN and -0 included.
    for (std::int64_t q = 0; q < count; ++q) {
      const float v = t[q * block] + add;
      out[q] = std::max(v, 0.f) + slope * std::min(v, 0.f);
    }
  } else {
    for (std::int64_t q = 0; q < count; ++q) out[q] = t[q * block] + add;
  }
}

// Layers whose weights dwarf their outputs (cnns-fcn's convfc6: 75 M weights on a 9 x 9 map,
// and the deep 3x3 layers of the FCNs on their smallest maps): repacking the weights for the
// tile kernel on every call costs more than the product. They run as one GEMM per image and
// group on the weights in place, [K/g, taps] x im2col [taps, positions] -> the output planes.
constexpr std::int64_t kGemmMaxPositions = 256, kGemmMinWeights = std::int64_t{1} << 20;

void conv3d_weights_gemm(const abi::Conv3dParams& p, const float* in, const float* w, const float* bias, float* out,
                         std::int64_t N) {
  const std::int64_t K = p.out_channels, C = p.channels, G = p.groups, Cg = C / G, Kg = K / G;
  const std::int64_t kD = p.k_d, kH = p.k_h, kW = p.k_w, taps = Cg * kD * kH * kW;
  const std::int64_t OD = p.out_d, OH = p.out_h, OW = p.out_w, P = OD * OH * OW;
  const std::int64_t D = p.in_d, H = p.in_h, W = p.in_w;
  const std::int64_t sd = abi::umw_geo_stride(p.geo_d), sh = abi::umw_geo_stride(p.geo_h),
                     sw = abi::umw_geo_stride(p.geo_w);
  const std::int64_t pd = abi::umw_geo_pad(p.geo_d), ph = abi::umw_geo_pad(p.geo_h), pw = abi::umw_geo_pad(p.geo_w);
  const std::int64_t dd = abi::umw_geo_dilation(p.geo_d), dh = abi::umw_geo_dilation(p.geo_h),
                     dw = abi::umw_geo_dilation(p.geo_w);
  const std::uint32_t act = (p.flags >> 8) & 255u;
  std::vector<float> cols(std::size_t(taps * P));
  for (std::int64_t n = 0; n < N; ++n)
    for (std::int64_t g = 0; g < G; ++g) {
      // im2col: row (c, kd, kh, kw) in the weights' order, column the output position; 0 outside.
      const float* x = in + (n * C + g * Cg) * D * H * W;
      parallel_range(0, std::uint32_t(taps), 64, [&](std::uint32_t t0, std::uint32_t t1) {
        for (std::int64_t t = t0; t < t1; ++t) {
          const std::int64_t kw = t % kW, kh = t / kW % kH, kd = t / (kW * kH) % kD, c = t / (kW * kH * kD);
          float* row = cols.data() + t * P;
          for (std::int64_t od = 0; od < OD; ++od)
            for (std::int64_t oh = 0; oh < OH; ++oh)
              for (std::int64_t ow = 0; ow < OW; ++ow) {
                const std::int64_t id = od * sd - pd + kd * dd, ih = oh * sh - ph + kh * dh, iw = ow * sw - pw + kw * dw;
                const bool inside = id >= 0 && id < D && ih >= 0 && ih < H && iw >= 0 && iw < W;
                *row++ = inside ? x[((c * D + id) * H + ih) * W + iw] : 0.f;
              }
        }
      });
      const GemmEpilogue e = GemmEpilogue::row_bias((p.flags & 1u) ? bias + g * Kg : nullptr, act, p.slope);
      sgemm(std::size_t(Kg), std::size_t(P), std::size_t(taps), w + g * Kg * taps, std::ptrdiff_t(taps), 1,
            cols.data(), std::ptrdiff_t(P), 1, out + (n * K + g * Kg) * P, std::size_t(P), e);
    }
}
}  // namespace

const char* conv3d_tiled_isa() { return tiled_isa().name; }

void conv3d_tiled(const CpuCall& call) {
  const auto& p = params<abi::Conv3dParams>(call);
  const tiled::Isa& isa = tiled_isa();
  const float* in = buffer<const float>(call, 0) + p.in_off;
  const float* w = buffer<const float>(call, 1) + p.w_off;
  const float* bias = buffer<const float>(call, 2) + p.b_off;
  float* out = buffer<float>(call, 3) + p.out_off;
  const bool has_bias = p.flags & 1u;
  const std::uint32_t act = (p.flags >> 8) & 255u;

  const std::int64_t K = p.out_channels, OD = p.out_d, OH = p.out_h, OW = p.out_w;
  const std::int64_t C = p.channels, G = p.groups, Cg = C / G, Kg = K / G;
  // Items count the devices' work split (ops.cpp); the CPU always gets the whole range.
  const std::int64_t device_blocks = (Kg + UMW_CONV3D_TILE_K - 1) / UMW_CONV3D_TILE_K;
  const std::int64_t device_chunks = (OW + UMW_CONV3D_TILE_W - 1) / UMW_CONV3D_TILE_W;
  const std::int64_t N = p.items / (G * device_blocks * OD * OH * device_chunks);
  if (call.begin != 0 || call.end != p.items) throw std::logic_error("conv3d_tiled: the CPU runs whole launches");
  if (OD * OH * OW <= kGemmMaxPositions && K * Cg * p.k_d * p.k_h * p.k_w >= kGemmMinWeights)
    return conv3d_weights_gemm(p, in, w, bias, out, N);
  const std::int64_t kD = p.k_d, kH = p.k_h, kW = p.k_w, kvol = kD * kH * kW;
  const std::int64_t sd = abi::umw_geo_stride(p.geo_d), sh = abi::umw_geo_stride(p.geo_h),
                     sw = abi::umw_geo_stride(p.geo_w);
  const std::int64_t pd = abi::umw_geo_pad(p.geo_d), ph = abi::umw_geo_pad(p.geo_h), pw = abi::umw_geo_pad(p.geo_w);
  const std::int64_t dd = abi::umw_geo_dilation(p.geo_d), dh = abi::umw_geo_dilation(p.geo_h),
                     dw = abi::umw_geo_dilation(p.geo_w);

  // Padding becomes a zero border of a copy, so the micro-kernels never test
  // bounds. The border after the input is what the last output's taps reach
  // (padding_end only shows in the output size).
  const std::int64_t reach_d = (OD - 1) * sd + (kD - 1) * dd + 1, reach_h = (OH - 1) * sh + (kH - 1) * dh + 1,
                     reach_w = (OW - 1) * sw + (kW - 1) * dw + 1;
  std::int64_t Dp = p.in_d, Hp = p.in_h, Wp = p.in_w;
  std::vector<float> padded;
  if (pd || ph || pw || reach_d > pd + p.in_d || reach_h > ph + p.in_h || reach_w > pw + p.in_w) {
    Dp = std::max<std::int64_t>(p.in_d + pd, reach_d);
    Hp = std::max<std::int64_t>(p.in_h + ph, reach_h);
    Wp = std::max<std::int64_t>(p.in_w + pw, reach_w);
    padded.assign(std::size_t(N * C * Dp * Hp * Wp), 0.f);
    parallel_range(0, std::uint32_t(N * C * p.in_d), 16, [&](std::uint32_t b, std::uint32_t e) {
      for (std::uint32_t r = b; r < e; ++r) {
        const std::int64_t plane = r / p.in_d, d = r % p.in_d;
        for (std::int64_t h = 0; h < p.in_h; ++h)
          std::copy_n(in + ((plane * p.in_d + d) * p.in_h + h) * p.in_w, p.in_w,
                      padded.data() + ((plane * Dp + d + pd) * Hp + h + ph) * Wp + pw);
      }
    });
    in = padded.data();
  }

  // Output channels in blocks of kv vectors; weights repacked to
  // [group][block][c][kd][kh][kw][kv * lanes], zeros past the last channel.
  const int kv = int(std::min<std::int64_t>(isa.max_kv, (Kg + isa.lanes - 1) / isa.lanes));
  const std::int64_t block = std::int64_t(kv) * isa.lanes, blocks = (Kg + block - 1) / block;
  const std::int64_t taps = Cg * kvol;
  // In parallel over (group, block, 16 taps): big layers (cnns-fcn's convfc6 has 75 M weights)
  // spent most of their time here on one thread.
  AlignedFloats packed(std::size_t(G * blocks * taps * block));
  constexpr std::int64_t kTapRun = 16;  // one cache line of each weight row per step
  const std::int64_t runs = (taps + kTapRun - 1) / kTapRun;
  parallel_range(0, std::uint32_t(G * blocks * runs), 64, [&](std::uint32_t r0, std::uint32_t r1) {
    for (std::uint32_t r = r0; r < r1; ++r) {
      const std::int64_t gb = r / runs, t0 = r % runs * kTapRun, t1 = std::min(taps, t0 + kTapRun);
      const std::int64_t g = gb / blocks, b = gb % blocks;
      float* dst = packed.data + gb * taps * block;
      for (std::int64_t j = 0; j < block; ++j) {
        if (b * block + j < Kg) {
          const float* src = w + (g * Kg + b * block + j) * taps;
          for (std::int64_t t = t0; t < t1; ++t) dst[t * block + j] = src[t];
        } else {
          for (std::int64_t t = t0; t < t1; ++t) dst[t * block + j] = 0.f;  // past the last channel
        }
      }
    }
  });

  // The taps in chunks of whole (c, kd) planes whose packed weights fit in L1
  // (~32 KiB) while a group of output rows reuses them; tiles of later chunks
  // add to the group's buffer. Small layers are one chunk, one row per group.
  constexpr std::int64_t kChunkBytes = 32 << 10;
  const std::int64_t planes = Cg * kD, plane_bytes = kH * kW * block * std::int64_t(sizeof(float));
  const std::int64_t chunk_planes = std::clamp<std::int64_t>(kChunkBytes / plane_bytes, 1, planes);
  // Up to 8 rows per group, evened out (9 rows: 5 + 4, not 8 + 1).
  const std::int64_t most_rows = chunk_planes < planes ? 8 : 1;
  const std::int64_t group_rows = (OH + (OH + most_rows - 1) / most_rows - 1) / ((OH + most_rows - 1) / most_rows);
  const std::int64_t row_groups = (OH + group_rows - 1) / group_rows;

  // Each output row of OW positions is cut into spans of at most max_positions
  // whose lengths differ by at most one (26 -> 6+5+5+5+5, not 6+6+6+6+2), so
  // every tile keeps nearly as many accumulators busy as the widest.
  const std::int64_t pmax = isa.max_positions(kv);
  const std::int64_t spans = (OW + pmax - 1) / pmax;
  const std::int64_t short_span = OW / spans, long_spans = OW % spans;
  const std::int64_t groups = N * G * blocks * OD * row_groups;
  parallel_range(0, std::uint32_t(groups), 1, [&](std::uint32_t r0, std::uint32_t r1) {
    AlignedFloats tmp(std::size_t(group_rows * OW * block));  // [row][ow][channel]
    for (std::uint32_t group = r0; group < r1; ++group) {
      std::int64_t r = group;
      const std::int64_t oh0 = r % row_groups * group_rows; r /= row_groups;
      const std::int64_t od = r % OD; r /= OD;
      const std::int64_t b = r % blocks; r /= blocks;
      const std::int64_t g = r % G;
      const std::int64_t n = r / G;
      const std::int64_t nrows = std::min(group_rows, OH - oh0);
      const float* wb = packed.data + (g * blocks + b) * taps * block;
      const float* xplane = in + ((n * C + g * Cg) * Dp + od * sd) * Hp * Wp;
      for (std::int64_t q0 = 0; q0 < planes; q0 += chunk_planes) {
        const tiled::Geometry geo{q0, std::min(planes, q0 + chunk_planes), kD, kH, kW, Dp * Hp * Wp, dd * Hp * Wp,
                                  dh * Wp, dw, sw};
        for (std::int64_t ri = 0; ri < nrows; ++ri) {
          const float* xrow = xplane + (oh0 + ri) * sh * Wp;
          for (std::int64_t s = 0; s < spans; ++s) {
            const std::int64_t ow0 = s * short_span + std::min(s, long_spans);
            const std::int64_t count = short_span + (s < long_spans ? 1 : 0);
            isa.tile(kv, int(count), int(sw))(geo, xrow + ow0 * sw, wb, tmp.data + (ri * OW + ow0) * block, q0 > 0);
          }
        }
      }
      const std::int64_t channels = std::min(block, Kg - b * block);
      for (std::int64_t ri = 0; ri < nrows; ++ri)
        for (std::int64_t j = 0; j < channels; ++j) {
          const std::int64_t k = g * Kg + b * block + j;
          const float add = has_bias ? bias[k] : 0.f;
          store_row(tmp.data + ri * OW * block + j, block, OW, out + (((n * K + k) * OD + od) * OH + oh0 + ri) * OW, add,
                    act, p.slope);
        }
    }
  });
}

}  // namespace umwelt::detail::cpu
