// Declarations every umwelt compute shader shares. Buffers are reached through
// buffer device addresses passed in push constants (as uvec2, so no shaderInt64
// is needed): no descriptor sets, and no maxStorageBufferRange limit on size.
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

#include "umwelt_abi.h"

// Work-group size: specialisation constant 0, chosen per device by the runtime.
layout(constant_id = 0) const uint WG = 64;
layout(local_size_x_id = 0) in;

layout(buffer_reference, std430, buffer_reference_align = 4) buffer Floats { float v[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) buffer Uints { uint v[]; };

// First item of this invocation, counting from the start of the whole launch.
uint umw_item(uint base) { return base + gl_GlobalInvocationID.x; }
