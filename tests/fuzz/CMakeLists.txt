# libFuzzer targets for umwelt's parsers, built with -DUMWELT_BUILD_FUZZ=ON (clang). The
# libraries holding the parsers carry coverage instrumentation (the runtime's kernels do
# not: the tests in the same build stay fast); CI builds them in its sanitizer build and
# runs each target for a while.
foreach(lib umwelt_io umwelt_onnx umwelt_sim)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()
function(umwelt_fuzz_target name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

# The kernel cache's entry parser, compiled straight from the runtime's source.
umwelt_fuzz_target(fuzz_disk_cache disk_cache_fuzz.cpp ${PROJECT_SOURCE_DIR}/runtime/src/cache.cpp)
target_include_directories(fuzz_disk_cache PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_link_libraries(fuzz_disk_cache PRIVATE PkgConfig::SODIUM)

# The ONNX importer (only the importer and graph code are reached; no device is opened).
umwelt_fuzz_target(fuzz_onnx_import onnx_import_fuzz.cpp)
target_link_libraries(fuzz_onnx_import PRIVATE umwelt_onnx)

# One target per point-cloud reader (host/io).
foreach(format PLY PCD LAS)
  string(TOLOWER ${format} name)
  umwelt_fuzz_target(fuzz_${name} point_cloud_fuzz.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE UMWELT_FUZZ_${format})
  target_link_libraries(fuzz_${name} PRIVATE umwelt_io)
endforeach()

# The recording index parsers and the simulator's configs (umwelt/io/recording.hpp, umwelt/sim/config.hpp).
umwelt_fuzz_target(fuzz_recording recording_fuzz.cpp)
target_link_libraries(fuzz_recording PRIVATE umwelt_sim umwelt_io)
