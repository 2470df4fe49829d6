# The baselines of thesis 4.4.2 and the ROC/AUC evaluation (pipelines/lz/baselines),
# on small generated datasets (tests/lz/baselines_test.cpp): a few seconds.
if(TARGET umwelt_lz_baselines)
  find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)  # the ROC picture is read back
  add_executable(umwelt_lz_baselines_tests lz/baselines_test.cpp)
  target_link_libraries(umwelt_lz_baselines_tests PRIVATE umwelt_lz_baselines umwelt_io opencv_core opencv_imgcodecs
                                                          GTest::gtest_main umwelt_warnings)
  target_include_directories(umwelt_lz_baselines_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(umwelt_lz_baselines_tests PRIVATE
                             UMWELT_LZ_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/lz-baselines-scratch")
  add_test(NAME lz.baselines COMMAND umwelt_lz_baselines_tests)
  set_tests_properties(lz.baselines PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 120 LABELS lz)
endif()
