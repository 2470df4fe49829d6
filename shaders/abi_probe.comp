#version 450
// abi_probe family: the entry abi_probe_<Struct> writes every field of its
// push-constant block, in declaration order, to out[0..] as the shader read it
// (the layout check of tests/conformance/abi_probe_test.cpp).
#extension GL_GOOGLE_include_directive : require
// The family headers declare 64-bit helpers; none is called here, so the
// SPIR-V needs no Int64 capability.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "common.glsl"
#include "abi_probe_params.glsl"  // the push-constant block and UMW_ENTRY_PARAMS (generated)

#define UMW_PROBE_U(n) o.v[k++] = p.n;
#define UMW_PROBE_I(n) o.v[k++] = uint(p.n);
#define UMW_PROBE_F(n) o.v[k++] = floatBitsToUint(p.n);

void main() {
  if (gl_GlobalInvocationID.x != 0u) return;
  Uints o = Uints(p.out_addr);
  uint k = 0u;
  UMW_EXPAND_FIELDS(UMW_ENTRY_PARAMS, UMW_PROBE_U, UMW_PROBE_I, UMW_PROBE_F)
}
