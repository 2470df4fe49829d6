# The 2D segmentation networks (tools/segnets.py: ENet, dark-fcn, cnns-fcn, ScoutNet)
# as ONNX with PyTorch references, generated into the build tree, each model run
# against PyTorch (segnets.<model>.<backend>). UMWELT_SEGNETS picks the models (CI's
# sanitized and cpu-only builds take a subset to keep to time); every one runs on
# cpu, and those of UMWELT_SEGNETS_DEVICE on the device backends too: each network
# at one size (lavapipe takes ~70 s for dark-fcn at 300 x 300; ENet 512 and dark-fcn
# 448 are the same layers at another size).
set(UMWELT_SEGNETS "enet,enet360,darkfcn,darkfcn448,cnnsfcn,scoutnet" CACHE STRING
    "comma-separated models of tools/segnets.py whose tests are built")
set(UMWELT_SEGNETS_DEVICE "enet360,darkfcn,cnnsfcn,scoutnet" CACHE STRING
    "the models of UMWELT_SEGNETS that also run on the opencl and vulkan backends")
string(REPLACE "," ";" _segnets_device "${UMWELT_SEGNETS_DEVICE}")
set(UMWELT_SEGNETS_DIR ${CMAKE_BINARY_DIR}/segnets)
string(REPLACE "," ";" _segnets "${UMWELT_SEGNETS}")
add_custom_command(OUTPUT ${UMWELT_SEGNETS_DIR}/manifest.json
  COMMAND ${UMWELT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/segnets.py generate --out ${UMWELT_SEGNETS_DIR}
          --models ${UMWELT_SEGNETS}
  DEPENDS ${PROJECT_SOURCE_DIR}/tools/segnets.py
  COMMENT "tools/segnets.py: ${UMWELT_SEGNETS} as ONNX with PyTorch references into ${UMWELT_SEGNETS_DIR}")
add_custom_target(umwelt_segnets_models DEPENDS ${UMWELT_SEGNETS_DIR}/manifest.json)
add_executable(umwelt_segnets_tests pipelines/segnets_test.cpp)
target_link_libraries(umwelt_segnets_tests PRIVATE umwelt_test_support umwelt_onnx umwelt_io GTest::gtest_main)
target_compile_definitions(umwelt_segnets_tests PRIVATE UMWELT_SEGNETS_DIR="${UMWELT_SEGNETS_DIR}")
add_dependencies(umwelt_segnets_tests umwelt_segnets_models)
foreach(model IN LISTS _segnets)
  foreach(backend IN LISTS compiled_backends)
    if(NOT backend STREQUAL "cpu" AND NOT model IN_LIST _segnets_device)
      continue()
    endif()
    add_test(NAME segnets.${model}.${backend} COMMAND umwelt_segnets_tests
             --gtest_filter=*SegNets.${model}/${backend}_*:*SegNets.${model}/${backend})
    set_tests_properties(segnets.${model}.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 900
                         LABELS "pipelines;peer")
  endforeach()
endforeach()

# `umwelt segment` on a camera image of the trail simulator (any of the models: a
# network of seeded random weights labels noise, but every step runs): the label
# image and the picture are written, and bad input is refused naming the cause.
list(GET _segnets 0 _segment_model)
set(_segment_dir ${CMAKE_CURRENT_BINARY_DIR}/cli-segment)
add_test(NAME cli.segment_image COMMAND umwelt_cli simulate trail --seed 3 --frames 1 --out ${_segment_dir}/trail)
set_tests_properties(cli.segment_image PROPERTIES FIXTURES_SETUP segment_image TIMEOUT 300 LABELS cli)
add_test(NAME cli.segment COMMAND umwelt_cli segment ${UMWELT_SEGNETS_DIR}/${_segment_model}.opset13.onnx
         ${_segment_dir}/trail/images/000000.png --out ${_segment_dir} --backend cpu)
set_tests_properties(cli.segment PROPERTIES ENVIRONMENT "${test_env}" FIXTURES_REQUIRED segment_image TIMEOUT 300
  LABELS cli PASS_REGULAR_EXPRESSION "640 x 480 -> input [0-9]+ x [0-9]+ -> labels .*wrote .*labels.png and .*segmentation.png")
add_test(NAME cli.segment_not_an_image COMMAND umwelt_cli segment ${UMWELT_SEGNETS_DIR}/${_segment_model}.opset13.onnx
         ${UMWELT_SEGNETS_DIR}/manifest.json --out ${_segment_dir})
set_tests_properties(cli.segment_not_an_image PROPERTIES TIMEOUT 60 LABELS cli
  PASS_REGULAR_EXPRESSION "manifest.json: not an image OpenCV can read")
add_test(NAME cli.segment_not_a_segmenter COMMAND umwelt_cli segment ${UMWELT_VOXNET_DIR}/voxnet.opset13.onnx
         ${_segment_dir}/trail/images/000000.png --out ${_segment_dir})
set_tests_properties(cli.segment_not_a_segmenter PROPERTIES FIXTURES_REQUIRED "segment_image;voxnet_models" TIMEOUT 60
  LABELS cli PASS_REGULAR_EXPRESSION "voxnet.opset13.onnx: input \\[1,1,32,32,32\\] is not one RGB image \\[1, 3, H, W\\]")
add_test(NAME cli.segment_bad_labels COMMAND umwelt_cli segment ${UMWELT_SEGNETS_DIR}/${_segment_model}.opset13.onnx
         ${_segment_dir}/trail/images/000000.png --labels a,b --out ${_segment_dir})
set_tests_properties(cli.segment_bad_labels PROPERTIES FIXTURES_REQUIRED segment_image TIMEOUT 120 LABELS cli
  PASS_REGULAR_EXPRESSION "--labels names 2 classes; the model has [0-9]+")
