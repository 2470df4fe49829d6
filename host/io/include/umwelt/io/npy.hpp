#pragma once
// NumPy .npy files (format versions 1-3): little-endian, C-order arrays of
// f32, i32, u32, i64, f64 or bool. Written by hand because the format is a
// dozen lines of header and no Debian C++ library reads it; every size is
// checked against the header before data is touched.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::io {

enum class NpyType { f32, i32, u32, i64, f64, boolean };
UMWELT_API std::string to_string(NpyType t);

struct NpyArray {
  NpyType type = NpyType::f32;
  Shape shape;
  std::vector<unsigned char> bytes;  // numel * item size, as stored
};

// `what` names the source in errors.
UMWELT_API NpyArray parse_npy(const void* data, std::size_t size, const std::string& what);
UMWELT_API NpyArray read_npy(const std::string& path);
// The values as f32 (integers and f64 rounded to nearest float; bool as 0/1).
UMWELT_API std::vector<float> to_f32(const NpyArray& a);
// Writes an f32 array (format version 1).
UMWELT_API void write_npy(const std::string& path, const Shape& shape, const std::vector<float>& values);

}  // namespace umwelt::io
