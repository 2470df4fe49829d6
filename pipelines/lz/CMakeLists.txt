# Landing-zone detection (thesis ch. 4.4): umwelt::lz, the patch grids the networks and
# baselines see and the real-time area detector; the three baselines in baselines/.
# Public headers: include/umwelt/lz/.
if(NOT TARGET umwelt_maps)
  message(STATUS "umwelt: pipelines/lz needs pipelines/maps (OpenVDB): not built")
  return()
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dataset.cpp)
  add_library(umwelt_lz SHARED dataset.cpp detector.cpp)
  umwelt_component(umwelt_lz lz)
  target_link_libraries(umwelt_lz PUBLIC umwelt::umwelt umwelt_voxnet umwelt_maps umwelt_io
                                  PRIVATE umwelt_sim umwelt_warnings)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/baselines/CMakeLists.txt)
  add_subdirectory(baselines)
endif()
