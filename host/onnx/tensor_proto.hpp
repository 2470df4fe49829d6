#pragma once
// Internal to the ONNX importer: onnx.TensorProto decoding.
#include <onnx/onnx_pb.h>

#include <cstdint>
#include <string>
#include <vector>

#include "umwelt/onnx/import.hpp"

namespace umwelt::onnx {

// Kernels index with 32 bits; anything larger is refused at load.
constexpr std::uint64_t kMaxElements = 0xffffffffull;

struct DecodedTensor {
  int dtype = 0;  // onnx.TensorProto.DataType
  Shape shape;
  std::vector<float> f32;          // FLOAT
  std::vector<std::int64_t> i64;   // INT64, INT32, BOOL
};

std::string dtype_name(int onnx_dtype);
DecodedTensor decode(const ::onnx::TensorProto& t, const std::string& what);
std::string read_file(const std::string& path);

}  // namespace umwelt::onnx
