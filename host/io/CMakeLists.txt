# Host-side files: .npy arrays; point clouds (PLY, PCD, LAS); recordings (frames, poses, calibration).
add_library(umwelt_io STATIC npy.cpp point_cloud.cpp ply.cpp pcd.cpp las.cpp recording.cpp dem.cpp)
target_include_directories(umwelt_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(umwelt_io PUBLIC umwelt::umwelt PRIVATE umwelt_warnings)
# Recordings' JSON files (calibration.json, recording.json): Debian's nlohmann-json3-dev.
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(umwelt_io PRIVATE nlohmann_json::nlohmann_json)
# DEMs (GeoTIFF and any raster): GDAL, Debian's libgdal-dev.
find_package(GDAL REQUIRED)
target_link_libraries(umwelt_io PRIVATE GDAL::GDAL)
