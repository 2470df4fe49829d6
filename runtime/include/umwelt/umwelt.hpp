#pragma once
// umwelt: portable compute kernels for semantic mapping (OpenCL, Vulkan, CPU): the
// runtime (umwelt::umwelt), network executor included. The components have their own
// headers: umwelt/onnx/import.hpp, umwelt/io/*.hpp, umwelt/maps/*.hpp, umwelt/voxnet/*.hpp,
// umwelt/sim/*.hpp.
#include "umwelt/buffer.hpp"
#include "umwelt/context.hpp"
#include "umwelt/conv_transpose.hpp"
#include "umwelt/device.hpp"
#include "umwelt/elevation.hpp"
#include "umwelt/error.hpp"
#include "umwelt/export.hpp"
#include "umwelt/grid.hpp"
#include "umwelt/grid_ops.hpp"
#include "umwelt/image.hpp"
#include "umwelt/label_projection.hpp"
#include "umwelt/lrn.hpp"
#include "umwelt/nn.hpp"
#include "umwelt/ops.hpp"
#include "umwelt/raycast.hpp"
#include "umwelt/resize.hpp"
#include "umwelt/tensor.hpp"
#include "umwelt/unpool.hpp"
#include "umwelt/version.hpp"
