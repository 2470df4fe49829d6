#pragma once
// Naive reference implementations: the oracle of the conformance tests and
// nothing else. Written from the contract in docs/KERNELS.md, independently of
// the runtime (no shared headers), in the plainest form: n-d index loops and
// double accumulation.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace umwelt::naive {

using Dims = std::vector<std::size_t>;

inline std::size_t count(const Dims& d) {
  std::size_t n = 1;
  for (auto x : d) n *= x;
  return n;
}

// Row-major multi-index of flat index i.
inline Dims unravel(std::size_t i, const Dims& shape) {
  Dims c(shape.size());
  for (std::size_t k = shape.size(); k-- > 0;) {
    c[k] = i % shape[k];
    i /= shape[k];
  }
  return c;
}

// The elements of a strided view (shape, strides, offset) of `data`, row-major.
template <class T>
std::vector<T> gather(const std::vector<T>& data, const Dims& shape, const Dims& strides, std::size_t offset) {
  std::vector<T> out(count(shape));
  for (std::size_t i = 0; i < out.size(); ++i) {
    Dims c = unravel(i, shape);
    std::size_t at = offset;
    for (std::size_t k = 0; k < c.size(); ++k) at += c[k] * strides[k];
    out[i] = data[at];
  }
  return out;
}

// Element of `x` (shape xs) that output coordinate `c` (shape os) reads under NumPy broadcasting.
inline std::size_t broadcast_source(const Dims& c, const Dims& os, const Dims& xs) {
  std::size_t at = 0;
  const std::size_t lead = os.size() - xs.size();
  for (std::size_t k = 0; k < xs.size(); ++k) at = at * xs[k] + (xs[k] == 1 ? 0 : c[lead + k]);
  return at;
}

inline float max_nan(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::numeric_limits<float>::quiet_NaN();
  return a > b ? a : b;
}
inline float min_nan(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::numeric_limits<float>::quiet_NaN();
  return a < b ? a : b;
}

enum class Binary { add, sub, mul, div, max, min, prelu };
inline float binary(Binary op, float a, float b) {
  switch (op) {
    case Binary::add: return a + b;
    case Binary::sub: return a - b;
    case Binary::mul: return a * b;
    case Binary::div: return a / b;
    case Binary::max: return max_nan(a, b);
    case Binary::min: return min_nan(a, b);
    case Binary::prelu: return std::isnan(a) || a >= 0 ? a : a * b;
  }
  return 0;
}

inline std::vector<float> broadcast_binary(Binary op, const std::vector<float>& a, const Dims& as,
                                           const std::vector<float>& b, const Dims& bs, const Dims& os) {
  std::vector<float> out(count(os));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Dims c = unravel(i, os);
    out[i] = binary(op, a[broadcast_source(c, os, as)], b[broadcast_source(c, os, bs)]);
  }
  return out;
}

enum class Unary {
  identity, scale_shift, clamp, relu, abs, neg, square, leaky_relu, rsqrt, sigmoid, tanh, hard_sigmoid, hard_swish
};
// clamp to [0, 1], NaN kept.
inline double clamp01(double x) { return std::isnan(x) ? x : std::min(1.0, std::max(0.0, x)); }
// Exact value in double (scale_shift is the only op that rounds more than once in f32).
inline double unary(Unary op, float x, float alpha, float beta) {
  switch (op) {
    case Unary::identity: return x;
    case Unary::scale_shift: return double(alpha) * double(x) + double(beta);
    case Unary::clamp: return std::isnan(x) ? x : (x < alpha ? alpha : (x > beta ? beta : x));
    case Unary::relu: return std::isnan(x) ? x : (x < 0 ? 0.0 : x);
    case Unary::abs: return std::fabs(x);
    case Unary::neg: return -double(x);
    case Unary::square: return float(x * x);
    case Unary::leaky_relu: return std::isnan(x) || x >= 0 ? x : float(alpha * x);
    case Unary::rsqrt: return 1.0 / std::sqrt(double(x));
    case Unary::sigmoid: return 1.0 / (1.0 + std::exp(-double(x)));
    case Unary::tanh: return std::tanh(double(x));
    case Unary::hard_sigmoid: return clamp01(double(alpha) * x + beta);
    case Unary::hard_swish: return double(x) * clamp01(double(x) / 6 + 0.5);
  }
  return 0;
}

