// conv3d_tiled micro-kernels for avx512 (16 floats per vector, 32 vector registers).
#include <utility>  // std::integer_sequence: a type, no code

#define UMW_LANES 16
#define UMW_VECTOR_REGISTERS 32
#define UMW_ISA_FN isa_avx512
#define UMW_ISA_NAME "avx512"
#include "conv3d_tiled.inc"
