# Training the landing-zone detectors (tools/lz_train.py, docs/LZ.md "Training"), CI-sized:
# `umwelt lz dataset` for a small training and validation set from the default seeds (no
# obstacle model in common), ten epochs of VoxNet with Adam (the `ci` profile), then
#  - lz.train_check: onnx.checker, the ONNX graph (NumPy) against PyTorch, the score files,
#    and that training learned: validation AUC >= 0.85 (chance is 0.5; the seeded run reaches
#    0.99, so CPU-dependent rounding in training cannot bring it near the bound);
#  - lz.trained_model.<backend>: the trained ONNX model run by umwelt against PyTorch.
if(NOT _py_torch_rc EQUAL 0 OR NOT TARGET umwelt_lz)
  return()
endif()
set(UMWELT_LZ_TRAIN_DIR ${CMAKE_BINARY_DIR}/lz-train)
add_test(NAME lz.train_ci COMMAND ${UMWELT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/lz_train.py all
         --umwelt $<TARGET_FILE:umwelt_cli> --out ${UMWELT_LZ_TRAIN_DIR} --profile ci --fresh)
set_tests_properties(lz.train_ci PROPERTIES FIXTURES_SETUP lz_trained TIMEOUT 600 LABELS "lz;peer"
                     ENVIRONMENT "${test_env}" FAIL_REGULAR_EXPRESSION "Traceback")
add_test(NAME lz.train_check COMMAND ${UMWELT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/lz_train.py check
         --out ${UMWELT_LZ_TRAIN_DIR}/models --min-auc 0.85)
set_tests_properties(lz.train_check PROPERTIES FIXTURES_REQUIRED lz_trained TIMEOUT 300 LABELS "lz;peer")

add_executable(umwelt_lz_trained_model_tests lz/trained_model_test.cpp)
target_link_libraries(umwelt_lz_trained_model_tests PRIVATE umwelt_test_support umwelt_voxnet umwelt_onnx umwelt_io
                                                            GTest::gtest_main)
target_compile_definitions(umwelt_lz_trained_model_tests PRIVATE UMWELT_LZ_MODEL_DIR="${UMWELT_LZ_TRAIN_DIR}/models")
foreach(backend IN LISTS compiled_backends)
  add_test(NAME lz.trained_model.${backend}
           COMMAND umwelt_lz_trained_model_tests --gtest_filter=*/${backend}_*:*/${backend})
  set_tests_properties(lz.trained_model.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600
                       FIXTURES_REQUIRED lz_trained LABELS "lz;peer")
endforeach()