struct SumRef {
  double sum = 0;      // exact-ish (double) sum
  double abs_sum = 0;  // sum of |x|, for the error bound
};
inline SumRef sum(const std::vector<float>& x, std::size_t first = 0, std::size_t n = std::size_t(-1),
                  std::size_t stride = 1) {
  if (n == std::size_t(-1)) n = x.size();
  SumRef r;
  for (std::size_t k = 0; k < n; ++k) {
    r.sum += x[first + k * stride];
    r.abs_sum += std::fabs(x[first + k * stride]);
  }
  return r;
}

// Max with NaN propagation; -inf for none.
inline float max(const std::vector<float>& x, std::size_t first = 0, std::size_t n = std::size_t(-1),
                 std::size_t stride = 1) {
  if (n == std::size_t(-1)) n = x.size();
  float m = -std::numeric_limits<float>::infinity();
  for (std::size_t k = 0; k < n; ++k) {
    const float v = x[first + k * stride];
    if (std::isnan(v)) return v;
    if (v > m) m = v;
  }
  return m;
}

// Position of the first NaN, else of the first maximum; 0 for all -inf; UINT32_MAX for none.
inline std::uint32_t argmax(const std::vector<float>& x, std::size_t first = 0, std::size_t n = std::size_t(-1),
                            std::size_t stride = 1) {
  if (n == std::size_t(-1)) n = x.size();
  if (n == 0) return 0xffffffffu;
  std::size_t best = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const float v = x[first + k * stride];
    if (std::isnan(v)) return static_cast<std::uint32_t>(k);
    if (v > x[first + best * stride]) best = k;
  }
  return static_cast<std::uint32_t>(best);
}

// grid[idx[i]] += value (or 1); out-of-range indices counted in `dropped`.
inline void scatter_add(const std::vector<std::uint32_t>& idx, const std::vector<std::uint32_t>* values,
                        std::vector<std::uint32_t>& grid, std::uint32_t& dropped) {
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] >= grid.size()) {
      ++dropped;
      continue;
    }
    grid[idx[i]] += values ? (*values)[i] : 1u;
  }
}

struct Conv3dRef {
  std::vector<double> out;      // exact-ish result (double accumulation)
  std::vector<double> abs_sum;  // sum |w x| (+ |bias|) per output, for the error bound
};

// Direct 3-D convolution, NCDHW, zero padding (`pad` before, `pad_end` after
// each axis), `groups` channel groups (weight [K, C / groups, ...]), PyTorch's
// output size rule; act: 0 none, 1 relu, 2 leaky relu with `slope`.
inline Conv3dRef conv3d(const std::vector<float>& x, const Dims& xs, const std::vector<float>& w, const Dims& ws,
                        const std::vector<float>* bias, const Dims& stride, const Dims& pad, const Dims& pad_end,
                        const Dims& dil, std::size_t groups, int act, float slope) {
  const std::size_t N = xs[0], C = ws[1], K = ws[0], Kg = K / groups;  // C: channels per group
  Dims os = {N, K, 0, 0, 0};
  for (int a = 0; a < 3; ++a)
    os[2 + a] = (xs[2 + a] + pad[a] + pad_end[a] - dil[a] * (ws[2 + a] - 1) - 1) / stride[a] + 1;
  Conv3dRef r;
  r.out.resize(count(os));
  r.abs_sum.resize(count(os));
  for (std::size_t i = 0; i < r.out.size(); ++i) {
    const Dims c = unravel(i, os);  // n, k, od, oh, ow
    double s = 0, a = 0;
    for (std::size_t ch = 0; ch < C; ++ch)
      for (std::size_t kd = 0; kd < ws[2]; ++kd)
        for (std::size_t kh = 0; kh < ws[3]; ++kh)
          for (std::size_t kw = 0; kw < ws[4]; ++kw) {
            const long id = long(c[2] * stride[0] + kd * dil[0]) - long(pad[0]);
            const long ih = long(c[3] * stride[1] + kh * dil[1]) - long(pad[1]);
            const long iw = long(c[4] * stride[2] + kw * dil[2]) - long(pad[2]);
            if (id < 0 || ih < 0 || iw < 0 || id >= long(xs[2]) || ih >= long(xs[3]) || iw >= long(xs[4])) continue;
            const std::size_t xc = c[1] / Kg * C + ch;  // input channel in k's group
            const double xv = x[(((c[0] * xs[1] + xc) * xs[2] + id) * xs[3] + ih) * xs[4] + iw];
            const double wv = w[(((c[1] * C + ch) * ws[2] + kd) * ws[3] + kh) * ws[4] + kw];
            s += xv * wv;
            a += std::fabs(xv * wv);
          }
    if (bias) {
      s += (*bias)[c[1]];
      a += std::fabs((*bias)[c[1]]);
    }
    if (act == 1 && s < 0) s = 0;
    if (act == 2 && s < 0) s *= slope;
    r.out[i] = s;
    r.abs_sum[i] = a;
  }
  return r;
}

