# ONNX import (umwelt::onnx, host-side file format code): Debian's libonnx protobuf
# classes, private to this library. Public header: include/umwelt/onnx/import.hpp.
# One file per op family in ops/, each with its support-table rows (listed in importer.hpp).
add_library(umwelt_onnx SHARED onnx_import.cpp tensor_proto.cpp
  ops/activation.cpp ops/argmax.cpp ops/batch_norm.cpp ops/binary.cpp ops/concat.cpp ops/constant.cpp ops/conv.cpp ops/conv_transpose.cpp
  ops/fold.cpp ops/gemm.cpp ops/lrn.cpp ops/pad.cpp ops/pool.cpp ops/reduce.cpp ops/resize.cpp ops/shape.cpp ops/softmax.cpp
  ops/transpose.cpp)
umwelt_component(umwelt_onnx onnx)
target_link_libraries(umwelt_onnx PUBLIC umwelt::umwelt PRIVATE onnx_proto protobuf::libprotobuf umwelt_warnings)
