# ONNX import (host-side file format code): Debian's libonnx protobuf classes.
# One file per op family in ops/, each with its support-table rows (listed in importer.hpp).
add_library(umwelt_onnx STATIC onnx_import.cpp tensor_proto.cpp
  ops/activation.cpp ops/batch_norm.cpp ops/binary.cpp ops/concat.cpp ops/constant.cpp ops/conv.cpp ops/gemm.cpp
  ops/pool.cpp ops/shape.cpp ops/softmax.cpp ops/transpose.cpp)
target_include_directories(umwelt_onnx PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(umwelt_onnx PUBLIC umwelt::umwelt PRIVATE onnx_proto protobuf::libprotobuf umwelt_warnings)
set_target_properties(umwelt_onnx PROPERTIES POSITION_INDEPENDENT_CODE ON)
