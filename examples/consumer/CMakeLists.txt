# A project that uses an installed umwelt: find_package with the components it needs,
# one target each. Nothing else is found here: the components' own dependencies
# (protobuf/ONNX, OpenVDB, GDAL, OpenCV, TBB, ...) are private to their shared libraries.
cmake_minimum_required(VERSION 3.25)
project(umwelt_consumer LANGUAGES CXX)
find_package(umwelt 0.1 REQUIRED COMPONENTS onnx io maps voxnet sim)
add_executable(umwelt_consumer main.cpp)
target_compile_features(umwelt_consumer PRIVATE cxx_std_20)
target_link_libraries(umwelt_consumer PRIVATE umwelt::umwelt umwelt::onnx umwelt::io umwelt::maps umwelt::voxnet
                                              umwelt::sim)
