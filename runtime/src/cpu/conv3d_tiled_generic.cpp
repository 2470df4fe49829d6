// conv3d_tiled micro-kernels for generic (4 floats per vector, 16 vector registers).
#include <utility>  // std::integer_sequence: a type, no code

#define UMW_LANES 4
#define UMW_VECTOR_REGISTERS 16
#define UMW_ISA_FN isa_generic
#define UMW_ISA_NAME "generic"
#include "conv3d_tiled.inc"