inline Conv3dRef conv3d(const std::vector<float>& x, const Dims& xs, const std::vector<float>& w, const Dims& ws,
                        const std::vector<float>* bias, const Dims& stride, const Dims& pad, const Dims& dil, int act,
                        float slope) {
  return conv3d(x, xs, w, ws, bias, stride, pad, pad, dil, 1, act, slope);
}

// Transposed convolution from its definition, in scatter form: every input
// element x[n, c, i] adds x * w[c, k', kd, kh, kw] to the full output at
// i * stride + tap * dilation (per axis), whose first `pad` and last `pad_end`
// positions are cut off and which `out_pad` zeros extend at the end. Weight
// [C, K / groups, kD, kH, kW]; input channel c feeds output channels
// (c / (C / groups)) * (K / groups) + k'. act as in conv3d.
inline Conv3dRef conv_transpose(const std::vector<float>& x, const Dims& xs, const std::vector<float>& w,
                                const Dims& ws, const std::vector<float>* bias, const Dims& stride, const Dims& pad,
                                const Dims& pad_end, const Dims& out_pad, const Dims& dil, std::size_t groups, int act,
                                float slope) {
  const std::size_t N = xs[0], C = xs[1], Kg = ws[1], K = Kg * groups, Cg = C / groups;
  Dims os = {N, K, 0, 0, 0};
  for (int a = 0; a < 3; ++a)
    os[2 + a] = (xs[2 + a] - 1) * stride[a] + dil[a] * (ws[2 + a] - 1) + out_pad[a] + 1 - pad[a] - pad_end[a];
  Conv3dRef r;
  r.out.assign(count(os), 0.0);
  r.abs_sum.assign(count(os), 0.0);
  for (std::size_t i = 0; i < count(xs); ++i) {
    const Dims c = unravel(i, xs);  // n, c, id, ih, iw
    for (std::size_t kl = 0; kl < Kg; ++kl)
      for (std::size_t kd = 0; kd < ws[2]; ++kd)
        for (std::size_t kh = 0; kh < ws[3]; ++kh)
          for (std::size_t kw = 0; kw < ws[4]; ++kw) {
            const long od = long(c[2] * stride[0] + kd * dil[0]) - long(pad[0]);
            const long oh = long(c[3] * stride[1] + kh * dil[1]) - long(pad[1]);
            const long ow = long(c[4] * stride[2] + kw * dil[2]) - long(pad[2]);
            if (od < 0 || oh < 0 || ow < 0 || od >= long(os[2]) || oh >= long(os[3]) || ow >= long(os[4])) continue;
            const std::size_t k = c[1] / Cg * Kg + kl;
            const std::size_t at = (((c[0] * K + k) * os[2] + std::size_t(od)) * os[3] + std::size_t(oh)) * os[4] +
                                   std::size_t(ow);
            const double v = double(x[i]) * double(w[(((c[1] * Kg + kl) * ws[2] + kd) * ws[3] + kh) * ws[4] + kw]);
            r.out[at] += v;
            r.abs_sum[at] += std::fabs(v);
          }
  }
  for (std::size_t i = 0; i < r.out.size(); ++i) {
    const std::size_t k = unravel(i, os)[1];
    if (bias) {
      r.out[i] += (*bias)[k];
      r.abs_sum[i] += std::fabs((*bias)[k]);
    }
    if (act == 1 && r.out[i] < 0) r.out[i] = 0;
    if (act == 2 && r.out[i] < 0) r.out[i] *= slope;
  }
  return r;
}

