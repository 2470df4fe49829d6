#pragma once
// NumPy .npy files (format versions 1-3): little-endian, C-order arrays of
// f32, i32, u32, i64, f64 or bool. Written by hand because the format is a
// dozen lines of header and no Debian C++ library reads it; every size is
// checked against the header before data is touched.
#include <cstddef>
#include <cstdint>
#include <memory>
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

// What a .npy header says: enough to size and check the data before reading it.
struct NpyHeader {
  NpyType type = NpyType::f32;
  Shape shape;
  std::size_t data_offset = 0;  // where the data starts
  std::size_t data_bytes = 0;   // numel * item size
};

// The values as f32, with the stored type and shape.
struct NpyF32 {
  NpyType type = NpyType::f32;
  Shape shape;
  std::vector<float> values;
};

// `what` names the source in errors.
UMWELT_API NpyArray parse_npy(const void* data, std::size_t size, const std::string& what);
// The file readers read the header first and check it against the file's size
// before any data; only regular files are read (a device or FIFO is refused).
UMWELT_API NpyHeader read_npy_header(const std::string& path);
UMWELT_API NpyArray read_npy(const std::string& path);
// Reads straight into the f32 result (one copy of the data in memory; other
// types are converted through a small chunk).
UMWELT_API NpyF32 read_npy_f32(const std::string& path);
// The values as f32 (integers and f64 rounded to nearest float; bool as 0/1).
UMWELT_API std::vector<float> to_f32(const NpyArray& a);
// Writes an f32 array (format version 1).
UMWELT_API void write_npy(const std::string& path, const Shape& shape, const std::vector<float>& values);

// The same, streamed: the shape is known up front, the values come in pieces
// (a dataset larger than memory), and the file appears only when finish() has
// checked that exactly shape's element count was appended (all or nothing, like
// every writer: destruction without finish() leaves no file).
class UMWELT_API NpyWriter {
 public:
  NpyWriter(const std::string& path, const Shape& shape);
  ~NpyWriter();
  NpyWriter(const NpyWriter&) = delete;
  NpyWriter& operator=(const NpyWriter&) = delete;
  void append(const float* values, std::size_t count);
  void append(const std::vector<float>& values) { append(values.data(), values.size()); }
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace umwelt::io
