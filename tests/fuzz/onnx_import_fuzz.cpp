// Fuzzes the ONNX importer: whatever bytes a model file holds, parse_model()
// either builds a graph or throws umwelt::Error, and never reads out of bounds.
// The same bytes are also read as a TensorProto (the test-data format).
#include <cstdint>

#include "umwelt/error.hpp"
#include "umwelt/onnx/import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    umwelt::onnx::Model m = umwelt::onnx::parse_model(data, size, "fuzz.onnx");
    // A graph that imports is consistent: every output has a shape that fits 32-bit indexing.
    for (const auto& [v, name] : m.graph.outputs()) (void)umwelt::checked_numel(m.graph.shape(v));
  } catch (const umwelt::Error&) {
  }
  try {
    umwelt::onnx::parse_tensor(data, size, "fuzz.pb");
  } catch (const umwelt::Error&) {
  }
  return 0;
}