// Pooling geometry of one axis, PyTorch/ONNX: n = floor or ceil of
// (in + pad + pad_end - dil (k - 1) - 1) / stride, + 1; in ceil mode the last
// window must start before in + pad.
inline std::size_t pool_out(std::size_t in, std::size_t k, std::size_t stride, std::size_t pad, std::size_t pad_end,
                            std::size_t dil, bool ceil_mode) {
  const long room = long(in + pad + pad_end) - long(dil * (k - 1) + 1);
  long n = (ceil_mode ? (room + long(stride) - 1) / long(stride) : room / long(stride)) + 1;
  if (ceil_mode && (n - 1) * long(stride) >= long(in + pad)) --n;
  return std::size_t(n);
}

struct PoolRef {
  Dims shape;
  std::vector<double> out;
  std::vector<double> abs_sum;       // sum |x| over the window's in-bounds taps
  std::vector<std::size_t> terms;    // in-bounds taps (the terms summed)
  std::vector<std::size_t> divisor;  // what avg divides by
};

// Max (avg = false) or mean pooling of NCDHW x. Every tap of every window is
// visited; a tap outside the input is padding: never the max, counted in the
// divisor only with include_pad and only if inside [-pad, in + pad_end).
// A window with no input tap gives -inf (max) or 0 (mean).
inline PoolRef pool3d(const std::vector<float>& x, const Dims& xs, const Dims& k, const Dims& stride, const Dims& pad,
                      const Dims& pad_end, const Dims& dil, bool ceil_mode, bool avg, bool include_pad) {
  PoolRef r;
  r.shape = {xs[0], xs[1], 0, 0, 0};
  for (int a = 0; a < 3; ++a) r.shape[2 + a] = pool_out(xs[2 + a], k[a], stride[a], pad[a], pad_end[a], dil[a], ceil_mode);
  const std::size_t n = count(r.shape);
  r.out.resize(n);
  r.abs_sum.resize(n);
  r.terms.resize(n);
  r.divisor.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Dims c = unravel(i, r.shape);
    double m = -std::numeric_limits<double>::infinity(), s = 0, as = 0;
    bool nan = false;
    std::size_t terms = 0, padded = 0;
    for (std::size_t a = 0; a < k[0]; ++a)
      for (std::size_t b = 0; b < k[1]; ++b)
        for (std::size_t e = 0; e < k[2]; ++e) {
          const long pos[3] = {long(c[2] * stride[0] + a * dil[0]) - long(pad[0]),
                               long(c[3] * stride[1] + b * dil[1]) - long(pad[1]),
                               long(c[4] * stride[2] + e * dil[2]) - long(pad[2])};
          bool inside = true, in_padded = true;
          for (int q = 0; q < 3; ++q) {
            inside = inside && pos[q] >= 0 && pos[q] < long(xs[2 + q]);
            in_padded = in_padded && pos[q] >= -long(pad[q]) && pos[q] < long(xs[2 + q] + pad_end[q]);
          }
          if (in_padded) ++padded;
          if (!inside) continue;
          const float v = x[(((c[0] * xs[1] + c[1]) * xs[2] + std::size_t(pos[0])) * xs[3] + std::size_t(pos[1])) * xs[4] +
                            std::size_t(pos[2])];
          ++terms;
          if (std::isnan(v)) nan = true;
          if (v > m) m = v;
          s += v;
          as += std::fabs(v);
        }
    const std::size_t div = include_pad ? padded : terms;
    if (avg)
      r.out[i] = div == 0 ? 0.0 : s / double(div);
    else
      r.out[i] = nan ? std::numeric_limits<double>::quiet_NaN() : m;
    r.abs_sum[i] = as;
    r.terms[i] = terms;
    r.divisor[i] = div;
  }
  return r;
}

struct PoolIndicesRef {
  Dims shape;
  std::vector<float> out;
  std::vector<std::uint32_t> idx;
};

