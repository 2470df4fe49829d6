# pipelines/lz: the patch window, datasets and the real-time area detector on every backend.
if(TARGET umwelt_lz)
  add_executable(umwelt_lz_tests lz/detector_test.cpp)
  target_link_libraries(umwelt_lz_tests PRIVATE umwelt_test_support umwelt_lz umwelt_io GTest::gtest_main)
  target_compile_definitions(umwelt_lz_tests PRIVATE UMWELT_LZ_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/lz-scratch")
  foreach(backend IN LISTS compiled_backends)
    add_test(NAME lz.${backend} COMMAND umwelt_lz_tests --gtest_filter=*/${backend}_*:*/${backend})
    set_tests_properties(lz.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600 LABELS pipelines)
  endforeach()
  add_test(NAME lz.window COMMAND umwelt_lz_tests --gtest_filter=LzWindow.*)
  # `umwelt lz dataset` and `umwelt map lz`: bad input is refused with a message.
  add_test(NAME cli.lz_dataset_bad_split COMMAND umwelt_cli lz dataset --out ${CMAKE_CURRENT_BINARY_DIR}/lz-scratch/cli --split test)
  set_tests_properties(cli.lz_dataset_bad_split PROPERTIES PASS_REGULAR_EXPRESSION "split `test` is not all, train or validation")
  add_test(NAME cli.lz_dataset_bad_model COMMAND umwelt_cli lz dataset --out ${CMAKE_CURRENT_BINARY_DIR}/lz-scratch/cli --models density,octree)
  set_tests_properties(cli.lz_dataset_bad_model PROPERTIES PASS_REGULAR_EXPRESSION "unknown occupancy model `octree`")
  add_test(NAME cli.map_lz_no_model COMMAND umwelt_cli map lz ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(cli.map_lz_no_model PROPERTIES PASS_REGULAR_EXPRESSION "--model MODEL.onnx is required")
endif()
# `umwelt map lz` end to end on a small simulated approach (3 scans), with the seeded LZ2 of
# tools/voxnet.py: every patch is evaluated and scored against the area's truth files.
if(TARGET umwelt_lz AND TARGET umwelt_voxnet_models)
  set(lz_area_dir ${CMAKE_CURRENT_BINARY_DIR}/lz-scratch/area)
  add_test(NAME lz.simulate_area COMMAND umwelt_cli simulate lz --area --scans 3 --seed 4 --out ${lz_area_dir})
  set_tests_properties(lz.simulate_area PROPERTIES FIXTURES_SETUP lz_area)
  add_test(NAME cli.map_lz COMMAND umwelt_cli map lz ${lz_area_dir} --model ${UMWELT_VOXNET_DIR}/lz2.opset13.onnx
                                   --backend cpu --out ${CMAKE_CURRENT_BINARY_DIR}/lz-scratch/area-map)
  set_tests_properties(cli.map_lz PROPERTIES ENVIRONMENT "${test_env}" FIXTURES_REQUIRED "lz_area;voxnet_models"
    PASS_REGULAR_EXPRESSION "map lz: 3 scans.*best patch: \\([0-9]+, [0-9]+\\).*against the truth: 100 evaluated patches.*heat map: .*lz_heatmap.png")
  add_test(NAME cli.map_lz_wrong_model COMMAND umwelt_cli map lz ${lz_area_dir} --model ${UMWELT_VOXNET_DIR}/voxnet.opset13.onnx
                                              --backend cpu --out ${CMAKE_CURRENT_BINARY_DIR}/lz-scratch/area-map)
  set_tests_properties(cli.map_lz_wrong_model PROPERTIES ENVIRONMENT "${test_env}" FIXTURES_REQUIRED "lz_area;voxnet_models"
    PASS_REGULAR_EXPRESSION "the network gives 10 classes; a landing-zone detector gives 2")
endif()
# What libumwelt_lz exports: the API its headers mark UMWELT_API.
if(TARGET umwelt_lz)
  add_test(NAME package.exports_lz COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:umwelt_lz>
    "-DINTERNAL=::detail::" "-DREQUIRE=umwelt::lz::AreaDetector::insert_scan(,umwelt::lz::write_dataset("
    -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
  set_tests_properties(package.exports_lz PROPERTIES LABELS package)
endif()
