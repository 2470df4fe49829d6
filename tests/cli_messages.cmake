# Messages of the command line (issue 10, section 6): each bad input gets an error
# that names the input and says what is wrong with it. Included from
# tests/CMakeLists.txt after the infer and simulate fixtures it uses.

# Numeric options are parsed strictly: the whole text is the number, no sign where
# it is unsigned, no fraction where a count is meant, within range.
function(umwelt_cli_message name regex)
  add_test(NAME ${name} COMMAND umwelt_cli ${ARGN})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION "${regex}")
endfunction()
if(TARGET umwelt_maps)
  umwelt_cli_message(messages.map_size_four "--size `8,8,8,8`: expected X,Y,Z \\(3 numbers\\), got 4"
    map ${sim_dir}/aerial --size 8,8,8,8)
  umwelt_cli_message(messages.map_size_fraction
    "--size `8.9` \\(X of `8.9,8.9,8.9`\\): expected an integer in \\[8, 2048\\] \\(not a whole number\\)"
    map ${sim_dir}/aerial --size 8.9,8.9,8.9)
  umwelt_cli_message(messages.map_size_sign "--size `-16` \\(Z of `16,16,-16`\\): expected an integer .*\\(negative\\)"
    map ${sim_dir}/aerial --size 16,16,-16)
  umwelt_cli_message(messages.map_resolution_junk "--resolution `0.25m`: expected a number in \\[0.01, 10\\] \\(`m` after the number\\)"
    map ${sim_dir}/aerial --resolution 0.25m)
  umwelt_cli_message(messages.map_max_range_inf "--max-range `inf`: expected a number in \\[0, 10000\\] \\(not finite\\)"
    map ${sim_dir}/aerial --max-range inf)
endif()
umwelt_cli_message(messages.simulate_seed_sign "--seed `-5`: expected an integer in \\[0, 18446744073709551615\\] \\(negative\\)"
  simulate aerial --seed -5 --out ${sim_dir}/never)
umwelt_cli_message(messages.simulate_seed_overflow "--seed `18446744073709551616`: .*\\(out of range\\)"
  simulate aerial --seed 18446744073709551616 --out ${sim_dir}/never)
umwelt_cli_message(messages.simulate_scans_fraction "--scans `2.5`: expected an integer in \\[1, 100000\\] \\(not a whole number\\)"
  simulate aerial --scans 2.5 --out ${sim_dir}/never)
umwelt_cli_message(messages.bench_batch_plus "--batch `\\+3`: expected an integer in \\[1, 1000000\\] \\(no '\\+' sign\\)"
  bench /usr/share/libonnx-testdata/data/pytorch-converted/test_MaxPool3d/model.onnx --batch +3)
umwelt_cli_message(messages.bench_runs_space "--runs ` 4`: expected an integer .*\\(not a number\\)"
  bench /usr/share/libonnx-testdata/data/pytorch-converted/test_MaxPool3d/model.onnx --batch 1 "--runs" " 4")
umwelt_cli_message(messages.demo_size_junk "--size `64x`: expected an integer in \\[1, 8192\\] \\(`x` after the number\\)"
  demo --size 64x)

# A model file that is not one says so: empty, a directory, bytes that are no model.
set(messages_dir ${CMAKE_CURRENT_BINARY_DIR}/messages)
set(maxpool_model /usr/share/libonnx-testdata/data/pytorch-converted/test_MaxPool3d/model.onnx)
add_test(NAME messages.setup COMMAND /usr/bin/python3 -c "import numpy as np, os
d = '${messages_dir}'
os.makedirs(d + '/model-dir.onnx', exist_ok=True)
open(d + '/empty.onnx', 'wb').close()
open(d + '/not-a-model.onnx', 'wb').write(bytes([8, 3, 16, 1]))  # a TensorProto's dims 3, FLOAT: parses, no graph
np.save(d + '/x32.npy', np.zeros((32, 32, 32), np.float32))
np.save(d + '/x1.npy', np.zeros((1, 3, 5, 5, 5), np.float32))
head = 'ply\\nformat ascii 1.0\\nelement vertex 3\\nproperty float x\\nproperty float y\\nproperty float z\\n'
faces = 'element face 2\\nproperty list uchar int vertex_indices\\nend_header\\n0 0 0\\n1 0 0\\n0 1 0\\n3 0 1 2\\n-1 2 1 0\\n'
open(d + '/bad-face.ply', 'w').write(head + faces)
open(d + '/binary-junk.ply', 'wb').write(head.encode() + b'end_header\\n1 \\x1b[2Jcleared\\x07\\x9b 3\\n0 0 0\\n0 0 0\\n')")
set_tests_properties(messages.setup PROPERTIES FIXTURES_SETUP messages_files)
function(umwelt_infer_message name regex model)
  umwelt_cli_message(${name} "${regex}" infer ${model} --input ${messages_dir}/x1.npy --backend cpu)
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED messages_files)
endfunction()
umwelt_infer_message(messages.infer_empty_model "empty.onnx: is empty \\(0 bytes\\), not an ONNX model" ${messages_dir}/empty.onnx)
umwelt_infer_message(messages.infer_dir_model "model-dir.onnx: is a directory, not an ONNX model file" ${messages_dir}/model-dir.onnx)
umwelt_infer_message(messages.infer_not_a_model "not-a-model.onnx: not an ONNX model \\(it has no graph\\)" ${messages_dir}/not-a-model.onnx)

# An input of the wrong rank shows the model's batch as N (any batch), not the
# input's first dim.
umwelt_cli_message(messages.infer_wrong_rank
  "shape \\[32,32,32\\] does not match the model's \\[N,3,5,5,5\\] \\(any batch N >= 1\\)"
  infer ${maxpool_model} --input ${messages_dir}/x32.npy --backend cpu)
set_tests_properties(messages.infer_wrong_rank PROPERTIES FIXTURES_REQUIRED messages_files)

# A PLY whose vertices are valid but whose face after them is not: an error, not
# a silent success (every element is checked to the end of the file).
umwelt_cli_message(messages.info_ply_bad_face "bad-face.ply: line 14 \\(face 1\\): list 'vertex_indices' has a negative count \\(-1\\)"
  info ${messages_dir}/bad-face.ply)
set_tests_properties(messages.info_ply_bad_face PROPERTIES FIXTURES_REQUIRED messages_files)
# Bytes of a file in a message are escaped, not sent to the terminal.
umwelt_cli_message(messages.info_binary_escaped "'\\\\x1b\\[2Jcleared\\\\x07\\\\x9b' is not a number"
  info ${messages_dir}/binary-junk.ply)
set_tests_properties(messages.info_binary_escaped PROPERTIES FIXTURES_REQUIRED messages_files)