// Max pooling that names the maximum: taps in order (kd, kh, kw); a tap
// replaces the running maximum when it is larger or NaN (so the first maximum
// wins and the last NaN wins, PyTorch's CPU rule); the running index starts at
// the window's first in-bounds tap, or 0xffffffff when it has none. Indices are
// flat over the whole input: row-major, or per (n, c) plane d fastest
// (column_major, ONNX storage_order 1).
inline PoolIndicesRef maxpool_indices(const std::vector<float>& x, const Dims& xs, const Dims& k, const Dims& stride,
                                      const Dims& pad, const Dims& pad_end, const Dims& dil, bool ceil_mode,
                                      bool column_major = false) {
  PoolIndicesRef r;
  r.shape = {xs[0], xs[1], 0, 0, 0};
  for (int a = 0; a < 3; ++a) r.shape[2 + a] = pool_out(xs[2 + a], k[a], stride[a], pad[a], pad_end[a], dil[a], ceil_mode);
  const std::size_t n = count(r.shape), plane_size = xs[2] * xs[3] * xs[4];
  r.out.resize(n);
  r.idx.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Dims c = unravel(i, r.shape);
    const std::size_t plane = (c[0] * xs[1] + c[1]) * plane_size;
    float m = -std::numeric_limits<float>::infinity();
    std::uint32_t best = 0xffffffffu;
    bool any = false;
    for (std::size_t a = 0; a < k[0]; ++a)
      for (std::size_t b = 0; b < k[1]; ++b)
        for (std::size_t e = 0; e < k[2]; ++e) {
          const long pos[3] = {long(c[2] * stride[0] + a * dil[0]) - long(pad[0]),
                               long(c[3] * stride[1] + b * dil[1]) - long(pad[1]),
                               long(c[4] * stride[2] + e * dil[2]) - long(pad[2])};
          bool inside = true;
          for (int q = 0; q < 3; ++q) inside = inside && pos[q] >= 0 && pos[q] < long(xs[2 + q]);
          if (!inside) continue;
          const std::size_t d = std::size_t(pos[0]), h = std::size_t(pos[1]), w = std::size_t(pos[2]);
          const std::size_t row_major = plane + (d * xs[3] + h) * xs[4] + w;
          const std::size_t at = column_major ? plane + (w * xs[3] + h) * xs[2] + d : row_major;
          const float v = x[row_major];
          if (!any) best = std::uint32_t(at);  // the first tap names an all -inf window
          any = true;
          if (v > m || std::isnan(v)) {
            m = v;
            best = std::uint32_t(at);
          }
        }
    r.out[i] = m;
    r.idx[i] = best;
  }
  return r;
}

// Max unpooling as the sequential loop: zeros, then out[idx[j]] = x[j] for j in
// order (the last write wins), indices >= out_count skipped.
inline std::vector<float> max_unpool(const std::vector<float>& x, const std::vector<std::uint32_t>& idx,
                                     std::size_t out_count) {
  std::vector<float> out(out_count, 0.f);
  for (std::size_t j = 0; j < x.size(); ++j)
    if (idx[j] < out_count) out[idx[j]] = x[j];
  return out;
}

// The same with indices that count in `grid` (same rank as `out`), placed at
// out's origin: an index past the grid or whose position lies outside out is skipped.
inline std::vector<float> max_unpool(const std::vector<float>& x, const std::vector<std::uint32_t>& idx,
                                     const Dims& grid, const Dims& out_shape) {
  std::vector<float> out(count(out_shape), 0.f);
  for (std::size_t j = 0; j < x.size(); ++j) {
    if (idx[j] >= count(grid)) continue;
    const Dims c = unravel(idx[j], grid);
    std::size_t at = 0;
    bool inside = true;
    for (std::size_t k = 0; k < c.size(); ++k) {
      inside = inside && c[k] < out_shape[k];
      at = at * out_shape[k] + c[k];
    }
    if (inside) out[at] = x[j];
  }
  return out;
}

// A strided matrix operand of a (batched) product: element (b, i, j) is
// data[off + b * s[0] + i * s[1] + j * s[2]]; a stride 0 repeats (broadcasts).
struct MatView {
  const std::vector<float>* data;
  std::size_t off;
  std::size_t s[3];
  double at(std::size_t b, std::size_t i, std::size_t j) const { return (*data)[off + b * s[0] + i * s[1] + j * s[2]]; }
};

