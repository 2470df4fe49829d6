/* occupancy_input family: the network input of a grid (the arithmetic,
 * umw_occupancy, is in umwelt_abi.h). It uses ElementwiseParams: op = model,
 * out = the input (f32), a = grid, b = passes (the grid again when there are none). */
#ifndef UMWELT_OCCUPANCY_INPUT_H
#define UMWELT_OCCUPANCY_INPUT_H
#include "umwelt_elementwise.h"
#endif
