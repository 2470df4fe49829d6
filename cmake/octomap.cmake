# OctoMap (Debian liboctomap-dev) as the reference peer of ray casting, for tests
# and benchmarks. Defines the interface target umwelt_octomap: it links OctoMap and
# sets UMWELT_HAVE_OCTOMAP=1 when found, and only UMWELT_HAVE_OCTOMAP=0 when not,
# so its users build either way and say at run time that the peer is missing
# (fatal under UMWELT_REQUIRE_PEERS=1).
include_guard(GLOBAL)
find_package(octomap QUIET)
add_library(umwelt_octomap INTERFACE)
if(octomap_FOUND)
  target_include_directories(umwelt_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(umwelt_octomap INTERFACE ${OCTOMAP_LIBRARIES})
  target_compile_definitions(umwelt_octomap INTERFACE UMWELT_HAVE_OCTOMAP=1)
  message(STATUS "umwelt: OctoMap ${octomap_VERSION} found: the ray-casting peers are built")
else()
  target_compile_definitions(umwelt_octomap INTERFACE UMWELT_HAVE_OCTOMAP=0)
  message(STATUS "umwelt: OctoMap not found (install liboctomap-dev): the ray-casting peers are skipped")
endif()
