# The runtime library: backends, kernel registry, CPU kernels, and the embedded
# device code (SPIR-V compiled from shaders/, OpenCL C from kernels/).

configure_file(include/umwelt/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/umwelt/version.hpp @ONLY)

add_library(umwelt SHARED
  src/backend_common.cpp
  src/cache.cpp
  src/cgroup.cpp
  src/context.cpp
  src/device.cpp
  src/file.cpp
  src/grid.cpp
  src/ops.cpp
  src/registry.cpp
  src/tensor.cpp
  src/cpu/backend_cpu.cpp
  src/nn/graph.cpp
  src/nn/network.cpp
  src/nn/passes.cpp
  src/nn/registry.cpp
  src/nn/ops/batch_norm.cpp
  src/nn/ops/binary.cpp
  src/nn/ops/concat.cpp
  src/nn/ops/conv.cpp
  src/nn/ops/conv_transpose.cpp
  src/nn/ops/gemm.cpp
  src/nn/ops/global_avgpool.cpp
  src/nn/ops/lrn.cpp
  src/nn/ops/pad.cpp
  src/nn/ops/pool.cpp
  src/nn/ops/resize.cpp
  src/nn/ops/reduce.cpp
  src/nn/ops/softmax.cpp
  src/nn/ops/slice.cpp
  src/nn/ops/transpose.cpp
  src/nn/ops/unary.cpp
  src/nn/ops/unpool.cpp)