struct GemmRef {
  std::vector<double> out;      // [batch, M, N], double accumulation
  std::vector<double> abs_sum;  // |alpha| sum |a b| + |beta c| per output, for the error bound
};

// out[b,i,j] = act(alpha * sum_k a(b,i,k) b(b,k,j) + beta * c(b,i,j)); c may be null.
// act: 0 none, 1 relu, 2 leaky relu with `slope`.
inline GemmRef gemm(std::size_t batch, std::size_t M, std::size_t N, std::size_t K, const MatView& a, const MatView& b,
                    const MatView* c, double alpha, double beta, int act, double slope) {
  GemmRef r;
  r.out.resize(batch * M * N);
  r.abs_sum.resize(batch * M * N);
  for (std::size_t q = 0; q < batch; ++q)
    for (std::size_t i = 0; i < M; ++i)
      for (std::size_t j = 0; j < N; ++j) {
        double s = 0, abs = 0;
        for (std::size_t k = 0; k < K; ++k) {
          const double t = a.at(q, i, k) * b.at(q, k, j);
          s += t;
          abs += std::fabs(t);
        }
        s *= alpha;
        abs *= std::fabs(alpha);
        if (c) {
          s += beta * c->at(q, i, j);
          abs += std::fabs(beta * c->at(q, i, j));
        }
        if (act == 1 && s < 0) s = 0;
        if (act == 2 && s < 0) s *= slope;
        r.out[(q * M + i) * N + j] = s;
        r.abs_sum[(q * M + i) * N + j] = abs;
      }
  return r;
}

struct SoftmaxRef {
  std::vector<double> out;
  std::vector<double> t;        // x - max of the line, per element
  std::vector<double> log_sum;  // log(sum exp(x - max)) of each element's line
};

// Softmax (or log-softmax) of each line along the middle axis of a contiguous
// [outer, len, inner] tensor, in double. A NaN in a line makes the whole line
// NaN (as does a +inf, whose x - max is inf - inf).
inline SoftmaxRef softmax(const std::vector<float>& x, std::size_t outer, std::size_t len, std::size_t inner,
                          bool log_out) {
  SoftmaxRef r;
  r.out.resize(x.size());
  r.t.resize(x.size());
  r.log_sum.resize(x.size());
  for (std::size_t o = 0; o < outer; ++o)
    for (std::size_t i = 0; i < inner; ++i) {
      auto at = [&](std::size_t j) { return (o * len + j) * inner + i; };
      double m = -std::numeric_limits<double>::infinity();
      bool nan = false;
      for (std::size_t j = 0; j < len; ++j) {
        nan = nan || std::isnan(x[at(j)]);
        m = std::max(m, double(x[at(j)]));
      }
      double s = 0;
      for (std::size_t j = 0; j < len; ++j) s += std::exp(double(x[at(j)]) - m);
      for (std::size_t j = 0; j < len; ++j) {
        const double t = double(x[at(j)]) - m;
        double v = log_out ? t - std::log(s) : std::exp(t) / s;
        if (nan || std::isnan(t)) v = std::numeric_limits<double>::quiet_NaN();
        r.out[at(j)] = v;
        r.t[at(j)] = t;
        r.log_sum[at(j)] = std::log(s);
      }
    }
  return r;
}

// ---- resize: ONNX Resize (opsets 11-17), written from the operator's definition
// and its reference (onnx/backend/test/case/node/resize.py), in double. Per axis:
// the resized length is scale * in (a real number, as in the reference); output
// index x samples coordinate c of the input; a neighbour outside the input is
// the edge element.
enum class ResizeCoord { half_pixel, pytorch_half_pixel, align_corners, asymmetric, tf_half_pixel_for_nn };
enum class ResizeNearest { round_prefer_floor, round_prefer_ceil, floor, ceil };

