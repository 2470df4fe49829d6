# The runtime library: backends, kernel registry, CPU kernels, and the embedded
# device code (SPIR-V compiled from shaders/, OpenCL C from kernels/).

# Kernel families and their entry points. Each entry is one SPIR-V module
# (shaders/<family>.comp compiled with -DUMW_ENTRY_<entry>) and one kernel
# function of that name in kernels/<family>.cl.
set(UMWELT_KERNEL_FAMILIES elementwise reduce scatter_add conv3d pool3d gemm softmax occupancy_input elevation grid
    raycast)
set(UMWELT_ENTRIES_elementwise fill copy unary binary)
set(UMWELT_ENTRIES_reduce reduce_blocks reduce_axis)
set(UMWELT_ENTRIES_scatter_add scatter_add)
set(UMWELT_ENTRIES_conv3d conv3d_direct conv3d_tiled)
set(UMWELT_ENTRIES_pool3d pool3d global_avgpool)
set(UMWELT_ENTRIES_gemm gemm_tiled gemm_small)
set(UMWELT_ENTRIES_softmax softmax softmax_wide)
set(UMWELT_ENTRIES_occupancy_input occupancy_input)
set(UMWELT_ENTRIES_elevation elevation_rays elevation_merge)
set(UMWELT_ENTRIES_grid grid_fill grid_read grid_write)
set(UMWELT_ENTRIES_raycast ray_count ray_mark ray_visits point_count scan_logodds)

set(shared_dir ${PROJECT_SOURCE_DIR}/kernels/shared)
file(GLOB shared_headers CONFIGURE_DEPENDS ${shared_dir}/*.h)
set(embed_entries "")
set(embed_deps ${shared_headers})

if(UMWELT_WITH_OPENCL)
  foreach(family IN LISTS UMWELT_KERNEL_FAMILIES)
    list(APPEND embed_entries "cl:${family}=${PROJECT_SOURCE_DIR}/kernels/${family}.cl")
    list(APPEND embed_deps ${PROJECT_SOURCE_DIR}/kernels/${family}.cl)
  endforeach()
endif()

if(UMWELT_WITH_VULKAN)
  set(spv_dir ${CMAKE_CURRENT_BINARY_DIR}/spirv)
  file(MAKE_DIRECTORY ${spv_dir})
  foreach(family IN LISTS UMWELT_KERNEL_FAMILIES)
    foreach(entry IN LISTS UMWELT_ENTRIES_${family})
      set(src ${PROJECT_SOURCE_DIR}/shaders/${family}.comp)
      set(spv ${spv_dir}/${entry}.spv)
      add_custom_command(
        OUTPUT ${spv}
        COMMAND ${GLSLANG_VALIDATOR} -V --quiet --target-env vulkan1.2 -DUMW_ENTRY_${entry}=1 -I${shared_dir}
                -o ${spv} ${src}
        COMMAND ${SPIRV_VAL} --target-env vulkan1.2 ${spv}
        DEPENDS ${src} ${shared_headers}
        COMMENT "glslang: ${family}.comp -> ${entry}.spv (validated)"
        VERBATIM)
      list(APPEND embed_entries "spv:${entry}=${spv}")
      list(APPEND embed_deps ${spv})
    endforeach()
  endforeach()
endif()

set(embedded_cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_files.cpp)
add_custom_command(
  OUTPUT ${embedded_cpp}
  COMMAND ${CMAKE_COMMAND} "-DOUT=${embedded_cpp}" "-DENTRIES=${embed_entries}" "-DINCLUDE_DIRS=${shared_dir}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
  DEPENDS ${embed_deps} ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
  COMMENT "Embedding device code"
  VERBATIM)

configure_file(include/umwelt/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/umwelt/version.hpp @ONLY)

add_library(umwelt SHARED
  src/backend_common.cpp
  src/cache.cpp
  src/context.cpp
  src/device.cpp
  src/ops.cpp
  src/registry.cpp
  src/tensor.cpp
  src/cpu/backend_cpu.cpp
  src/cpu/elementwise.cpp
  src/cpu/reduce.cpp
  src/cpu/scatter_add.cpp
  src/cpu/conv3d.cpp
  src/nn/graph.cpp
  src/nn/network.cpp
  src/nn/passes.cpp
  src/nn/registry.cpp
  src/nn/ops/avgpool.cpp
  src/nn/ops/batch_norm.cpp
  src/nn/ops/binary.cpp
  src/nn/ops/concat.cpp
  src/nn/ops/conv.cpp
  src/nn/ops/gemm.cpp
  src/nn/ops/global_avgpool.cpp
  src/nn/ops/maxpool.cpp
  src/nn/ops/softmax.cpp
  src/nn/ops/transpose.cpp
  src/nn/ops/unary.cpp
  src/cpu/pool3d.cpp
  src/cpu/gemm.cpp
  src/cpu/conv3d_tiled_generic.cpp
  src/cpu/softmax.cpp
  src/cpu/occupancy_input.cpp
  src/cpu/elevation.cpp
  src/ops_elevation.cpp
  src/cpu/grid.cpp
  src/ops_grid.cpp
  src/cpu/raycast.cpp
  src/ops_raycast.cpp
  ${embedded_cpp})
add_library(umwelt::umwelt ALIAS umwelt)
# Hidden by default: the ABI is what the public headers mark UMWELT_API (umwelt/export.hpp).
set_target_properties(umwelt PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(umwelt
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${shared_dir})
target_compile_features(umwelt PUBLIC cxx_std_20)
target_link_libraries(umwelt PRIVATE TBB::tbb Threads::Threads $<BUILD_INTERFACE:umwelt_warnings>)
target_compile_definitions(umwelt PRIVATE UMWELT_HAVE_OPENCL=$<BOOL:${UMWELT_WITH_OPENCL}>
                                          UMWELT_HAVE_VULKAN=$<BOOL:${UMWELT_WITH_VULKAN}>)

# Per-ISA micro-kernels (runtime dispatch in src/cpu/conv3d.cpp): one portable
# library that uses AVX-512 or AVX2 where the CPU has it.
# The elevation merge converts heights with a multiply and an add that must
# round separately, as on the devices.
set_source_files_properties(src/cpu/elevation.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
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
