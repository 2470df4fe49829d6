#pragma once
// ONNX import: an ONNX model (read with Debian's libonnx protobuf classes) turned
// into an umwelt::nn::Graph. What is supported is one declared table (support.cpp,
// docs/ONNX.md); anything outside it is an Error(invalid_argument) naming the
// node, its op and the attribute or input at fault.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/nn.hpp"

namespace umwelt::onnx {

// One row of the support table.
struct OpSupport {
  std::string op;
  int first_opset = 6, last_opset = 17;
  std::vector<std::string> attributes;  // every attribute the importer understands
  std::string constraints;              // what it accepts beyond that, in words
};
UMWELT_API const std::vector<OpSupport>& support_table();
// Newest opset of the default domain a model may import (each row has its own range).
constexpr int kMaxOpset = 17;

struct ImportOptions {
  std::size_t batch = 1;  // used for a symbolic (named) first input dimension
  // Graph inputs fixed at import as 1-D INT64 constants (a shape input such as
  // MaxUnpool's output_shape, which the graph needs before it runs): they are not
  // inputs of the imported graph.
  std::map<std::string, std::vector<std::int64_t>> constant_inputs;
};

struct Model {
  nn::Graph graph;
  int opset = 0;
  std::vector<std::string> input_names, output_names;
  std::map<std::string, std::string> metadata;  // the model's metadata_props (e.g. `labels`)
};

// `what` names the source in errors (usually the file path).
UMWELT_API Model parse_model(const void* data, std::size_t bytes, const std::string& what,
                             const ImportOptions& options = {});
UMWELT_API Model load_model(const std::string& path, const ImportOptions& options = {});

// A serialized onnx.TensorProto (the test_data_set_*/*.pb files) as f32.
UMWELT_API nn::HostTensor parse_tensor(const void* data, std::size_t bytes, const std::string& what);
UMWELT_API nn::HostTensor load_tensor(const std::string& path);

// An integer tensor (INT64, or INT32 / BOOL widened), C order: the expected
// indices of the test data and integer inputs.
struct IntTensor {
  Shape shape;
  std::vector<std::int64_t> data;
};
UMWELT_API IntTensor parse_int_tensor(const void* data, std::size_t bytes, const std::string& what);
UMWELT_API IntTensor load_int_tensor(const std::string& path);

}  // namespace umwelt::onnx
