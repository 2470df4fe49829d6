# The thesis systems, composed from the runtime's public API.
add_subdirectory(voxnet)
add_subdirectory(maps)
add_subdirectory(lz)
add_subdirectory(trail)
