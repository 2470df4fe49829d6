# libFuzzer targets for umwelt's parsers. A separate project because it needs
# clang (-fsanitize=fuzzer); CI builds it and runs each target for a while:
#   cmake -S tests/fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build/fuzz
cmake_minimum_required(VERSION 3.25)
project(umwelt_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "fuzz targets need clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
add_executable(fuzz_disk_cache disk_cache_fuzz.cpp ${root}/runtime/src/cache.cpp)
target_include_directories(fuzz_disk_cache PRIVATE ${root}/runtime/src)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
target_link_libraries(fuzz_disk_cache PRIVATE PkgConfig::SODIUM)
target_compile_options(fuzz_disk_cache PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_link_options(fuzz_disk_cache PRIVATE -fsanitize=fuzzer,address,undefined)

# The ONNX importer, on a CPU-only build of the library made here with the same
# compiler (only the importer and graph code are reached; no device is opened).
set(UMWELT_WITH_OPENCL OFF CACHE BOOL "" FORCE)
set(UMWELT_WITH_VULKAN OFF CACHE BOOL "" FORCE)
set(UMWELT_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(UMWELT_BUILD_BENCH OFF CACHE BOOL "" FORCE)
set(UMWELT_SANITIZE "address,undefined" CACHE STRING "" FORCE)
add_compile_options(-fsanitize=fuzzer-no-link)
add_subdirectory(${root} umwelt EXCLUDE_FROM_ALL)
add_executable(fuzz_onnx_import onnx_import_fuzz.cpp)
target_link_libraries(fuzz_onnx_import PRIVATE umwelt_onnx)
target_compile_options(fuzz_onnx_import PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_link_options(fuzz_onnx_import PRIVATE -fsanitize=fuzzer,address,undefined)

# One target per point-cloud reader (host/io), on the same library build.
foreach(format PLY PCD LAS)
  string(TOLOWER ${format} name)
  add_executable(fuzz_${name} point_cloud_fuzz.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE UMWELT_FUZZ_${format})
  target_link_libraries(fuzz_${name} PRIVATE umwelt_io)
  target_compile_options(fuzz_${name} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

# The recording index parsers and the simulator's configs (umwelt/io/recording.hpp, umwelt/sim/config.hpp).
add_executable(fuzz_recording recording_fuzz.cpp)
target_link_libraries(fuzz_recording PRIVATE umwelt_sim umwelt_io)
target_compile_options(fuzz_recording PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_link_options(fuzz_recording PRIVATE -fsanitize=fuzzer,address,undefined)
