# The decoupled 2.5-D semantic trail map of thesis 5.3: umwelt::trail, the semantic
# elevation map (label projection onto the scrolling elevation map), the FCN
# segmenter, the reactive arc planner and the frame-driven pipeline.
# Public headers: include/umwelt/trail/.
if(NOT TARGET umwelt_maps)
  message(STATUS "umwelt: pipelines/trail needs pipelines/maps (OpenVDB): not built")
  return()
endif()
add_library(umwelt_trail SHARED semantic_map.cpp segmenter.cpp planner.cpp pipeline.cpp)
umwelt_component(umwelt_trail trail)
target_link_libraries(umwelt_trail PUBLIC umwelt::umwelt umwelt_maps PRIVATE umwelt_sim umwelt_warnings)
