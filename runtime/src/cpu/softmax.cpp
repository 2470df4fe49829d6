// CPU implementation of the softmax family. `softmax` (short lines) handles
// the lines of one outer index together, so the passes over a line run across
// the contiguous inner dimension; each line still folds in index order, as on
// the devices. `softmax_wide` reproduces the devices' lane-and-tree order.
#include <algorithm>
#include <vector>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_softmax.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

// Lines [i0, i1) of one outer index: x and y point at its first line.
void softmax_columns(const float* x, float* y, std::uint32_t len, std::uint32_t inner, std::uint32_t n,
                     std::uint32_t log_out, float* m, float* s) {
  std::fill(m, m + n, -INFINITY);
  std::fill(s, s + n, 0.f);
  for (std::uint32_t j = 0; j < len; ++j)
    for (std::uint32_t i = 0; i < n; ++i) m[i] = abi::umw_max_nan(m[i], x[std::size_t(j) * inner + i]);
  for (std::uint32_t j = 0; j < len; ++j)
    for (std::uint32_t i = 0; i < n; ++i) s[i] += std::exp(x[std::size_t(j) * inner + i] - m[i]);
  for (std::uint32_t j = 0; j < len; ++j)
    for (std::uint32_t i = 0; i < n; ++i)
      y[std::size_t(j) * inner + i] = abi::umw_softmax_value(x[std::size_t(j) * inner + i], m[i], s[i], log_out);
}
}  // namespace

void softmax(const CpuCall& c) {
  const auto& p = params<abi::SoftmaxParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  float* out = buffer<float>(c, 1) + p.out_off;
  const std::uint32_t grain = std::max<std::uint32_t>(1, kGrainElements / std::max<std::uint32_t>(1, p.len));
  parallel_range(c.begin, c.end, grain, [&](std::uint32_t b, std::uint32_t e) {
    std::vector<float> m(std::min(e - b, p.inner)), s(m.size());
    for (std::uint32_t line = b; line < e;) {
      // The run of lines that shares line's outer index.
      const std::uint32_t o = line / p.inner, i0 = line % p.inner;
      const std::uint32_t n = std::min(e - line, p.inner - i0);
      const std::size_t first = std::size_t(o) * p.len * p.inner + i0;
      softmax_columns(in + first, out + first, p.len, p.inner, n, p.log_out, m.data(), s.data());
      line += n;
    }
  });
}

void softmax_wide(const CpuCall& c) {
  const auto& p = params<abi::SoftmaxParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  float* out = buffer<float>(c, 1) + p.out_off;
  const std::uint32_t wg = c.work_group_size;
  const std::uint32_t g0 = c.begin / wg, g1 = (c.end + wg - 1) / wg;
  parallel_range(g0, g1, 1, [&](std::uint32_t b, std::uint32_t e) {
    std::vector<float> lanes(wg);
    for (std::uint32_t line = b; line < e; ++line) {
      const std::size_t first = std::size_t(line / p.inner) * p.len * p.inner + line % p.inner;
      const float* x = in + first;
      float* y = out + first;
      const std::size_t step = p.inner;
      std::fill(lanes.begin(), lanes.end(), -INFINITY);
      for (std::uint32_t j = 0; j < p.len; ++j) lanes[j % wg] = abi::umw_max_nan(lanes[j % wg], x[j * step]);
      for (std::uint32_t s = wg / 2; s > 0; s >>= 1)
        for (std::uint32_t l = 0; l < s; ++l) lanes[l] = abi::umw_max_nan(lanes[l], lanes[l + s]);
      const float m = lanes[0];
      std::fill(lanes.begin(), lanes.end(), 0.f);
      for (std::uint32_t j = 0; j < p.len; ++j) lanes[j % wg] += std::exp(x[j * step] - m);
      for (std::uint32_t s = wg / 2; s > 0; s >>= 1)
        for (std::uint32_t l = 0; l < s; ++l) lanes[l] = lanes[l] + lanes[l + s];
      const float sum = lanes[0];
      for (std::uint32_t j = 0; j < p.len; ++j) y[j * step] = abi::umw_softmax_value(x[j * step], m, sum, p.log_out);
    }
  });
}

}  // namespace umwelt::detail::cpu