inline double resize_coord(std::size_t x, std::size_t in, double scale, ResizeCoord mode) {
  const double resized = scale * double(in);
  switch (mode) {
    case ResizeCoord::align_corners: return resized == 1 ? 0.0 : double(x) * double(in - 1) / (resized - 1);
    case ResizeCoord::asymmetric: return double(x) / scale;
    case ResizeCoord::tf_half_pixel_for_nn: return (double(x) + 0.5) / scale;
    case ResizeCoord::pytorch_half_pixel: return resized == 1 ? -0.5 : (double(x) + 0.5) / scale - 0.5;
    case ResizeCoord::half_pixel: break;
  }
  return (double(x) + 0.5) / scale - 0.5;
}

// The coordinate as docs/KERNELS.md says the kernel computes it: in f32, with the
// scale and resized length - 1 rounded to f32 first.
inline float resize_coord_f32(std::size_t x, std::size_t in, double scale, ResizeCoord mode) {
  const float s = float(scale), span = float(scale * double(in) - 1), fx = float(x);
  switch (mode) {
    case ResizeCoord::align_corners: return span == 0 ? 0.f : fx * float(in - 1) / span;
    case ResizeCoord::asymmetric: return fx / s;
    case ResizeCoord::tf_half_pixel_for_nn: return (fx + 0.5f) / s;
    case ResizeCoord::pytorch_half_pixel: return span == 0 ? -0.5f : (fx + 0.5f) / s - 0.5f;
    case ResizeCoord::half_pixel: break;
  }
  return (fx + 0.5f) / s - 0.5f;
}

inline std::size_t resize_clamp(double i, std::size_t len) {
  return i < 0 ? 0 : i >= double(len) ? len - 1 : static_cast<std::size_t>(i);
}

// The nearest neighbour of coordinate c: an integer c is itself; otherwise floor or
// ceil as the rounding says (round_prefer_floor: ceil only past 0.5).
inline std::size_t resize_nearest(double c, std::size_t len, ResizeNearest mode) {
  const double f = std::floor(c), r = c - f;
  bool up = false;
  if (r > 0) {
    if (mode == ResizeNearest::round_prefer_floor) up = r > 0.5;
    if (mode == ResizeNearest::round_prefer_ceil) up = r >= 0.5;
    if (mode == ResizeNearest::ceil) up = true;
  }
  return resize_clamp(f + (up ? 1 : 0), len);
}

struct ResizeRef {
  Dims shape;
  std::vector<double> out;                  // at the exact coordinates
  std::vector<double> bound;                // linear: what f32 coordinates and sums may add
  std::vector<std::vector<float>> choices;  // nearest: every value an output may take
};

