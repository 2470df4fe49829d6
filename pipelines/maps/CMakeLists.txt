# Maps (thesis 3.3.4, 4.3.1): the dense scrolling VoxelGrid and the OpenVDB
# store beyond it. OpenVDB (Debian libopenvdb-dev) is found directly: its
# FindOpenVDB module brings its own FindTBB, which clashes with oneTBB's config.
find_path(UMWELT_OPENVDB_INCLUDE_DIR openvdb/openvdb.h)
find_library(UMWELT_OPENVDB_LIBRARY openvdb)
if(NOT UMWELT_OPENVDB_INCLUDE_DIR OR NOT UMWELT_OPENVDB_LIBRARY)
  if("$ENV{UMWELT_REQUIRE_PEERS}" STREQUAL "1")
    message(FATAL_ERROR "UMWELT_REQUIRE_PEERS=1 but OpenVDB was not found (install libopenvdb-dev)")
  endif()
  message(STATUS "umwelt: OpenVDB not found: pipelines/maps (umwelt_maps) is not built")
  return()
endif()
# OpenVDB's headers use Imath's half (Debian builds it with Imath 3).
find_package(Imath CONFIG QUIET)
# umwelt::maps; public headers: include/umwelt/maps/.
add_library(umwelt_maps SHARED voxel_box.cpp voxel_grid.cpp elevation_map.cpp vdb_store.cpp mapper.cpp)
umwelt_component(umwelt_maps maps)
# OpenVDB's headers stay inside vdb_store.cpp; only the library is linked.
target_include_directories(umwelt_maps SYSTEM PRIVATE ${UMWELT_OPENVDB_INCLUDE_DIR})
target_link_libraries(umwelt_maps PUBLIC umwelt::umwelt PRIVATE ${UMWELT_OPENVDB_LIBRARY} TBB::tbb umwelt_warnings)
if(TARGET Imath::Imath)
  target_link_libraries(umwelt_maps PRIVATE Imath::Imath)
endif()
