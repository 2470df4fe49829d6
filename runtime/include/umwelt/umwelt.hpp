#pragma once
// umwelt: portable compute kernels for semantic mapping (OpenCL, Vulkan, CPU).
#include "umwelt/buffer.hpp"
#include "umwelt/context.hpp"
#include "umwelt/device.hpp"
#include "umwelt/elevation.hpp"
#include "umwelt/error.hpp"
#include "umwelt/grid.hpp"
#include "umwelt/grid_ops.hpp"
#include "umwelt/ops.hpp"
#include "umwelt/raycast.hpp"
#include "umwelt/tensor.hpp"
#include "umwelt/version.hpp"
