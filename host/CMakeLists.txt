add_subdirectory(onnx)
add_subdirectory(io)
add_subdirectory(sim)

# The `umwelt` command line.
add_executable(umwelt_cli umwelt_main.cpp commands/devices.cpp commands/demo.cpp commands/infer.cpp commands/bench.cpp
  commands/options.cpp commands/batch_memory.cpp)
set_target_properties(umwelt_cli PROPERTIES OUTPUT_NAME umwelt)
target_include_directories(umwelt_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(umwelt_cli PRIVATE umwelt::umwelt umwelt_onnx umwelt_io umwelt_warnings)
# Installed, it finds the libraries next to it (bin/../lib) without LD_LIBRARY_PATH.
set_target_properties(umwelt_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS umwelt_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# `umwelt info FILE`: point-cloud files, DEMs (host/io), images (OpenCV).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_sources(umwelt_cli PRIVATE commands/info.cpp)
target_link_libraries(umwelt_cli PRIVATE opencv_core opencv_imgcodecs)
target_include_directories(umwelt_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# `umwelt simulate aerial|lz`: the scene/sensor simulator (host/sim).
target_sources(umwelt_cli PRIVATE commands/simulate.cpp)
target_link_libraries(umwelt_cli PRIVATE umwelt_sim)
# `umwelt segment MODEL IMAGE`: a segmentation network on a camera image (pictures through host/sim).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_sources(umwelt_cli PRIVATE commands/segment.cpp)
target_link_libraries(umwelt_cli PRIVATE opencv_imgproc)
# `umwelt map RECORDING`: rays of a recording into a scrolling VoxelGrid + VDB store (pipelines/maps).
if(TARGET umwelt_maps)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
  target_sources(umwelt_cli PRIVATE commands/map.cpp)
  target_link_libraries(umwelt_cli PRIVATE umwelt_maps opencv_imgproc)
  target_compile_definitions(umwelt_cli PRIVATE UMWELT_HAVE_MAPS=1)
  # `umwelt lz ...`: landing-zone datasets, baselines, evaluation (pipelines/lz).
  target_sources(umwelt_cli PRIVATE commands/lz.cpp commands/map_lz.cpp)
  target_link_libraries(umwelt_cli PRIVATE umwelt_lz)
  # `umwelt map trail` and `umwelt drive trail`: the semantic trail map and planner (pipelines/trail).
  target_sources(umwelt_cli PRIVATE commands/trail.cpp)
  target_link_libraries(umwelt_cli PRIVATE umwelt_trail)
endif()
# `umwelt lz baselines` and `umwelt lz evaluate`: the baselines of thesis 4.4.2 and the ROC/AUC evaluation.
if(TARGET umwelt_lz_baselines)
  target_sources(umwelt_cli PRIVATE commands/lz_evaluate.cpp)
  target_link_libraries(umwelt_cli PRIVATE umwelt_lz_baselines)
  target_compile_definitions(umwelt_cli PRIVATE UMWELT_HAVE_LZ_BASELINES=1)  # for the `lz` dispatcher
endif()
