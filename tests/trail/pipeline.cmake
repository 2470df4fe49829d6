# The semantic elevation map and the trail pipeline on every backend
# (tests/trail/semantic_map_test.cpp, pipeline_test.cpp): a camera over a
# lidar-mapped floor, the simulator's first frames with oracle labels, bad frames; the
# network's input convention from ONNX metadata (segmenter_test.cpp).
if(TARGET umwelt_trail)
  add_executable(umwelt_trail_tests trail/semantic_map_test.cpp trail/pipeline_test.cpp trail/segmenter_test.cpp)
  target_link_libraries(umwelt_trail_tests PRIVATE umwelt_test_support umwelt_trail umwelt_sim GTest::gtest_main)
  foreach(backend IN LISTS compiled_backends)
    add_test(NAME trail.${backend} COMMAND umwelt_trail_tests --gtest_filter=*/${backend}_*:*/${backend})
    set_tests_properties(trail.${backend} PROPERTIES ENVIRONMENT "${test_env}" TIMEOUT 600 LABELS pipelines)
  endforeach()
  add_test(NAME trail.segmenter_input COMMAND umwelt_trail_tests --gtest_filter=SegmenterInput.*)
  set_tests_properties(trail.segmenter_input PROPERTIES ENVIRONMENT "${test_env}" LABELS pipelines)
endif()

# The commands (host/commands/trail.cpp). `umwelt map trail` on the simulator's 2-frame
# recording (fixture sim_trail, oracle labels); the same with the poses cut to the first
# 0.05 s, so the frames after 0.3 s have no pose near them and are skipped and counted;
# `umwelt drive trail` for 1 s (10 frames) with a picture per frame; bad input.
if(TARGET umwelt_trail AND TARGET umwelt_cli)
  set(trail_cli_dir ${CMAKE_CURRENT_BINARY_DIR}/trail-cli)
  add_test(NAME trail.cli_map COMMAND umwelt_cli map trail ${sim_dir}/trail --out ${trail_cli_dir}/map --backend cpu)
  set_tests_properties(trail.cli_map PROPERTIES FIXTURES_REQUIRED sim_trail ENVIRONMENT "${test_env}" LABELS pipelines
    PASS_REGULAR_EXPRESSION "2 images projected; skipped: 0 frames without a pose near them, 0 images.*wrote .*trail_map.png and .*trail_plan.csv")
  add_test(NAME trail.cli_sim_gappy COMMAND umwelt_cli simulate trail --frames 6 --seed 2 --out ${trail_cli_dir}/gappy)
  set_tests_properties(trail.cli_sim_gappy PROPERTIES FIXTURES_SETUP trail_gappy)
  add_test(NAME trail.cli_cut_poses COMMAND /usr/bin/python3 -c "import sys
p = sys.argv[1] + '/poses.csv'
lines = open(p).read().splitlines()
keep = [lines[0]] + [l for l in lines[1:] if float(l.split(',')[0]) <= 0.05]
assert 1 < len(keep) < len(lines), (len(keep), len(lines))
open(p, 'w').write('\\n'.join(keep) + '\\n')" ${trail_cli_dir}/gappy)
  set_tests_properties(trail.cli_cut_poses PROPERTIES FIXTURES_SETUP trail_gappy DEPENDS trail.cli_sim_gappy)
  add_test(NAME trail.cli_map_no_pose COMMAND umwelt_cli map trail ${trail_cli_dir}/gappy --out ${trail_cli_dir}/gappy-map
           --backend cpu)
  set_tests_properties(trail.cli_map_no_pose PROPERTIES FIXTURES_REQUIRED trail_gappy ENVIRONMENT "${test_env}"
    PASS_REGULAR_EXPRESSION "[1-3] images projected; skipped: [3-5] frames without a pose near them")
  add_test(NAME trail.cli_drive COMMAND umwelt_cli drive trail --seed 4 --seconds 1 --frames --out ${trail_cli_dir}/drive
           --backend cpu)
  set_tests_properties(trail.cli_drive PROPERTIES ENVIRONMENT "${test_env}" LABELS pipelines FIXTURES_SETUP trail_drive
    PASS_REGULAR_EXPRESSION "seed 4: [0-9.]+ m driven, [0-9.]+ m before leaving the trail.*wrote .*drive_4.png")
  add_test(NAME trail.cli_drive_frames COMMAND /usr/bin/python3 -c "import os, sys
names = sorted(os.listdir(sys.argv[1] + '/frames_4'))
assert names == ['%06d.png' % k for k in range(10)], names
rows = open(sys.argv[1] + '/drive_4.csv').read().splitlines()
assert len(rows) == 11 and rows[0].startswith('frame,t,x,y'), rows[:2]" ${trail_cli_dir}/drive)
  set_tests_properties(trail.cli_drive_frames PROPERTIES FIXTURES_REQUIRED trail_drive)
  umwelt_cli_message(messages.map_trail_no_images "aerial: the recording has no camera images"
    map trail ${sim_dir}/aerial)
  set_tests_properties(messages.map_trail_no_images PROPERTIES FIXTURES_REQUIRED sim_aerial)
  umwelt_cli_message(messages.drive_seconds "--seconds `0`: expected a number in \\[0.1, 3600\\]" drive trail --seconds 0)
  umwelt_cli_message(messages.drive_scenario "umwelt drive takes the scenario `trail`" drive aerial)
  umwelt_cli_message(messages.drive_model_missing "no-such-model.onnx" drive trail --model ${trail_cli_dir}/no-such-model.onnx)
endif()
