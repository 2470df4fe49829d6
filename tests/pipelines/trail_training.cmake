# Training the trail segmentation networks (tools/trail_train.py, docs/SEGMENTATION.md
# "Training on simulated trails"), CI-sized: `umwelt simulate trail` for six training and
# two validation seeds, dark-fcn at 128 x 128 for 100 Adam steps (the `ci` profile), then
#  - trail.train_check: onnx.checker, the input-convention metadata, and that training learned
#    (thresholds: docs/SEGMENTATION.md, "CI thresholds");
#  - trail.trained_model.<backend>: ops::image_input by the metadata against PyTorch's input,
#    and the exported network on umwelt against PyTorch's logits.
# Included from tests/CMakeLists.txt where torch, onnx and numpy import.
set(UMWELT_TRAIL_TRAIN_DIR ${CMAKE_BINARY_DIR}/trail-train)
add_test(NAME trail.train_ci COMMAND ${UMWELT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/trail_train.py all
         --umwelt $<TARGET_FILE:umwelt_cli> --out ${UMWELT_TRAIL_TRAIN_DIR} --profile ci --fresh)
set_tests_properties(trail.train_ci PROPERTIES FIXTURES_SETUP trail_trained TIMEOUT 600 LABELS "pipelines;peer"
                     ENVIRONMENT "${test_env}" FAIL_REGULAR_EXPRESSION "Traceback")
add_test(NAME trail.train_check COMMAND ${UMWELT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/trail_train.py check
         --out ${UMWELT_TRAIL_TRAIN_DIR}/models --min-miou 0.30 --min-accuracy 0.72 --margin 0.20
         --min-over-mode 0.05)
set_tests_properties(trail.train_check PROPERTIES FIXTURES_REQUIRED trail_trained TIMEOUT 300 LABELS "pipelines;peer")

find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)  # the test reads the reference PNGs
add_executable(umwelt_trail_trained_model_tests pipelines/trail_trained_model_test.cpp)
target_link_libraries(umwelt_trail_trained_model_tests PRIVATE umwelt_test_support umwelt_onnx umwelt_io
                                                               opencv_core opencv_imgcodecs GTest::gtest_main)
target_include_directories(umwelt_trail_trained_model_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(umwelt_trail_trained_model_tests PRIVATE
                           UMWELT_TRAIL_MODEL_DIR="${UMWELT_TRAIL_TRAIN_DIR}/models")
foreach(backend IN LISTS compiled_backends)
  add_test(NAME trail.trained_model.${backend}
           COMMAND umwelt_trail_trained_model_tests --gtest_filter=*/${backend}_*:*/${backend})
  set_tests_properties(trail.trained_model.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600
                       FIXTURES_REQUIRED trail_trained LABELS "pipelines;peer")
endforeach()

# The closed loop with the trained network: 1 s of `umwelt drive trail` segmenting every
# camera image with the CI model (named trail.train* so that the builds that skip the
# training, .ci/run, skip it too) (its 128 x 128 input, made from the 640 x 480 frame by the
# metadata's convention).
if(TARGET umwelt_trail)
  add_test(NAME trail.trained_drive COMMAND umwelt_cli drive trail --seed 4 --seconds 1 --backend cpu
           --model ${UMWELT_TRAIL_TRAIN_DIR}/models/darkfcn.onnx --out ${CMAKE_CURRENT_BINARY_DIR}/trail-cli/drive-model)
  set_tests_properties(trail.trained_drive PROPERTIES ENVIRONMENT "${test_env}" FIXTURES_REQUIRED trail_trained
    LABELS "pipelines;peer" PASS_REGULAR_EXPRESSION "labels from .*darkfcn.onnx.*seed 4: [0-9.]+ m driven.*segmentation [0-9.]+")
endif()
