// CPU implementation of the lrn family: the devices' arithmetic (umwelt_lrn.h)
// and order (channels of the window ascending), one element at a time.
#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_lrn.h"

namespace umwelt::detail::cpu {

void lrn(const CpuCall& c) {
  namespace abi = umwelt::abi;
  const auto& p = params<abi::LrnParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  float* out = buffer<float>(c, 1) + p.out_off;
  parallel_range(c.begin, c.end, kGrainElements / 4, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e; ++i) {
      const std::uint32_t ch = (i / p.inner) % p.channels;
      const float* row = in + (i - ch * p.inner);
      const std::uint32_t last = abi::umw_lrn_last(ch, p.after, p.channels);
      float sum = 0.f;
      for (std::uint32_t k = abi::umw_lrn_first(ch, p.before); k <= last; ++k) {
        const float v = row[std::size_t(k) * p.inner];
        sum += v * v;
      }
      out[i] = abi::umw_lrn_value(in[i], sum, p.alpha_over_size, p.bias, p.beta);
    }
  });
}

}  // namespace umwelt::detail::cpu