// NCDHW x of shape xs resized to os; scales[a] is ONNX's scale of spatial axis a.
// The kernel computes coordinates in f32, so a coordinate within
// delta = 8 eps (|c| + 1) of a rounding boundary may go either way (nearest: both
// neighbours are allowed) or move by delta (linear: bound += delta * the slope).
inline ResizeRef resize(const std::vector<float>& x, const Dims& xs, const Dims& os, const double scales[3], bool linear,
                        ResizeCoord coord, ResizeNearest nearest) {
  const double eps = std::ldexp(1.0, -24);
  ResizeRef r;
  r.shape = os;
  const std::size_t n = count(os);
  r.out.assign(n, 0.0);
  r.bound.assign(n, 0.0);
  r.choices.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Dims o = unravel(i, os);
    double c[3], delta[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = resize_coord(o[2 + a], xs[2 + a], scales[a], coord);
      // Where the contract's f32 formula (docs/KERNELS.md) is exact, so is the
      // kernel: ties (r = 0.5 or 0) must then follow the rounding mode.
      delta[a] = double(resize_coord_f32(o[2 + a], xs[2 + a], scales[a], coord)) == c[a]
                     ? 0.0
                     : 8 * eps * (std::abs(c[a]) + 1);
    }
    auto at = [&](std::size_t d, std::size_t h, std::size_t w) {
      return x[(((o[0] * xs[1] + o[1]) * xs[2] + d) * xs[3] + h) * xs[4] + w];
    };
    if (!linear) {
      std::vector<std::size_t> idx[3];
      for (int a = 0; a < 3; ++a)
        for (double cc : {c[a] - delta[a], c[a], c[a] + delta[a]}) {
          const std::size_t k = resize_nearest(cc, xs[2 + a], nearest);
          if (std::find(idx[a].begin(), idx[a].end(), k) == idx[a].end()) idx[a].push_back(k);
        }
      r.out[i] = at(resize_nearest(c[0], xs[2], nearest), resize_nearest(c[1], xs[3], nearest),
                    resize_nearest(c[2], xs[4], nearest));
      for (std::size_t d : idx[0])
        for (std::size_t h : idx[1])
          for (std::size_t w : idx[2]) r.choices[i].push_back(at(d, h, w));
      continue;
    }
    // Linear: per axis floor(c) and floor(c) + 1 with weights 1 - t and t, the
    // inner axis folded first, as in the reference's recursion.
    double f[3], t[3];
    for (int a = 0; a < 3; ++a) {
      f[a] = std::floor(c[a]);
      t[a] = c[a] - f[a];
    }
    double v = 0, mag = 0;
    for (int dd = 0; dd < 2; ++dd) {
      double vh = 0;
      for (int hh = 0; hh < 2; ++hh) {
        double vw = 0;
        for (int ww = 0; ww < 2; ++ww)
          vw += (ww ? t[2] : 1 - t[2]) *
                at(resize_clamp(f[0] + dd, xs[2]), resize_clamp(f[1] + hh, xs[3]), resize_clamp(f[2] + ww, xs[4]));
        vh += (hh ? t[1] : 1 - t[1]) * vw;
      }
      v += (dd ? t[0] : 1 - t[0]) * vh;
    }
    // The largest neighbour within one element of the taps bounds the slope.
    for (int dd = -1; dd < 3; ++dd)
      for (int hh = -1; hh < 3; ++hh)
        for (int ww = -1; ww < 3; ++ww)
          mag = std::max(mag, std::abs(double(at(resize_clamp(f[0] + dd, xs[2]), resize_clamp(f[1] + hh, xs[3]),
                                                 resize_clamp(f[2] + ww, xs[4])))));
    r.out[i] = v;
    r.bound[i] = mag * (2 * (delta[0] + delta[1] + delta[2]) + 16 * eps);
  }
  return r;
}

// Local response normalisation across the channels of a contiguous
// [N, C, inner] tensor, in double: out = x / (bias + alpha / size * S)^beta with
// S the sum of x^2 over channels [c - before, c - before + size - 1] inside [0, C).
// Also returns, per element, the window's term count and the base of the power.
struct LrnRef {
  std::vector<double> out, base;
  std::vector<std::size_t> terms;
};
inline LrnRef lrn(const std::vector<float>& x, std::size_t n, std::size_t c, std::size_t inner, std::size_t size,
                  std::size_t before, double alpha, double beta, double bias) {
  LrnRef r;
  r.out.resize(x.size());
  r.base.resize(x.size());
  r.terms.resize(x.size());
  for (std::size_t b = 0; b < n; ++b)
    for (std::size_t ch = 0; ch < c; ++ch)
      for (std::size_t s = 0; s < inner; ++s) {
        double sum = 0;
        std::size_t terms = 0;
        for (std::size_t j = 0; j < size; ++j) {
          const long k = long(ch) - long(before) + long(j);
          if (k < 0 || k >= long(c)) continue;
          const double v = x[(b * c + std::size_t(k)) * inner + s];
          sum += v * v;
          ++terms;
        }
        const std::size_t i = (b * c + ch) * inner + s;
        r.base[i] = bias + alpha / double(size) * sum;
        r.out[i] = x[i] / std::pow(r.base[i], beta);
        r.terms[i] = terms;
      }
  return r;
}

// Network input of one voxel, in double (thesis 4.3.1-4.3.2, as ops.hpp states it):
// log-odds clamped to [-4, 4]; density (mu - 0.5) * 2 with mu = (1 + h) / (2 + h + p);
// hit (min(h, 1) - 0.5) * 2.
inline double occupancy_logodds(float l) { return std::isnan(l) ? l : std::min(4.0, std::max(-4.0, double(l))); }
inline double occupancy_density(std::uint32_t h, std::uint32_t p) {
  const double mu = (1.0 + h) / (2.0 + h + p);
  return (mu - 0.5) * 2;
}
inline double occupancy_hit(std::uint32_t h) { return (std::min<double>(h, 1) - 0.5) * 2; }

}  // namespace umwelt::naive
