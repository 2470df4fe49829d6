# Host-side array files: .npy.
add_library(umwelt_io STATIC npy.cpp)
target_include_directories(umwelt_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(umwelt_io PUBLIC umwelt::umwelt PRIVATE umwelt_warnings)
