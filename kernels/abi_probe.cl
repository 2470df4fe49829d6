/* abi_probe family: one kernel per parameter struct, abi_probe_<Struct>,
 * that writes every field, in declaration order, to out[0..] as the kernel
 * received it (the layout check of tests/conformance/abi_probe_test.cpp). */
#include "umwelt_families.h"

#define UMW_PROBE_U(n) out[k++] = p.n;
#define UMW_PROBE_I(n) out[k++] = as_uint(p.n);
#define UMW_PROBE_F(n) out[k++] = as_uint(p.n);
#define UMW_CL_PROBE(T)                                                           \
  __kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1))) void abi_probe_##T( \
      __global uint* out, T p) {                                                  \
    if (get_global_id(0) != 0) return;                                            \
    uint k = 0u;                                                                  \
    UMW_FIELDS_##T(UMW_PROBE_U, UMW_PROBE_I, UMW_PROBE_F)                         \
  }
UMW_ALL_PARAMS(UMW_CL_PROBE)
