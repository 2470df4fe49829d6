# ONNX import (host-side file format code): Debian's libonnx protobuf classes.
add_library(umwelt_onnx STATIC onnx_import.cpp tensor_proto.cpp)
target_include_directories(umwelt_onnx PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(umwelt_onnx PUBLIC umwelt::umwelt PRIVATE onnx_proto protobuf::libprotobuf umwelt_warnings)
set_target_properties(umwelt_onnx PROPERTIES POSITION_INDEPENDENT_CODE ON)
