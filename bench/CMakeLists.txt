# Google Benchmark programs; each runs its peer in the same process and prints ratios.
find_package(benchmark REQUIRED)
add_executable(umwelt_bench_kernels kernels_bench.cpp)
target_link_libraries(umwelt_bench_kernels PRIVATE umwelt::umwelt benchmark::benchmark umwelt_warnings)

# conv3d per layer of VoxNet/LZ1/LZ2 against libtorch (when found) and the FMA peak.
include(${PROJECT_SOURCE_DIR}/cmake/libtorch.cmake)
add_executable(umwelt_bench_conv3d conv3d_bench.cpp)
target_link_libraries(umwelt_bench_conv3d PRIVATE umwelt::umwelt benchmark::benchmark umwelt_libtorch umwelt_warnings)

# GEMM peers: OpenBLAS is loaded at run time (dlopen); Eigen, when found, runs one thread.
find_package(Eigen3 3.3 NO_MODULE QUIET)
target_link_libraries(umwelt_bench_kernels PRIVATE ${CMAKE_DL_LIBS})
if(TARGET Eigen3::Eigen)
  target_link_libraries(umwelt_bench_kernels PRIVATE Eigen3::Eigen)
  target_compile_definitions(umwelt_bench_kernels PRIVATE UMWELT_BENCH_EIGEN=1)
endif()
add_executable(umwelt_bench_layers layers_bench.cpp)
target_link_libraries(umwelt_bench_layers PRIVATE umwelt::umwelt benchmark::benchmark umwelt_warnings)

# VoxNet / LZ1 / LZ2 end to end against PyTorch (tools/bench_torch.py, run as a child process).
if(TARGET umwelt_voxnet_models)
  add_executable(umwelt_bench_networks networks_bench.cpp)
  target_link_libraries(umwelt_bench_networks PRIVATE umwelt::umwelt umwelt_voxnet umwelt_onnx benchmark::benchmark
                                                      umwelt_warnings)
  target_compile_definitions(umwelt_bench_networks PRIVATE UMWELT_VOXNET_DIR="${CMAKE_BINARY_DIR}/voxnet"
                             UMWELT_PYTHON="${UMWELT_PYTHON}" UMWELT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(umwelt_bench_networks umwelt_voxnet_models)
endif()

# Point-cloud readers (host/io) against a plain fread of the same ~100 MB files.
add_executable(umwelt_bench_io io_bench.cpp)
target_link_libraries(umwelt_bench_io PRIVATE umwelt_io benchmark::benchmark umwelt_warnings)

# Scrolling the 400^3 counter grid (pipelines/maps) against memset of the slab bytes.
if(TARGET umwelt_maps)
  add_executable(umwelt_bench_maps maps_bench.cpp)
  target_link_libraries(umwelt_bench_maps PRIVATE umwelt_maps umwelt::umwelt benchmark::benchmark umwelt_warnings)
endif()

# Ray casting into the 400^3 ROI against OctoMap (when found) and a plain one-thread loop.
include(${PROJECT_SOURCE_DIR}/cmake/octomap.cmake)
add_executable(umwelt_bench_raycast raycast_bench.cpp)
target_link_libraries(umwelt_bench_raycast PRIVATE umwelt::umwelt benchmark::benchmark umwelt_octomap umwelt_warnings)
# Label projection (issue 14) per backend against a plain one-thread loop.
add_executable(umwelt_bench_label_projection label_projection_bench.cpp)
target_link_libraries(umwelt_bench_label_projection PRIVATE umwelt::umwelt benchmark::benchmark umwelt_warnings)
# A frame loop (upload a scan, ray_count, download the stats): blocking against overlapped transfers.
add_executable(umwelt_bench_frame_loop frame_loop_bench.cpp)
target_link_libraries(umwelt_bench_frame_loop PRIVATE umwelt::umwelt benchmark::benchmark umwelt_warnings)
# The scene/sensor simulator (host/sim): an aerial scan against a plain mt19937 loop and the PLY writer.
add_executable(umwelt_bench_sim sim_bench.cpp)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_link_libraries(umwelt_bench_sim PRIVATE umwelt_sim opencv_core opencv_imgcodecs benchmark::benchmark umwelt_warnings)
target_include_directories(umwelt_bench_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The real-time landing-zone detector (pipelines/lz) per backend against PyTorch and ONNX Runtime
# (optional: bench/setup-peers) at batch 100.
if(TARGET umwelt_lz AND TARGET umwelt_voxnet_models)
  add_executable(umwelt_bench_lz lz_bench.cpp)
  target_link_libraries(umwelt_bench_lz PRIVATE umwelt::umwelt umwelt_lz umwelt_onnx umwelt_warnings)
  target_compile_definitions(umwelt_bench_lz PRIVATE UMWELT_VOXNET_DIR="${CMAKE_BINARY_DIR}/voxnet"
                             UMWELT_PYTHON="${UMWELT_PYTHON}" UMWELT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             UMWELT_BENCH_VENV="${CMAKE_BINARY_DIR}/bench-venv")
  add_dependencies(umwelt_bench_lz umwelt_voxnet_models)
endif()

# The 2D segmentation networks (tools/segnets.py) per backend against PyTorch, ONNX Runtime
# (optional: bench/setup-peers) and OpenCV DNN.
if(TARGET umwelt_segnets_models)
  find_package(OpenCV REQUIRED COMPONENTS core dnn)
  add_executable(umwelt_bench_segnets segnets_bench.cpp)
  target_link_libraries(umwelt_bench_segnets PRIVATE umwelt::umwelt umwelt_onnx opencv_core opencv_dnn umwelt_warnings)
  target_include_directories(umwelt_bench_segnets SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(umwelt_bench_segnets PRIVATE UMWELT_SEGNETS_DIR="${CMAKE_BINARY_DIR}/segnets"
                             UMWELT_PYTHON="${UMWELT_PYTHON}" UMWELT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             UMWELT_BENCH_VENV="${CMAKE_BINARY_DIR}/bench-venv")
  add_dependencies(umwelt_bench_segnets umwelt_segnets_models)
endif()

# The reactive arc planner (pipelines/trail) over a 400 x 400 label map against a plain loop.
if(TARGET umwelt_trail)
  add_executable(umwelt_bench_trail_planner trail_planner_bench.cpp)
  target_link_libraries(umwelt_bench_trail_planner PRIVATE umwelt_trail umwelt::umwelt benchmark::benchmark umwelt_warnings)
endif()

# The trail pipeline (pipelines/trail) per frame and step on each backend, oracle labels and dark-fcn.
if(TARGET umwelt_trail AND TARGET umwelt_segnets_models)
  add_executable(umwelt_bench_trail trail_bench.cpp)
  target_link_libraries(umwelt_bench_trail PRIVATE umwelt::umwelt umwelt_onnx umwelt_sim umwelt_trail umwelt_warnings)
  target_compile_definitions(umwelt_bench_trail PRIVATE UMWELT_SEGNETS_DIR="${CMAKE_BINARY_DIR}/segnets")
  add_dependencies(umwelt_bench_trail umwelt_segnets_models)
endif()
