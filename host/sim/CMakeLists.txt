# The scene/sensor simulator (umwelt::sim): analytic scenes, lidar pulse model,
# the aerial and landing-zone scenarios, their JSON configs and label pictures.
# Host C++ only: it links umwelt_io (point clouds, recordings) and OpenCV's
# core/imgproc/imgcodecs for the PNG pictures, nothing of the device runtime.
# Public headers: include/umwelt/sim/.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3 REQUIRED)
add_library(umwelt_sim SHARED geometry.cpp scene.cpp aerial.cpp lz.cpp trail.cpp scout.cpp camera.cpp config.cpp picture.cpp)
umwelt_component(umwelt_sim sim)
target_link_libraries(umwelt_sim PUBLIC umwelt_io PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc
                                                         opencv_imgcodecs umwelt_warnings)
target_include_directories(umwelt_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