add_library(umwelt::umwelt ALIAS umwelt)
# Hidden by default: the ABI is what the public headers mark UMWELT_API (umwelt/export.hpp).
set_target_properties(umwelt PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(umwelt
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(umwelt PUBLIC cxx_std_20)
target_link_libraries(umwelt PRIVATE TBB::tbb Threads::Threads $<BUILD_INTERFACE:umwelt_warnings>)
target_compile_definitions(umwelt PRIVATE UMWELT_HAVE_OPENCL=$<BOOL:${UMWELT_WITH_OPENCL}>
                                          UMWELT_HAVE_VULKAN=$<BOOL:${UMWELT_WITH_VULKAN}>)

# Kernel families (cmake/umwelt_families.cmake): one declaration each, from
# which the build generates the registry, the GLSL parameter blocks, the SPIR-V
# rules and the embedded OpenCL sources, and adds src/cpu/<family>.cpp and
# src/ops_<family>.cpp. Each entry: its parameter struct and its buffers in order.
include(${PROJECT_SOURCE_DIR}/cmake/umwelt_families.cmake)
umwelt_add_family(elementwise
  ENTRY fill PARAMS FillParams BUFFERS out
  ENTRY copy PARAMS CopyParams BUFFERS in out
  ENTRY unary PARAMS ElementwiseParams BUFFERS out a
  ENTRY binary PARAMS ElementwiseParams BUFFERS out a b)
umwelt_add_family(reduce
  ENTRY reduce_blocks PARAMS ReduceBlocksParams BUFFERS in_val in_idx out_val out_idx
  ENTRY reduce_axis PARAMS ReduceAxisParams BUFFERS in out_val out_idx)
umwelt_add_family(scatter_add ENTRY scatter_add PARAMS ScatterAddParams BUFFERS idx val grid dropped)
umwelt_add_family(conv3d SOURCES src/cpu/conv3d_tiled_generic.cpp
  ENTRY conv3d_direct PARAMS Conv3dParams BUFFERS in w bias out
  ENTRY conv3d_tiled PARAMS Conv3dParams BUFFERS in w bias out)
umwelt_add_family(conv_transpose ENTRY conv_transpose PARAMS ConvTransposeParams BUFFERS in w bias out)
umwelt_add_family(pool3d
  ENTRY pool3d PARAMS Pool3dParams BUFFERS in out
  ENTRY global_avgpool PARAMS GlobalPoolParams BUFFERS in out)
umwelt_add_family(unpool
  ENTRY maxpool_indices PARAMS MaxPoolIndicesParams BUFFERS in out idx
  ENTRY unpool_claim PARAMS UnpoolParams BUFFERS idx claim
  ENTRY unpool_gather PARAMS UnpoolParams BUFFERS in out)
umwelt_add_family(gemm
  ENTRY gemm_tiled PARAMS GemmParams BUFFERS a b c out
  ENTRY gemm_small PARAMS GemmParams BUFFERS a b c out)
umwelt_add_family(softmax
  ENTRY softmax PARAMS SoftmaxParams BUFFERS in out
  ENTRY softmax_wide PARAMS SoftmaxParams BUFFERS in out)
umwelt_add_family(resize ENTRY resize PARAMS ResizeParams BUFFERS in out)
umwelt_add_family(lrn ENTRY lrn PARAMS LrnParams BUFFERS in out)
umwelt_add_family(occupancy_input ENTRY occupancy_input PARAMS ElementwiseParams BUFFERS out grid passes)
umwelt_add_family(elevation INT64
  ENTRY elevation_rays PARAMS ElevationRaysParams BUFFERS pts org scan stats
  ENTRY elevation_merge PARAMS ElevationMergeParams BUFFERS scan min max)
umwelt_add_family(grid
  ENTRY grid_fill PARAMS GridBoxParams BUFFERS grid
  ENTRY grid_read PARAMS GridBoxParams BUFFERS grid dense
  ENTRY grid_write PARAMS GridBoxParams BUFFERS grid dense)
umwelt_add_family(raycast INT64
  ENTRY ray_count PARAMS RayParams BUFFERS pts org a b stats
  ENTRY ray_mark PARAMS RayParams BUFFERS pts org a b stats
  ENTRY ray_visits PARAMS RayParams BUFFERS pts org a b stats
  ENTRY point_count PARAMS RayParams BUFFERS pts a stats
  ENTRY scan_logodds PARAMS ScanLogoddsParams BUFFERS marks touched stats logodds)
umwelt_add_family(image ENTRY image_input PARAMS ImageInputParams BUFFERS src out)
umwelt_add_family(label INT64
  ENTRY label_blocks PARAMS LabelBlocksParams BUFFERS maxz cam
  ENTRY label_project PARAMS LabelProjectParams BUFFERS maxz pix cam frame stats
  ENTRY label_project_ids PARAMS LabelProjectParams BUFFERS maxz pix cam frame stats
  ENTRY label_merge PARAMS LabelMergeParams BUFFERS frame sums counts labels)
umwelt_build_families(umwelt)

# Per-ISA micro-kernels (runtime dispatch in src/cpu/conv3d.cpp): one portable
# library that uses AVX-512 or AVX2 where the CPU has it.
# The elevation merge converts heights with a multiply and an add that must
# round separately, as on the devices.
set_source_files_properties(src/cpu/elevation.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# So do the label family's ray end points and merge (docs/LABELS.md).
set_source_files_properties(src/cpu/label.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_source_files_properties(src/cpu/conv3d_tiled_generic.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  target_sources(umwelt PRIVATE src/cpu/conv3d_tiled_avx512.cpp src/cpu/conv3d_tiled_avx2.cpp)
  set_source_files_properties(src/cpu/conv3d_tiled_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mfma;-ffp-contract=fast")
  set_source_files_properties(src/cpu/conv3d_tiled_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
endif()

if(UMWELT_WITH_OPENCL)
  target_sources(umwelt PRIVATE src/opencl/backend_opencl.cpp)
  target_link_libraries(umwelt PRIVATE OpenCL::OpenCL)
endif()
if(UMWELT_WITH_VULKAN)
  target_sources(umwelt PRIVATE src/vulkan/backend_vulkan.cpp)
  target_link_libraries(umwelt PRIVATE Vulkan::Vulkan)
endif()

install(TARGETS umwelt EXPORT umweltTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/umwelt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/umwelt/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/umwelt)
