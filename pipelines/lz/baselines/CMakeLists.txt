# The three baselines of thesis 4.4.2 (robust plane fit, random forest on the raw
# voxels, bag of words of point features) and the ROC/AUC evaluation of every
# method's scores (docs/LZ.md): umwelt::lz_baselines. OpenCV (ml for the forests,
# core for k-means, imgproc/imgcodecs for the ROC picture) stays private.
find_package(OpenCV QUIET COMPONENTS core ml imgproc imgcodecs)
if(NOT OpenCV_FOUND)
  message(STATUS "umwelt: OpenCV's ml module not found: pipelines/lz/baselines is not built")
  return()
endif()
add_library(umwelt_lz_baselines SHARED dataset.cpp geometry.cpp plane_fit.cpp forest.cpp bag_of_words.cpp
                                       evaluation.cpp roc_picture.cpp)
umwelt_component(umwelt_lz_baselines lz_baselines)
# The 3x3 eigen-decompositions of the point features (header-only Eigen, Debian libeigen3-dev).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_include_directories(umwelt_lz_baselines SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(umwelt_lz_baselines PUBLIC umwelt::umwelt
                      PRIVATE umwelt_io Eigen3::Eigen opencv_core opencv_ml opencv_imgproc opencv_imgcodecs umwelt_warnings)
