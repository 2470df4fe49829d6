#pragma once
// The kernel parameter ABI as the C++ runtime and as each device sees it: the
// layout check of docs/KERNELS.md ("Parameter structs"). Every parameter struct
// is one field list in kernels/shared/ that C++, OpenCL C and GLSL all expand;
// the abi_probe kernel family writes each field back as the device read it.
#include <cstdint>
#include <string>
#include <vector>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"

namespace umwelt {

enum class AbiKind { u32, i32, f32 };

struct AbiField {
  std::string name;
  std::uint32_t offset = 0;  // bytes, in the C++ struct
  AbiKind kind = AbiKind::u32;
};

struct AbiLayout {
  std::string name;  // e.g. "RayParams"
  std::uint32_t size = 0;
  std::vector<AbiField> fields;  // in declaration order
};

namespace ops {

// Every kernel parameter struct with the C++ offset of each field.
UMWELT_API std::vector<AbiLayout> abi_layouts();

// Dispatches the probe of struct `params` with `words` (the struct's bytes,
// size / 4 words) as its parameters; returns each field's bits as the device
// read it, in declaration order. Throws Error(invalid_argument) for an unknown
// struct or a wrong word count.
UMWELT_API std::vector<std::uint32_t> abi_probe(Context& ctx, const std::string& params, const std::vector<std::uint32_t>& words);

}  // namespace ops
}  // namespace umwelt
