# VoxNet classification of occupancy patches (thesis ch. 4): umwelt::voxnet;
# public header: include/umwelt/voxnet/classifier.hpp.
add_library(umwelt_voxnet SHARED classifier.cpp)
umwelt_component(umwelt_voxnet voxnet)
target_link_libraries(umwelt_voxnet PUBLIC umwelt::umwelt PRIVATE umwelt_warnings)
