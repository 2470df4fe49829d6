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
  set_tests_properties(lz.baselines PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 120 LABELS lz
                       FIXTURES_SETUP lz_toy_datasets)
  # The commands on the suite's toy datasets: scores files, then the ROC picture and AUC table.
  set(lz_toy ${CMAKE_CURRENT_BINARY_DIR}/lz-baselines-scratch)
  add_test(NAME lz.cli_baselines COMMAND umwelt_cli lz baselines --train ${lz_toy}/toy-train
           --validation ${lz_toy}/toy-validation --out ${lz_toy}/cli-eval --methods plane,forest)
  set_tests_properties(lz.cli_baselines PROPERTIES FIXTURES_REQUIRED lz_toy_datasets FIXTURES_SETUP lz_cli_scores
    ENVIRONMENT "${test_env}" LABELS lz
    PASS_REGULAR_EXPRESSION "60 training, 40 validation.*\nplane +[0-9.]+ +[0-9.]+ +[01]\\.[0-9]+ +[^\n]*plane\\.scores\\.csv\nforest ")
  add_test(NAME lz.cli_evaluate COMMAND umwelt_cli lz evaluate ${lz_toy}/cli-eval)
  set_tests_properties(lz.cli_evaluate PROPERTIES FIXTURES_REQUIRED lz_cli_scores ENVIRONMENT "${test_env}" LABELS lz
    PASS_REGULAR_EXPRESSION "plane +40 +20 +[01]\\.[0-9]+ +0\\.510, 0\\.500\nforest +40 +20 .*roc: [^\n]*cli-eval/roc.png")
  add_test(NAME lz.cli_baselines_bad_method COMMAND umwelt_cli lz baselines --train ${lz_toy}/toy-train
           --validation ${lz_toy}/toy-validation --out ${lz_toy}/cli-bad --methods plane,svm)
  set_tests_properties(lz.cli_baselines_bad_method PROPERTIES FIXTURES_REQUIRED lz_toy_datasets LABELS lz
    PASS_REGULAR_EXPRESSION "unknown baseline `svm` \\(plane, forest or bow\\)")
endif()
# What libumwelt_lz_baselines exports: its UMWELT_API, not the geometry helpers (detail).
if(TARGET umwelt_lz_baselines)
  add_test(NAME package.exports_lz_baselines COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM}
    -DLIB=$<TARGET_FILE:umwelt_lz_baselines> "-DINTERNAL=::detail::"
    "-DREQUIRE=umwelt::lz_baselines::auc(,umwelt::lz_baselines::read_dataset(,umwelt::lz_baselines::Forest::load("
    -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
  set_tests_properties(package.exports_lz_baselines PROPERTIES LABELS package)
endif()
