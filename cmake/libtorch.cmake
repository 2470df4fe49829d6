# libtorch (Debian libtorch-dev) as a reference peer for tests and benchmarks.
# Defines the interface target umwelt_libtorch: it links libtorch and sets
# UMWELT_HAVE_LIBTORCH=1 when found, and only sets UMWELT_HAVE_LIBTORCH=0 when not,
# so its users build either way and say at run time that the peer is missing.
include_guard(GLOBAL)
# Included from tests/ and bench/: the imported targets must be visible in both.
set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL ON)
find_package(Torch QUIET)
unset(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL)
add_library(umwelt_libtorch INTERFACE)
if(Torch_FOUND AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND Torch_VERSION VERSION_LESS 2.0)
  # libtorch 1.13's headers (Debian 12) do not compile as C++20 under clang: c10::IValue is
  # incomplete where std::vector<IValue> needs it. The gcc build carries the libtorch peers.
  message(STATUS "umwelt: libtorch ${Torch_VERSION} does not compile as C++20 with clang: the libtorch peers are skipped")
  set(Torch_FOUND OFF)
endif()
if(Torch_FOUND)
  target_link_libraries(umwelt_libtorch INTERFACE ${TORCH_LIBRARIES})
  target_compile_definitions(umwelt_libtorch INTERFACE UMWELT_HAVE_LIBTORCH=1)
  message(STATUS "umwelt: libtorch ${Torch_VERSION} found: the libtorch peers are built")
else()
  target_compile_definitions(umwelt_libtorch INTERFACE UMWELT_HAVE_LIBTORCH=0)
  message(STATUS "umwelt: libtorch not found (install libtorch-dev): the libtorch peers are skipped")
endif()
