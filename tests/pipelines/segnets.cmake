# The 2D segmentation networks (tools/segnets.py: ENet, dark-fcn, cnns-fcn, ScoutNet)
# as ONNX with PyTorch references, generated into the build tree, each model run on
# every backend against PyTorch (segnets.<model>.<backend>). UMWELT_SEGNETS picks
# the models (CI's sanitized and cpu-only builds take a subset to keep to time).
set(UMWELT_SEGNETS "enet,enet360,darkfcn,darkfcn448,cnnsfcn,scoutnet" CACHE STRING
    "comma-separated models of tools/segnets.py whose tests are built")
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
    add_test(NAME segnets.${model}.${backend} COMMAND umwelt_segnets_tests
             --gtest_filter=*SegNets.${model}/${backend}_*:*SegNets.${model}/${backend})
    set_tests_properties(segnets.${model}.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 900
                         LABELS "pipelines;peer")
  endforeach()
endforeach()
