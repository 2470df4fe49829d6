# The reactive arc planner of thesis 5.3.4 (pipelines/trail/planner.cpp) on small
# hand-built label maps (tests/trail/planner_test.cpp): well under a second.
if(TARGET umwelt_trail)
  add_executable(umwelt_trail_planner_tests trail/planner_test.cpp)
  target_link_libraries(umwelt_trail_planner_tests PRIVATE umwelt_trail GTest::gtest_main umwelt_warnings)
  add_test(NAME trail.planner COMMAND umwelt_trail_planner_tests)
  set_tests_properties(trail.planner PROPERTIES TIMEOUT 60 LABELS pipelines)
endif()
# What libumwelt_trail exports: the API its headers mark UMWELT_API.
if(TARGET umwelt_trail)
  add_test(NAME package.exports_trail COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:umwelt_trail>
    "-DINTERNAL=::detail::" "-DREQUIRE=umwelt::trail::ArcPlanner::plan("
    -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_exports.cmake)
  set_tests_properties(package.exports_trail PROPERTIES LABELS package)
endif()
