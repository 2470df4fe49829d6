# VoxNet classification of occupancy patches (thesis ch. 4).
add_library(umwelt_voxnet STATIC classifier.cpp)
target_include_directories(umwelt_voxnet PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(umwelt_voxnet PUBLIC umwelt::umwelt PRIVATE umwelt_warnings)
set_target_properties(umwelt_voxnet PROPERTIES POSITION_INDEPENDENT_CODE ON)
