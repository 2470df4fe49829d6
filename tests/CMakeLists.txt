# GoogleTest suites, grouped into a few processes (each start-up on PoCL and
# lavapipe costs time). Conformance runs once per backend as its own CTest
# entry so the backends run in parallel under `ctest -j2`.
find_package(GTest REQUIRED)

add_library(umwelt_test_support STATIC support/backends.cpp support/compare.cpp)
target_include_directories(umwelt_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(umwelt_test_support PUBLIC umwelt::umwelt GTest::gtest umwelt_warnings)

# Every conformance/<family>_test.cpp; the peer tests get their own setup below.
file(GLOB conformance_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/conformance/*_test.cpp)
list(FILTER conformance_tests EXCLUDE REGEX "_(octomap|libtorch)_test\\.cpp$")
add_executable(umwelt_conformance ${conformance_tests})
target_link_libraries(umwelt_conformance PRIVATE umwelt_test_support GTest::gtest_main)
# The traversal against OctoMap's computeRayKeys / insertPointCloud (Debian
# liboctomap-dev): without OctoMap the tests skip, or fail under UMWELT_REQUIRE_PEERS=1.
include(${PROJECT_SOURCE_DIR}/cmake/octomap.cmake)
target_sources(umwelt_conformance PRIVATE conformance/raycast_octomap_test.cpp)
target_link_libraries(umwelt_conformance PRIVATE umwelt_octomap)

add_executable(umwelt_runtime_tests
  runtime/compare_test.cpp
  runtime/tensor_test.cpp
  runtime/fallback_test.cpp
  runtime/cache_test.cpp
  runtime/cgroup_test.cpp
  runtime/required_backends_test.cpp
  runtime/sgemm_test.cpp
  runtime/file_test.cpp)
target_link_libraries(umwelt_runtime_tests PRIVATE umwelt_test_support GTest::gtest_main)
# The cache tests read the on-disk format directly.
target_include_directories(umwelt_runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_sources(umwelt_runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/cache.cpp)
# The cgroup tests call the reader on fake trees.
target_sources(umwelt_runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/cgroup.cpp)
target_link_libraries(umwelt_runtime_tests PRIVATE PkgConfig::SODIUM)
# The sgemm test calls the CPU GEMM (exported by the library) and reads the ABI header.
target_include_directories(umwelt_runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/kernels/shared)

set(test_env "UMWELT_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache;UMWELT_LOG=quiet")
set(compiled_backends cpu)
if(UMWELT_WITH_OPENCL)
  list(APPEND compiled_backends opencl)
endif()
if(UMWELT_WITH_VULKAN)
  list(APPEND compiled_backends vulkan)
endif()
# Under the sanitizers, conv3d's naive host oracle (instrumented, like all host code) is most
# of the device backends' conformance time, while their conv3d kernels run uninstrumented in
# PoCL / lavapipe anyway: sanitized builds check conv3d on cpu only (conformance.cpu, .cpu_*).
foreach(backend IN LISTS compiled_backends)
  set(skip "")
  if(UMWELT_SANITIZE AND NOT backend STREQUAL "cpu")
    set(skip "-Backends/Conv3d.*")
  endif()
  add_test(NAME conformance.${backend} COMMAND umwelt_conformance --gtest_filter=*/${backend}_*:*/${backend}${skip})
  set_tests_properties(conformance.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 1200 LABELS conformance)
endforeach()
if(UMWELT_WITH_VULKAN)
  # The discrete-GPU memory path (device-local buffers, staging copies), forced on lavapipe.
  add_test(NAME conformance.vulkan_staging COMMAND umwelt_conformance --gtest_filter=*/vulkan_*)
  set_tests_properties(conformance.vulkan_staging PROPERTIES ENVIRONMENT "${test_env};UMWELT_VULKAN_STAGING=1"
                       TIMEOUT 1200 LABELS conformance)
endif()
# The narrower CPU micro-kernel sets, forced on a CPU that has the wider ones.
foreach(isa avx2 generic)
  add_test(NAME conformance.cpu_${isa} COMMAND umwelt_conformance --gtest_filter=*Conv3d*/cpu_*)
  set_tests_properties(conformance.cpu_${isa} PROPERTIES ENVIRONMENT "${test_env};UMWELT_CPU_ISA=${isa}"
                       TIMEOUT 600 LABELS conformance)
endforeach()
add_test(NAME runtime COMMAND umwelt_runtime_tests)
set_tests_properties(runtime PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600)
add_test(NAME cli.devices COMMAND umwelt_cli devices)
add_test(NAME cli.demo COMMAND umwelt_cli demo --size 300)
# A production build ignores UMWELT_FAIL and says so; a test build reports it on.
add_test(NAME cli.devices_fault_injection COMMAND umwelt_cli devices)
if(UMWELT_TEST_HOOKS)
  set(_fault_line "fault injection: on")
else()
  set(_fault_line "UMWELT_FAIL is set and ignored")
endif()
set_tests_properties(cli.devices_fault_injection PROPERTIES ENVIRONMENT "UMWELT_FAIL=alloc:1000000;UMWELT_LOG=quiet"
                     PASS_REGULAR_EXPRESSION "${_fault_line}")
# The cpu device's memory says where it came from (physical memory or a cgroup limit);
# in a test build a fake cgroup tree with a 2 GiB limit shows through.
add_test(NAME cli.devices_memory_source COMMAND umwelt_cli devices)
set_tests_properties(cli.devices_memory_source PROPERTIES ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION
  "cpu:\n  \\[0\\][^\n]*\n[^\n]*memory [0-9]+ MiB[^\n]*\n      memory from (physical memory|cgroup v[12] /)")
if(UMWELT_TEST_HOOKS)
  add_test(NAME cli.devices_cgroup COMMAND umwelt_cli devices)
  set_tests_properties(cli.devices_cgroup PROPERTIES
    ENVIRONMENT "${test_env};UMWELT_TEST_CGROUP_ROOT=${CMAKE_CURRENT_SOURCE_DIR}/runtime/fake_cgroup"
    PASS_REGULAR_EXPRESSION "memory 2048 MiB, max buffer 2048 MiB\n      memory from cgroup v2 /sys/fs/cgroup/app/memory.max")
  if(UMWELT_WITH_OPENCL)
    # PoCL's device is host memory: the same limit holds for it, whatever PoCL reports.
    add_test(NAME cli.devices_cgroup_opencl COMMAND umwelt_cli devices)
    set_tests_properties(cli.devices_cgroup_opencl PROPERTIES
      ENVIRONMENT "${test_env};UMWELT_TEST_CGROUP_ROOT=${CMAKE_CURRENT_SOURCE_DIR}/runtime/fake_cgroup"
      PASS_REGULAR_EXPRESSION "opencl:\n  \\[0\\][^\n]*\n[^\n]*memory 2048 MiB[^\n]*\n      memory from host memory: cgroup v2 /sys/fs/cgroup/app/memory.max")
  endif()
endif()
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

# Network executor and ONNX import (with ONNX's own backend tests), once per backend.
add_executable(umwelt_nn_tests nn/network_test.cpp nn/passes_test.cpp nn/onnx_conformance_test.cpp nn/import_robustness_test.cpp
  nn/torch_export_test.cpp nn/small_ops_test.cpp)
# PyTorch exports of F.interpolate / x.view(x.size(0), -1), written at test time by
# tests/nn/torch_export.py (fixture nn.torch_export_models) for nn/torch_export_test.cpp.
set(UMWELT_TORCH_EXPORT_DIR ${CMAKE_BINARY_DIR}/torch_export)
target_compile_definitions(umwelt_nn_tests PRIVATE UMWELT_TORCH_EXPORT_DIR="${UMWELT_TORCH_EXPORT_DIR}")
target_link_libraries(umwelt_nn_tests PRIVATE umwelt_test_support umwelt_onnx umwelt_io onnx_proto GTest::gtest_main)
execute_process(COMMAND /usr/bin/python3 -c "import torch, onnx" RESULT_VARIABLE _torch_export_rc OUTPUT_QUIET ERROR_QUIET)
if(_torch_export_rc EQUAL 0)
  add_test(NAME nn.torch_export_models COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/nn/torch_export.py
           ${UMWELT_TORCH_EXPORT_DIR})
  set_tests_properties(nn.torch_export_models PROPERTIES FIXTURES_SETUP torch_export TIMEOUT 300 LABELS peer)
endif()
foreach(backend IN LISTS compiled_backends)
  add_test(NAME nn.${backend} COMMAND umwelt_nn_tests --gtest_filter=*/${backend}_*:*/${backend})
  set_tests_properties(nn.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600 LABELS nn)
  if(_torch_export_rc EQUAL 0)
    set_tests_properties(nn.${backend} PROPERTIES FIXTURES_REQUIRED torch_export)
  endif()
endforeach()
add_test(NAME nn.files COMMAND umwelt_nn_tests --gtest_filter=OnnxImport.*:Npy.*:Graph.*:PassRules.*)
# `umwelt infer` on a model of ONNX's test data with an input written by numpy.
set(infer_model /usr/share/libonnx-testdata/data/pytorch-converted/test_Conv2d/model.onnx)
set(infer_dir ${CMAKE_CURRENT_BINARY_DIR}/infer)
add_test(NAME cli.infer_setup COMMAND ${CMAKE_COMMAND} -E make_directory ${infer_dir})
add_test(NAME cli.infer_input COMMAND /usr/bin/python3 -c
  "import numpy as np; np.save('${infer_dir}/x.npy', np.random.default_rng(1).random((2, 3, 7, 5), dtype=np.float32))")
add_test(NAME cli.infer COMMAND umwelt_cli infer ${infer_model} --input ${infer_dir}/x.npy --output ${infer_dir}/y.npy
                                  --backend cpu)
add_test(NAME cli.infer_output COMMAND /usr/bin/python3 -c
  "import numpy as np; y = np.load('${infer_dir}/y.npy'); assert y.shape == (2, 4, 5, 4) and y.dtype == np.float32, y.shape")
add_test(NAME cli.infer_not_onnx COMMAND umwelt_cli infer ${infer_dir}/x.npy --input ${infer_dir}/x.npy)
add_test(NAME cli.infer_unsupported COMMAND umwelt_cli infer
  /usr/share/libonnx-testdata/data/pytorch-converted/test_Softplus/model.onnx --input ${infer_dir}/x.npy)
add_test(NAME cli.infer_wrong_shape COMMAND umwelt_cli infer
  /usr/share/libonnx-testdata/data/pytorch-converted/test_MaxPool3d/model.onnx --input ${infer_dir}/x.npy)
set_tests_properties(cli.infer_setup PROPERTIES FIXTURES_SETUP infer_dir)
set_tests_properties(cli.infer_input PROPERTIES FIXTURES_SETUP infer_x FIXTURES_REQUIRED infer_dir)
set_tests_properties(cli.infer PROPERTIES FIXTURES_SETUP infer_y FIXTURES_REQUIRED infer_x ENVIRONMENT "${test_env}"
  PASS_REGULAR_EXPRESSION "output 3 \\[2,4,5,4\\]: min .*time .* ms")
set_tests_properties(cli.infer_output PROPERTIES FIXTURES_REQUIRED infer_y)
set_tests_properties(cli.infer_not_onnx PROPERTIES FIXTURES_REQUIRED infer_x
  PASS_REGULAR_EXPRESSION "x.npy: not a valid ONNX model")
set_tests_properties(cli.infer_unsupported PROPERTIES FIXTURES_REQUIRED infer_x
  PASS_REGULAR_EXPRESSION "\\(Softplus\\): op `Softplus` is not supported")
set_tests_properties(cli.infer_wrong_shape PROPERTIES FIXTURES_REQUIRED infer_x ENVIRONMENT "${test_env}"
  PASS_REGULAR_EXPRESSION "shape \\[2,3,7,5\\] does not match the model's \\[N,3,5,5,5\\]")

# Failed writes (umwelt/file.hpp): non-zero, naming the file and the cause; an output
# that cannot be written is refused before the model runs (no `time` line).
add_test(NAME cli.infer_output_full COMMAND /bin/sh -c
  "$<TARGET_FILE:umwelt_cli> infer ${infer_model} --input ${infer_dir}/x.npy --output /dev/full --backend cpu 2>&1; echo rc=$?")
set_tests_properties(cli.infer_output_full PROPERTIES FIXTURES_REQUIRED infer_x ENVIRONMENT "${test_env}"
  PASS_REGULAR_EXPRESSION "/dev/full: cannot write: No space left on device.*rc=1" FAIL_REGULAR_EXPRESSION "wrote ")
add_test(NAME cli.infer_output_unwritable COMMAND /bin/sh -c
  "$<TARGET_FILE:umwelt_cli> infer ${infer_model} --input ${infer_dir}/x.npy --output /proc/y.npy --backend cpu 2>&1; echo rc=$?")
set_tests_properties(cli.infer_output_unwritable PROPERTIES FIXTURES_REQUIRED infer_x ENVIRONMENT "${test_env}"
  PASS_REGULAR_EXPRESSION "/proc/y.npy: cannot create: .*rc=1" FAIL_REGULAR_EXPRESSION "time ")

# A device as the input, the model or the file to describe is refused by its type,
# before anything is read (it used to be read without end).
add_test(NAME cli.infer_dev_zero_input COMMAND umwelt_cli infer ${infer_model} --input /dev/zero --backend cpu)
add_test(NAME cli.infer_dev_zero_model COMMAND umwelt_cli infer /dev/zero --input ${infer_dir}/x.npy --backend cpu)
add_test(NAME cli.info_dev_zero COMMAND umwelt_cli info /dev/zero)
set_tests_properties(cli.infer_dev_zero_input cli.infer_dev_zero_model cli.info_dev_zero PROPERTIES
  ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION "/dev/zero: not a regular file" TIMEOUT 30)
set_tests_properties(cli.infer_dev_zero_model PROPERTIES FIXTURES_REQUIRED infer_x)

# Without --backend the commands take UMWELT_BACKEND, and an unknown name is an error.
add_test(NAME cli.infer_env_backend COMMAND umwelt_cli infer ${infer_model} --input ${infer_dir}/x.npy)
set_tests_properties(cli.infer_env_backend PROPERTIES FIXTURES_REQUIRED infer_x
  ENVIRONMENT "${test_env};UMWELT_BACKEND=cpu" PASS_REGULAR_EXPRESSION "bytes of weights on cpu `")
add_test(NAME cli.infer_bogus_backend COMMAND umwelt_cli infer ${infer_model} --input ${infer_dir}/x.npy)
set_tests_properties(cli.infer_bogus_backend PROPERTIES FIXTURES_REQUIRED infer_x
  ENVIRONMENT "${test_env};UMWELT_BACKEND=bogus" PASS_REGULAR_EXPRESSION "backend `bogus` is not one of auto, cpu, opencl, vulkan")
add_test(NAME cli.bench_env_backend COMMAND umwelt_cli bench
  /usr/share/libonnx-testdata/data/pytorch-converted/test_MaxPool3d/model.onnx --batch 1 --runs 2)
set_tests_properties(cli.bench_env_backend PROPERTIES ENVIRONMENT "${test_env};UMWELT_BACKEND=cpu"
  PASS_REGULAR_EXPRESSION "\ncpu_0 " FAIL_REGULAR_EXPRESSION "opencl_0|vulkan_0")

# `umwelt bench`: percentiles per backend; a batch that is not a count is refused.
add_test(NAME cli.bench COMMAND umwelt_cli bench
  /usr/share/libonnx-testdata/data/pytorch-converted/test_MaxPool3d/model.onnx --batch 3 --runs 4 --backend cpu)
add_test(NAME cli.bench_bad_batch COMMAND umwelt_cli bench
  /usr/share/libonnx-testdata/data/pytorch-converted/test_MaxPool3d/model.onnx --batch 0)
set_tests_properties(cli.bench PROPERTIES ENVIRONMENT "${test_env}"
  PASS_REGULAR_EXPRESSION "input \\[3,3,5,5,5\\], 4 runs.*\ncpu_0 [^\n]* [0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+\n")
set_tests_properties(cli.bench_bad_batch PROPERTIES PASS_REGULAR_EXPRESSION "--batch `0`: expected an integer in \\[1, 1000000\\] \\(out of range\\)")

# conv3d, max pooling with indices and unpooling against libtorch (a peer, so its own process: the other suites do not
# load libtorch). Without libtorch it builds and skips, or fails under
# UMWELT_REQUIRE_PEERS=1 (CI).
include(${PROJECT_SOURCE_DIR}/cmake/libtorch.cmake)
add_executable(umwelt_conformance_libtorch conformance/conv3d_libtorch_test.cpp
  conformance/conv_transpose_libtorch_test.cpp conformance/unpool_libtorch_test.cpp)
target_link_libraries(umwelt_conformance_libtorch PRIVATE umwelt_test_support umwelt_libtorch GTest::gtest_main)
foreach(backend IN LISTS compiled_backends)
  add_test(NAME conformance_libtorch.${backend} COMMAND umwelt_conformance_libtorch --gtest_filter=*/${backend}_*:*/${backend})
  set_tests_properties(conformance_libtorch.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600
                       LABELS "conformance;peer")
endforeach()

# VoxNet, VoxNet-LZ1 and VoxNet-LZ2 as ONNX (opsets 13 and 9) with reference inputs and
# PyTorch outputs, generated into the build tree by tools/voxnet.py (layout: tools/README.md).
# Tests that read them use FIXTURES_REQUIRED voxnet_models.
set(UMWELT_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with Debian's python3-torch and python3-onnx")
set(UMWELT_VOXNET_DIR ${CMAKE_BINARY_DIR}/voxnet)
execute_process(COMMAND ${UMWELT_PYTHON} -c "import torch, onnx, numpy" RESULT_VARIABLE _py_torch_rc
                OUTPUT_QUIET ERROR_QUIET)
if(_py_torch_rc EQUAL 0)
  add_custom_command(OUTPUT ${UMWELT_VOXNET_DIR}/manifest.json
    COMMAND ${UMWELT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/voxnet.py generate --out ${UMWELT_VOXNET_DIR}
    DEPENDS ${PROJECT_SOURCE_DIR}/tools/voxnet.py
    COMMENT "tools/voxnet.py: VoxNet/LZ1/LZ2 ONNX models and PyTorch references into ${UMWELT_VOXNET_DIR}")
  add_custom_target(umwelt_voxnet_models ALL DEPENDS ${UMWELT_VOXNET_DIR}/manifest.json)
  # onnx.checker on every model, and the ONNX graph (run by NumPy) against eager PyTorch.
  add_test(NAME voxnet.models COMMAND ${UMWELT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/voxnet.py check --out ${UMWELT_VOXNET_DIR})
  set_tests_properties(voxnet.models PROPERTIES FIXTURES_SETUP voxnet_models TIMEOUT 300 LABELS peer)
  # The three networks end to end on every backend against PyTorch.
  add_executable(umwelt_voxnet_tests pipelines/voxnet_test.cpp)
  target_link_libraries(umwelt_voxnet_tests PRIVATE umwelt_test_support umwelt_voxnet umwelt_onnx umwelt_io
                                                    GTest::gtest_main)
  target_compile_definitions(umwelt_voxnet_tests PRIVATE UMWELT_VOXNET_DIR="${UMWELT_VOXNET_DIR}")
  add_dependencies(umwelt_voxnet_tests umwelt_voxnet_models)
  # A batch that cannot fit is refused, naming the sizes, before it is allocated:
  # 1000000 VoxNet inputs (131 GB) against the host's memory; 20000 (2.6 GB) against
  # a cpu memory budget of 50 MB; 7 (917784 bytes) against a budget that holds the weights and
  # the activations, not the input too.
  add_test(NAME cli.bench_batch_over_host COMMAND umwelt_cli bench ${UMWELT_VOXNET_DIR}/voxnet.opset13.onnx
           --batch 1000000 --runs 1 --backend cpu)
  set_tests_properties(cli.bench_batch_over_host PROPERTIES ENVIRONMENT "${test_env}" FIXTURES_REQUIRED voxnet_models
    PASS_REGULAR_EXPRESSION "voxnet.opset13.onnx: the batch's input and output tensors need 131112000000 bytes \\(125039 MiB\\) on the host, but only [0-9]+ bytes")
  add_test(NAME cli.bench_batch_over_budget COMMAND umwelt_cli bench ${UMWELT_VOXNET_DIR}/voxnet.opset13.onnx
           --batch 20000 --runs 1 --backend cpu)
  set_tests_properties(cli.bench_batch_over_budget PROPERTIES ENVIRONMENT "${test_env};UMWELT_MEMORY_BUDGET=50000000"
    FIXTURES_REQUIRED voxnet_models
    PASS_REGULAR_EXPRESSION "on the cpu device the batch needs 2622240000 bytes .* of input and output tensors \\+ [0-9]+ bytes .* of activations per sub-batch of [0-9]+, with [0-9]+ bytes .* in use, but the memory budget is 50000000 bytes")
  add_test(NAME cli.infer_over_budget COMMAND umwelt_cli infer ${UMWELT_VOXNET_DIR}/voxnet.opset13.onnx
           --input ${UMWELT_VOXNET_DIR}/voxnet.input.b7.npy --backend cpu)
  set_tests_properties(cli.infer_over_budget PROPERTIES ENVIRONMENT "${test_env};UMWELT_MEMORY_BUDGET=8178376"
    FIXTURES_REQUIRED voxnet_models PASS_REGULAR_EXPRESSION "voxnet.input.b7.npy: on the cpu device the batch needs 917784 bytes")
  foreach(backend IN LISTS compiled_backends)
    add_test(NAME voxnet.${backend} COMMAND umwelt_voxnet_tests --gtest_filter=*/${backend}_*:*/${backend})
    set_tests_properties(voxnet.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 900
                         FIXTURES_REQUIRED voxnet_models LABELS "pipelines;peer")
  endforeach()
  include(pipelines/segnets.cmake)
  include(pipelines/trail_training.cmake)
elseif("$ENV{UMWELT_REQUIRE_PEERS}" STREQUAL "1")
  message(FATAL_ERROR "UMWELT_REQUIRE_PEERS=1 but ${UMWELT_PYTHON} cannot import torch, onnx and numpy "
                      "(install python3-torch python3-onnx python3-numpy)")
else()
  message(STATUS "umwelt: ${UMWELT_PYTHON} lacks torch/onnx/numpy: no VoxNet models, their tests are not registered")
endif()
if(_py_torch_rc EQUAL 0)
  # The network peer benchmark runs and speaks its JSON-lines format (no timing is checked).
  add_test(NAME tools.bench_torch COMMAND ${UMWELT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/bench_torch.py
           --batches 1 --runs 1 --warmup 1 --threads 1)
  set_tests_properties(tools.bench_torch PROPERTIES TIMEOUT 300 LABELS peer
    PASS_REGULAR_EXPRESSION "\"type\": \"best\", \"model\": \"lz2\", \"batch\": 1" FAIL_REGULAR_EXPRESSION "Traceback")
endif()

# Point-cloud readers and writers (host/io): on their own, against Open3D and
# laspy (child processes, tests/io/peers.py), and against PCL in a process of its
# own (PCL's headers are slow to compile). A missing peer skips, or fails under
# UMWELT_REQUIRE_PEERS=1 (CI).
set(io_scratch ${CMAKE_CURRENT_BINARY_DIR}/io-scratch)
add_executable(umwelt_io_tests io/point_cloud_test.cpp io/peers_test.cpp io/write_test.cpp)
target_link_libraries(umwelt_io_tests PRIVATE umwelt_test_support umwelt_io GTest::gtest_main)
target_compile_definitions(umwelt_io_tests PRIVATE UMWELT_IO_SCRATCH="${io_scratch}/main"
  UMWELT_PYTHON="${UMWELT_PYTHON}" UMWELT_IO_PEERS_PY="${CMAKE_CURRENT_SOURCE_DIR}/io/peers.py")
add_test(NAME io.point_cloud COMMAND umwelt_io_tests --gtest_filter=PointCloudIo.*:Lzf.*)
add_test(NAME io.peers COMMAND umwelt_io_tests --gtest_filter=Peers*)
add_test(NAME io.writes COMMAND umwelt_io_tests --gtest_filter=Writes.*)  # failed writes: all or nothing
set_tests_properties(io.point_cloud PROPERTIES TIMEOUT 300 LABELS io)
set_tests_properties(io.peers PROPERTIES TIMEOUT 300 LABELS "io;peer" ENVIRONMENT "${test_env}")
# PCL's own CMake config drags in VTK, whose Debian config fails without MPI's
# targets: find the headers and the two libraries directly.
find_path(UMWELT_PCL_INCLUDE_DIR pcl/io/pcd_io.h PATH_SUFFIXES pcl-1.14 pcl-1.13 pcl-1.12 pcl-1.11)
find_library(UMWELT_PCL_IO_LIBRARY pcl_io)
find_library(UMWELT_PCL_COMMON_LIBRARY pcl_common)
find_package(Eigen3 3.3 NO_MODULE QUIET)
if(UMWELT_PCL_INCLUDE_DIR AND UMWELT_PCL_IO_LIBRARY AND UMWELT_PCL_COMMON_LIBRARY AND TARGET Eigen3::Eigen)
  add_executable(umwelt_io_pcl_tests io/pcl_test.cpp)
  target_include_directories(umwelt_io_pcl_tests SYSTEM PRIVATE ${UMWELT_PCL_INCLUDE_DIR})
  target_include_directories(umwelt_io_pcl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(umwelt_io_pcl_tests PRIVATE umwelt_io ${UMWELT_PCL_IO_LIBRARY} ${UMWELT_PCL_COMMON_LIBRARY}
                                                    Eigen3::Eigen GTest::gtest_main umwelt_warnings)
  target_compile_definitions(umwelt_io_pcl_tests PRIVATE UMWELT_IO_SCRATCH="${io_scratch}/pcl")
  add_test(NAME io.pcl COMMAND umwelt_io_pcl_tests)
  set_tests_properties(io.pcl PROPERTIES TIMEOUT 300 LABELS "io;peer")
elseif("$ENV{UMWELT_REQUIRE_PEERS}" STREQUAL "1")
  message(FATAL_ERROR "UMWELT_REQUIRE_PEERS=1 but PCL (pcl/io/pcd_io.h, libpcl_io, libpcl_common) was not found "
                      "(install libpcl-dev)")
else()
  message(STATUS "umwelt: PCL not found: the PCL point-cloud checks are not built")
endif()
# `umwelt info` on point clouds: seeds from the fuzz seed script, and a file that is none.
set(info_dir ${io_scratch}/info)
add_test(NAME cli.info_setup COMMAND ${UMWELT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/point_cloud_seeds.py ${info_dir})
set_tests_properties(cli.info_setup PROPERTIES FIXTURES_SETUP info_clouds)
add_test(NAME cli.info_ply COMMAND umwelt_cli info ${info_dir}/ply/binary_big_endian.ply)
add_test(NAME cli.info_las COMMAND umwelt_cli info ${info_dir}/las/fmt7_14.las)
add_test(NAME cli.info_bad COMMAND umwelt_cli info ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
add_test(NAME cli.info_bad_exit COMMAND umwelt_cli info ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
set_tests_properties(cli.info_ply cli.info_las PROPERTIES FIXTURES_REQUIRED info_clouds)
set_tests_properties(cli.info_ply PROPERTIES PASS_REGULAR_EXPRESSION
  "2 points \\(1 with NaN/Inf coordinates dropped\\).*fields: x y z \\(f32\\) intensity label rgb.*labels: 2:1 7:1")
set_tests_properties(cli.info_las PROPERTIES PASS_REGULAR_EXPRESSION
  "3 points.*return_number num_returns timestamp rgb.*bounds: x \\[93, 101.5\\]")
set_tests_properties(cli.info_bad PROPERTIES PASS_REGULAR_EXPRESSION "CMakeLists.txt: not a PLY, PCD or LAS file")
set_tests_properties(cli.info_bad_exit PROPERTIES WILL_FAIL TRUE)

# Maps (pipelines/maps): the scrolling VoxelGrid on every backend, and the
# OpenVDB store with OpenVDB's own vdb_print as the file check.
if(TARGET umwelt_maps)
  find_program(UMWELT_VDB_PRINT vdb_print)
  if(NOT UMWELT_VDB_PRINT)
    set(UMWELT_VDB_PRINT "")
  endif()
  add_executable(umwelt_maps_tests maps/voxel_grid_test.cpp maps/elevation_map_test.cpp maps/vdb_store_test.cpp)
  target_sources(umwelt_maps_tests PRIVATE maps/georeferenced_test.cpp)  # UTM-shifted maps equal maps at the origin
  target_sources(umwelt_maps_tests PRIVATE maps/mapper_test.cpp)  # maps::Mapper, frame by frame
  target_link_libraries(umwelt_maps_tests PRIVATE umwelt_test_support umwelt_maps GTest::gtest_main)
  target_compile_definitions(umwelt_maps_tests PRIVATE UMWELT_MAPS_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/maps-scratch"
                                                       UMWELT_VDB_PRINT="${UMWELT_VDB_PRINT}")
  foreach(backend IN LISTS compiled_backends)
    add_test(NAME maps.${backend} COMMAND umwelt_maps_tests --gtest_filter=*/${backend}_*:*/${backend})
    set_tests_properties(maps.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600 LABELS maps)
  endforeach()
  add_test(NAME maps.vdb COMMAND umwelt_maps_tests --gtest_filter=VdbStore.*)
  set_tests_properties(maps.vdb PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 300 LABELS maps)
endif()
# The scene/sensor simulator (host/sim) and recordings (umwelt/io/recording.hpp).
add_executable(umwelt_sim_tests sim/sim_test.cpp sim/recording_test.cpp sim/write_test.cpp sim/lz_test.cpp
                                sim/trail_drive_test.cpp)
target_include_directories(umwelt_sim_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # support/write_faults.hpp
target_link_libraries(umwelt_sim_tests PRIVATE umwelt_sim umwelt_io opencv_core opencv_imgcodecs GTest::gtest_main umwelt_warnings)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)  # the picture test reads the PNGs back
target_include_directories(umwelt_sim_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_test(NAME sim COMMAND umwelt_sim_tests)
set_tests_properties(sim PROPERTIES TIMEOUT 300)
# `umwelt simulate`: a small recording of each scenario, which `umwelt info` then reads; bad input is refused.
set(sim_dir ${CMAKE_CURRENT_BINARY_DIR}/simulate)
add_test(NAME sim.cli_aerial COMMAND umwelt_cli simulate aerial --scans 2 --seed 3 --out ${sim_dir}/aerial)
add_test(NAME sim.cli_lz COMMAND umwelt_cli simulate lz --patches 4 --out ${sim_dir}/lz)
add_test(NAME sim.cli_info_aerial COMMAND umwelt_cli info ${sim_dir}/aerial)
add_test(NAME sim.cli_info_lz COMMAND umwelt_cli info ${sim_dir}/lz)
set_tests_properties(sim.cli_aerial PROPERTIES FIXTURES_SETUP sim_aerial
  PASS_REGULAR_EXPRESSION "aerial: 2 scans, [0-9]+ points.*picture: .*aerial/picture.png")
set_tests_properties(sim.cli_lz PROPERTIES FIXTURES_SETUP sim_lz
  PASS_REGULAR_EXPRESSION "lz: 4 patches \\(2 unsafe\\)")
set_tests_properties(sim.cli_info_aerial PROPERTIES FIXTURES_REQUIRED sim_aerial
  PASS_REGULAR_EXPRESSION "scenario `aerial` \\(seed 3\\).*frames: 2, time: \\[0, .*poses: 160.*labels: ground:[0-9]+")
set_tests_properties(sim.cli_info_lz PROPERTIES FIXTURES_REQUIRED sim_lz
  PASS_REGULAR_EXPRESSION "frames: 4.*frame tags: safe:2 unsafe:2")
add_test(NAME sim.cli_trail COMMAND umwelt_cli simulate trail --frames 2 --out ${sim_dir}/trail)
add_test(NAME sim.cli_info_trail COMMAND umwelt_cli info ${sim_dir}/trail)
set_tests_properties(sim.cli_trail PROPERTIES FIXTURES_SETUP sim_trail
  PASS_REGULAR_EXPRESSION "trail: 2 frames, [0-9]+ lidar points, 2 images of 640x480")
set_tests_properties(sim.cli_info_trail PROPERTIES FIXTURES_REQUIRED sim_trail
  PASS_REGULAR_EXPRESSION "frames: 2.*images: 2 \\(with label images\\).*labels: smooth_trail:")
add_test(NAME sim.cli_scout COMMAND umwelt_cli simulate scout --frames 2 --out ${sim_dir}/scout)
add_test(NAME sim.cli_info_scout COMMAND umwelt_cli info ${sim_dir}/scout)
add_test(NAME sim.cli_info_dem COMMAND umwelt_cli info ${sim_dir}/scout/dem.tif)
set_tests_properties(sim.cli_scout PROPERTIES FIXTURES_SETUP sim_scout
  PASS_REGULAR_EXPRESSION "scout: 2 images of 640x480")
set_tests_properties(sim.cli_info_scout PROPERTIES FIXTURES_REQUIRED sim_scout
  PASS_REGULAR_EXPRESSION "scenario `scout`.*poses: 2.*images: 2")
set_tests_properties(sim.cli_info_dem PROPERTIES FIXTURES_REQUIRED sim_scout
  PASS_REGULAR_EXPRESSION "DEM 481 x 481 samples, resolution 1 m.*UTM zone 17N")
add_test(NAME sim.cli_unwritable_out COMMAND umwelt_cli simulate aerial --scans 2 --out /proc)  # refused before simulating
set_tests_properties(sim.cli_unwritable_out PROPERTIES
  PASS_REGULAR_EXPRESSION "/proc: cannot write into the folder" FAIL_REGULAR_EXPRESSION "aerial: [0-9]+ scans")
add_test(NAME sim.cli_bad_scenario COMMAND umwelt_cli simulate forest)
set_tests_properties(sim.cli_bad_scenario PROPERTIES WILL_FAIL TRUE)
add_test(NAME sim.cli_bad_scenario_message COMMAND umwelt_cli simulate forest)
set_tests_properties(sim.cli_bad_scenario_message PROPERTIES PASS_REGULAR_EXPRESSION "unknown scenario `forest`")
add_test(NAME sim.cli_bad_count COMMAND umwelt_cli simulate aerial --scans 0 --out ${sim_dir}/bad)
set_tests_properties(sim.cli_bad_count PROPERTIES PASS_REGULAR_EXPRESSION "--scans `0`: expected an integer in \\[1, 100000\\]")
add_test(NAME sim.cli_bad_config COMMAND umwelt_cli simulate aerial --config ${CMAKE_CURRENT_SOURCE_DIR}/sim/bad_config.json
                                         --out ${sim_dir}/bad)
set_tests_properties(sim.cli_bad_config PROPERTIES PASS_REGULAR_EXPRESSION "bad_config.json: unknown key `altitud`")

# `umwelt map`: the simulated aerial recording's rays into a scrolling ROI spilled to
# OpenVDB; every ray lands, the map and its picture are written. Bad input is refused.
if(TARGET umwelt_maps)
  add_test(NAME map.cli_aerial COMMAND umwelt_cli map ${sim_dir}/aerial --out ${sim_dir}/aerial-map --size 160,160,96)
  set_tests_properties(map.cli_aerial PROPERTIES FIXTURES_REQUIRED sim_aerial ENVIRONMENT "${test_env}"
    PASS_REGULAR_EXPRESSION "map: 2 frames, [1-9][0-9]+ rays, [1-9][0-9]+ voxel visits on [a-z]+ .*; 0 rays dropped.*vdb: [^\n]*aerial-map/map.vdb.*picture: [^\n]*aerial-map/map.png")
  # Outputs appear only when the run succeeds, each all or nothing; an output folder that
  # cannot be written is refused before the computation (no `map: N frames` line).
  set(map_fail ${sim_dir}/map-fail)
  add_test(NAME map.cli_full_vdb COMMAND /bin/sh -c "rm -rf ${map_fail}/full && mkdir -p ${map_fail}/full && \
    ln -s /dev/full ${map_fail}/full/map.vdb && $<TARGET_FILE:umwelt_cli> map ${sim_dir}/aerial --out ${map_fail}/full \
    --size 160,160,96 2>&1; echo rc=$?; ls ${map_fail}/full")
  set_tests_properties(map.cli_full_vdb PROPERTIES FIXTURES_REQUIRED sim_aerial ENVIRONMENT "${test_env}"
    PASS_REGULAR_EXPRESSION "full/map.vdb: cannot write: No space left on device.*rc=1\nmap.vdb" FAIL_REGULAR_EXPRESSION "map\\.png")
  add_test(NAME map.cli_no_hits_writes_nothing COMMAND /bin/sh -c "rm -rf ${map_fail}/none && \
    $<TARGET_FILE:umwelt_cli> map ${sim_dir}/aerial --out ${map_fail}/none --size 160,160,96 --max-range 0.001 2>&1; \
    echo rc=$?; ls -A ${map_fail}/none; echo listed")
  set_tests_properties(map.cli_no_hits_writes_nothing PROPERTIES FIXTURES_REQUIRED sim_aerial ENVIRONMENT "${test_env}"
    PASS_REGULAR_EXPRESSION "no ray hit anything.*rc=1\nlisted" FAIL_REGULAR_EXPRESSION "map\\.(vdb|png)\n")
  add_test(NAME map.cli_unwritable_out COMMAND umwelt_cli map ${sim_dir}/aerial --out /proc --size 160,160,96)
  set_tests_properties(map.cli_unwritable_out PROPERTIES FIXTURES_REQUIRED sim_aerial ENVIRONMENT "${test_env}"
    PASS_REGULAR_EXPRESSION "/proc: cannot write into the folder" FAIL_REGULAR_EXPRESSION "map: [0-9]+ frames")
  add_test(NAME map.cli_not_a_recording COMMAND umwelt_cli map ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(map.cli_not_a_recording PROPERTIES PASS_REGULAR_EXPRESSION "is not a recording")
  add_test(NAME map.cli_bogus_backend COMMAND umwelt_cli map ${sim_dir}/aerial --out ${sim_dir}/bogus-map)
  set_tests_properties(map.cli_bogus_backend PROPERTIES FIXTURES_REQUIRED sim_aerial
    ENVIRONMENT "${test_env};UMWELT_BACKEND=bogus" PASS_REGULAR_EXPRESSION "backend `bogus` is not one of")
  add_test(NAME map.cli_bad_size COMMAND umwelt_cli map ${sim_dir}/aerial --size 10,x,3)
  set_tests_properties(map.cli_bad_size PROPERTIES FIXTURES_REQUIRED sim_aerial PASS_REGULAR_EXPRESSION "--size `x`")
  # Issue 10 §3: a bad point costs that point (counted and printed), never its frame or the run.
  add_executable(umwelt_bad_recordings sim/bad_recordings.cpp)
  target_link_libraries(umwelt_bad_recordings PRIVATE umwelt_sim umwelt_io umwelt_warnings)
  set(bad_dir ${CMAKE_CURRENT_BINARY_DIR}/bad-recordings)
  add_test(NAME map.bad_recordings COMMAND umwelt_bad_recordings ${bad_dir})
  set_tests_properties(map.bad_recordings PROPERTIES FIXTURES_SETUP bad_recordings)
  set(map_ok "map: 3 frames, [1-9][0-9]+ rays, [1-9][0-9]+ voxel visits on [a-z]+ .*; ")
  foreach(case_want IN ITEMS
      "nan_origin0|0 rays dropped, [0-9]+ outside the ROI; 1 points dropped when read"
      "inf_origin1|0 rays dropped, [0-9]+ outside the ROI; 1 points dropped when read"
      "huge_origin0|1 rays dropped, [0-9]+ outside the ROI; 0 points dropped when read"
      "huge_origin1|1 rays dropped, [0-9]+ outside the ROI; 0 points dropped when read"
      "nan_xz|0 rays dropped, [0-9]+ outside the ROI; 2 points dropped when read"
      "empty_frame|0 rays dropped, [0-9]+ outside the ROI; 0 points dropped when read")
    string(REPLACE "|" ";" cw "${case_want}")
    list(GET cw 0 case)
    list(GET cw 1 want)
    add_test(NAME map.cli_${case} COMMAND umwelt_cli map ${bad_dir}/${case} --out ${bad_dir}/${case}-map --size 160,160,96)
    set_tests_properties(map.cli_${case} PROPERTIES FIXTURES_REQUIRED bad_recordings ENVIRONMENT "${test_env}"
      PASS_REGULAR_EXPRESSION "${map_ok}${want}.*picture: ")
  endforeach()
  add_test(NAME map.cli_frame_dir COMMAND umwelt_cli map ${bad_dir}/frame_dir --out ${bad_dir}/frame_dir-map)
  set_tests_properties(map.cli_frame_dir PROPERTIES FIXTURES_REQUIRED bad_recordings ENVIRONMENT "${test_env}"
    PASS_REGULAR_EXPRESSION "frame_dir/frames/000001.ply: frame 1 is not a regular file \\(a directory\\)")
endif()
# `umwelt info` on a label image of the trail recording (size and label ids) and on a broken image.
add_test(NAME sim.cli_info_label_image COMMAND umwelt_cli info ${sim_dir}/trail/images/000000_labels.png)
set_tests_properties(sim.cli_info_label_image PROPERTIES FIXTURES_REQUIRED sim_trail
  PASS_REGULAR_EXPRESSION "image 640 x 480, 1 channel, 8-bit\nvalues \\(label ids\\): [0-9]+:[0-9]+ [0-9]+:[0-9]+")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/not-an-image.png "PNG? no: text")
add_test(NAME sim.cli_info_bad_image COMMAND umwelt_cli info ${CMAKE_CURRENT_BINARY_DIR}/not-an-image.png)
set_tests_properties(sim.cli_info_bad_image PROPERTIES PASS_REGULAR_EXPRESSION "not an image OpenCV can read")

# Messages for bad input (issue 10, section 6).
include(${CMAKE_CURRENT_SOURCE_DIR}/cli_messages.cmake)

# What each shared library exports (nm -D): the API its headers mark UMWELT_API, no
# internals; libumwelt also the few internals tests/runtime calls (umwelt/export.hpp).
add_test(NAME package.exports_runtime COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:umwelt>
  "-DINTERNAL=^umwelt::(detail|ops::support)::" "-DALLOW=^umwelt::detail::(kernel_families|cpu::sgemm)"
  "-DREQUIRE=umwelt::Context::Context(,umwelt::ops::conv3d(,umwelt::nn::Network::run(,typeinfo for umwelt::Error"
  -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
add_test(NAME package.exports_onnx COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:umwelt_onnx>
  "-DINTERNAL=^umwelt::onnx::(decode|dtype_name|read_file)\\(|::detail::" "-DREQUIRE=umwelt::onnx::load_model("
  -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
add_test(NAME package.exports_io COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:umwelt_io>
  "-DINTERNAL=^umwelt::io::detail::" "-DREQUIRE=umwelt::io::read_point_cloud(,umwelt::io::RecordingWriter::finish("
  -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
add_test(NAME package.exports_voxnet COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:umwelt_voxnet>
  "-DINTERNAL=::detail::" "-DREQUIRE=umwelt::voxnet::Classifier::classify("
  -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
add_test(NAME package.exports_sim COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:umwelt_sim>
  "-DINTERNAL=^umwelt::sim::(render_camera|Camera|Appearance)|::detail::" "-DREQUIRE=umwelt::sim::AerialSim::scan("
  -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
if(TARGET umwelt_maps)
  add_test(NAME package.exports_maps COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:umwelt_maps>
    "-DINTERNAL=^umwelt::maps::VdbStore::Impl|::detail::" "-DREQUIRE=umwelt::maps::VoxelGrid::insert_scan("
    -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
  set_tests_properties(package.exports_maps PROPERTIES LABELS package)
endif()
set_tests_properties(package.exports_runtime package.exports_onnx package.exports_io package.exports_voxnet
                     package.exports_sim PROPERTIES LABELS package)

# The trail pipeline (pipelines/trail, issue 14): one file per part, tests/trail/*.cmake.
file(GLOB trail_test_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/trail/*.cmake)
foreach(part IN LISTS trail_test_parts)
  include(${part})
endforeach()
# Landing-zone detection (pipelines/lz, tools/lz_train.py): one file per part, tests/lz/*.cmake.
file(GLOB lz_test_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lz/*.cmake)
foreach(part IN LISTS lz_test_parts)
  include(${part})
endforeach()
