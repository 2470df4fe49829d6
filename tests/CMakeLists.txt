# GoogleTest suites, grouped into a few processes (each start-up on PoCL and
# lavapipe costs time). Conformance runs once per backend as its own CTest
# entry so the backends run in parallel under `ctest -j2`.
find_package(GTest REQUIRED)

add_library(umwelt_test_support STATIC support/backends.cpp support/compare.cpp)
target_include_directories(umwelt_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(umwelt_test_support PUBLIC umwelt::umwelt GTest::gtest umwelt_warnings)

add_executable(umwelt_conformance
  conformance/elementwise_test.cpp
  conformance/reduce_test.cpp
  conformance/scatter_add_test.cpp
  conformance/limits_test.cpp
  conformance/queue_test.cpp
  conformance/conv3d_test.cpp
  conformance/pool3d_test.cpp
  conformance/softmax_test.cpp
  conformance/occupancy_input_test.cpp)
target_link_libraries(umwelt_conformance PRIVATE umwelt_test_support GTest::gtest_main)

add_executable(umwelt_runtime_tests
  runtime/compare_test.cpp
  runtime/tensor_test.cpp
  runtime/fallback_test.cpp
  runtime/cache_test.cpp
  runtime/required_backends_test.cpp)
target_link_libraries(umwelt_runtime_tests PRIVATE umwelt_test_support GTest::gtest_main)
# The cache tests read the on-disk format directly.
target_include_directories(umwelt_runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_sources(umwelt_runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/cache.cpp)

set(test_env "UMWELT_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache;UMWELT_LOG=quiet")
set(compiled_backends cpu)
if(UMWELT_WITH_OPENCL)
  list(APPEND compiled_backends opencl)
endif()
if(UMWELT_WITH_VULKAN)
  list(APPEND compiled_backends vulkan)
endif()
foreach(backend IN LISTS compiled_backends)
  add_test(NAME conformance.${backend} COMMAND umwelt_conformance --gtest_filter=*/${backend}_*:*/${backend})
  set_tests_properties(conformance.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 1200 LABELS conformance)
endforeach()
if(UMWELT_WITH_VULKAN)
  # The discrete-GPU memory path (device-local buffers, staging copies), forced on lavapipe.
  add_test(NAME conformance.vulkan_staging COMMAND umwelt_conformance --gtest_filter=*/vulkan_*)
  set_tests_properties(conformance.vulkan_staging PROPERTIES ENVIRONMENT "${test_env};UMWELT_VULKAN_STAGING=1"
                       TIMEOUT 1200 LABELS conformance)
endif()
add_test(NAME runtime COMMAND umwelt_runtime_tests)
set_tests_properties(runtime PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600)
add_test(NAME cli.devices COMMAND umwelt_cli devices)
add_test(NAME cli.demo COMMAND umwelt_cli demo --size 300)
add_test(NAME cli.bad_backend COMMAND umwelt_cli devices extra)
set_tests_properties(cli.bad_backend PROPERTIES WILL_FAIL TRUE)
set_tests_properties(cli.devices cli.demo PROPERTIES ENVIRONMENT "${test_env}")
# With no OpenCL ICD and no Vulkan driver, `umwelt devices` says why, and the demo still runs on cpu.
add_test(NAME cli.devices_without_drivers COMMAND umwelt_cli devices)
add_test(NAME cli.demo_without_drivers COMMAND umwelt_cli demo --size 64)
set_tests_properties(cli.devices_without_drivers cli.demo_without_drivers PROPERTIES
  ENVIRONMENT "OCL_ICD_VENDORS=/nonexistent;VK_ICD_FILENAMES=/nonexistent.json;UMWELT_LOG=quiet")
if(UMWELT_WITH_OPENCL AND UMWELT_WITH_VULKAN)
  set(why_missing "opencl:\n  unavailable: no OpenCL platform.*vulkan:\n  unavailable: no Vulkan driver.*auto picks: cpu")
else()
  set(why_missing "unavailable: this build of umwelt has no .* support.*auto picks: cpu")
endif()
set_tests_properties(cli.devices_without_drivers PROPERTIES PASS_REGULAR_EXPRESSION "${why_missing}")
