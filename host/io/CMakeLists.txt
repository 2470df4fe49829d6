# Host-side files (umwelt::io): .npy arrays; point clouds (PLY, PCD, LAS); recordings
# (frames, poses, calibration); DEMs. Public headers: include/umwelt/io/.
add_library(umwelt_io SHARED npy.cpp point_cloud.cpp ply.cpp pcd.cpp las.cpp recording.cpp dem.cpp)
umwelt_component(umwelt_io io)
target_link_libraries(umwelt_io PUBLIC umwelt::umwelt PRIVATE umwelt_warnings)
# Recordings' JSON files (calibration.json, recording.json): Debian's nlohmann-json3-dev.
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(umwelt_io PRIVATE nlohmann_json::nlohmann_json)
# DEMs (GeoTIFF and any raster): GDAL, Debian's libgdal-dev.
find_package(GDAL REQUIRED)
target_link_libraries(umwelt_io PRIVATE GDAL::GDAL)
