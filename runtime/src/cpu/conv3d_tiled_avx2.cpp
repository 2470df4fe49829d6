// conv3d_tiled micro-kernels for avx2 (8 floats per vector, 16 vector registers).
#include <utility>  // std::integer_sequence: a type, no code

#define UMW_LANES 8
#define UMW_VECTOR_REGISTERS 16
#define UMW_ISA_FN isa_avx2
#define UMW_ISA_NAME "avx2"
#include "conv3d_tiled.inc"
