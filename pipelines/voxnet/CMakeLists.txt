# VoxNet classification of occupancy patches (thesis ch. 4).
add_library(umwelt_voxnet STATIC classifier.cpp)
target_include_directories(umwelt_voxnet PUBLIC ${PROJECT_SOURCE_DIR}/pipelines)
target_link_libraries(umwelt_voxnet PUBLIC umwelt::umwelt PRIVATE umwelt_warnings)
set_target_properties(umwelt_voxnet PROPERTIES POSITION_INDEPENDENT_CODE ON)
