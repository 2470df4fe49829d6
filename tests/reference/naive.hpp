#pragma once
// Naive reference implementations: the oracle of the conformance tests and
// nothing else. Written from the contract in docs/KERNELS.md, independently of
// the runtime (no shared headers), in the plainest form: n-d index loops and
// double accumulation.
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

enum class Binary { add, sub, mul, div, max, min };
inline float binary(Binary op, float a, float b) {
  switch (op) {
    case Binary::add: return a + b;
    case Binary::sub: return a - b;
    case Binary::mul: return a * b;
    case Binary::div: return a / b;
    case Binary::max: return max_nan(a, b);
    case Binary::min: return min_nan(a, b);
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

enum class Unary { identity, scale_shift, clamp, relu, abs, neg, square };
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

}  // namespace umwelt::naive
