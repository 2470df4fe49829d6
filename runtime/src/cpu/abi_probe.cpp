// CPU implementation of the abi_probe family: every field of the parameter
// struct, in declaration order, to out[0..] (the same field lists as
// kernels/abi_probe.cl and shaders/abi_probe.comp).
#include <bit>

#include "parallel.hpp"
#include "umwelt_families.h"

namespace umwelt::detail::cpu {

#define UMW_PROBE_U(n) out[k++] = p.n;
#define UMW_PROBE_I(n) out[k++] = static_cast<std::uint32_t>(p.n);
#define UMW_PROBE_F(n) out[k++] = std::bit_cast<std::uint32_t>(p.n);
#define UMW_CPU_PROBE(T)                                         \
  void abi_probe_##T(const CpuCall& c);                          \
  void abi_probe_##T(const CpuCall& c) {                         \
    if (c.begin != 0) return;                                    \
    const auto& p = params<umwelt::abi::T>(c);                   \
    auto* out = buffer<std::uint32_t>(c, 0);                     \
    std::uint32_t k = 0;                                         \
    UMW_FIELDS_##T(UMW_PROBE_U, UMW_PROBE_I, UMW_PROBE_F)        \
  }
UMW_ALL_PARAMS(UMW_CPU_PROBE)

}  // namespace umwelt::detail::cpu
