cmake_minimum_required(VERSION 3.25)
project(umwelt VERSION 0.1.0 DESCRIPTION "Portable compute kernels for semantic mapping" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(OpenCL QUIET)
find_package(Vulkan QUIET)
find_program(GLSLANG_VALIDATOR glslangValidator)
find_program(SPIRV_VAL spirv-val)
set(_vk_default OFF)
if(Vulkan_FOUND AND GLSLANG_VALIDATOR AND SPIRV_VAL)
  set(_vk_default ON)
endif()

option(UMWELT_WITH_OPENCL "Build the OpenCL backend" ${OpenCL_FOUND})
option(UMWELT_WITH_VULKAN "Build the Vulkan backend" ${_vk_default})
option(UMWELT_BUILD_TESTS "Build the tests" ON)
option(UMWELT_BUILD_BENCH "Build the benchmarks" ON)
option(UMWELT_WERROR "Treat warnings as errors" OFF)
# Test fault injection (ContextOptions::fail, UMWELT_FAIL) is compiled in only when
# asked for: scripts/run-tests and CI turn it on; a production build ignores UMWELT_FAIL.
option(UMWELT_TEST_HOOKS "Compile in test-only fault injection" OFF)
set(UMWELT_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
# libFuzzer targets for the parsers (tests/fuzz). Needs clang; the parsers' libraries get
# coverage instrumentation so the one sanitizer build of CI serves the tests and the fuzzers.
option(UMWELT_BUILD_FUZZ "Build the libFuzzer targets (clang)" OFF)

if(UMWELT_WITH_OPENCL AND NOT OpenCL_FOUND)
  message(FATAL_ERROR "UMWELT_WITH_OPENCL=ON but no OpenCL (install ocl-icd-opencl-dev opencl-headers)")
endif()
if(UMWELT_WITH_VULKAN AND NOT _vk_default)
  message(FATAL_ERROR "UMWELT_WITH_VULKAN=ON needs libvulkan-dev, glslangValidator and spirv-val")
endif()

find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
# ONNX import (host/onnx): Debian's libonnx-dev and libprotobuf-dev.
find_package(Protobuf REQUIRED)
find_package(ONNX CONFIG REQUIRED)
# Kernel-cache entries carry an HMAC-SHA256 (runtime/src/cache.cpp): Debian's libsodium-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET GLOBAL libsodium)

add_library(umwelt_warnings INTERFACE)
target_compile_options(umwelt_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                                 $<$<BOOL:${UMWELT_WERROR}>:-Werror>)
if(UMWELT_SANITIZE)
  add_compile_options(-fsanitize=${UMWELT_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${UMWELT_SANITIZE})
endif()
if(UMWELT_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UMWELT_BUILD_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
endif()

include(GNUInstallDirs)
include(${PROJECT_SOURCE_DIR}/cmake/components.cmake)
add_subdirectory(runtime)
target_compile_definitions(umwelt PRIVATE UMWELT_TEST_HOOKS=$<BOOL:${UMWELT_TEST_HOOKS}>)
target_link_libraries(umwelt PRIVATE PkgConfig::SODIUM)
add_subdirectory(pipelines)
add_subdirectory(host)
if(UMWELT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(UMWELT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(UMWELT_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Package config so another project can find_package(umwelt [COMPONENTS onnx io maps voxnet sim])
# and link umwelt::umwelt and the components (cmake/umweltConfig.cmake.in).
get_property(UMWELT_COMPONENTS GLOBAL PROPERTY UMWELT_COMPONENTS)
include(CMakePackageConfigHelpers)
install(EXPORT umweltTargets NAMESPACE umwelt:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/umwelt)
configure_package_config_file(cmake/umweltConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/umweltConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/umwelt)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/umweltConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/umweltConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/umweltConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/umwelt)

message(STATUS "umwelt ${PROJECT_VERSION}: opencl=${UMWELT_WITH_OPENCL} vulkan=${UMWELT_WITH_VULKAN} test_hooks=${UMWELT_TEST_HOOKS}")
