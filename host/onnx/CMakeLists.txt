# ONNX import (umwelt::onnx, host-side file format code): Debian's libonnx protobuf
# classes, private to this library. Public header: include/umwelt/onnx/import.hpp.
add_library(umwelt_onnx SHARED onnx_import.cpp tensor_proto.cpp)
umwelt_component(umwelt_onnx onnx)
target_link_libraries(umwelt_onnx PUBLIC umwelt::umwelt PRIVATE onnx_proto protobuf::libprotobuf umwelt_warnings)
