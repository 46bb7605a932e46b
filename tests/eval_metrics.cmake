# --- trajectory evaluation (include/roft/eval: association, alignment, ATE, RPE, files, plots) ---
# Included from tests/CMakeLists.txt.
roft_test(test_eval eval/test_association.cpp eval/test_alignment.cpp eval/test_metrics.cpp eval/test_plot.cpp)
target_compile_definitions(test_eval PRIVATE ROFT_EVAL_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/eval_tmp")
add_test(NAME eval.metrics COMMAND test_eval)

# roft_eval on committed synthetic files (tests/eval/data), its JSON, plots and errors (exit status 2).
if(TARGET roft_eval)
  set(_ed ${CMAKE_CURRENT_SOURCE_DIR}/eval/data)
  set(_eo ${CMAKE_CURRENT_BINARY_DIR}/roft_eval)
  add_test(NAME examples.roft_eval.json COMMAND roft_eval ${_ed}/gt.csv ${_ed}/est_sim3.tum --align sim3 --json)
  # est_sim3.tum is the ground truth moved by a Sim3 (scale 0.5) plus 1 cm noise: after Sim3 both errors are small.
  set_tests_properties(examples.roft_eval.json PROPERTIES PASS_REGULAR_EXPRESSION
    "^\\{\"align\":\"sim3\".*\"ate_rmse\":0\\.0[0-9]+.*\"matched\":200,.*\"pairs\":199,.*\"scale\":(1\\.99|2\\.00)")
  add_test(NAME examples.roft_eval.text COMMAND roft_eval ${_ed}/gt.csv ${_ed}/est_sim3.tum --align se3 --delta 0.5 --delta-unit m)
  set_tests_properties(examples.roft_eval.text PROPERTIES PASS_REGULAR_EXPRESSION
    "matched 200 of max. 200 poses.*= evo_ape euroc .*gt.csv .*est_sim3.tum -a -r trans_part.*= evo_rpe euroc .* -a -r trans_part --delta 0.5 --delta_unit m")
  add_test(NAME examples.roft_eval.plots
           COMMAND sh -c "rm -rf '${_eo}' && $<TARGET_FILE:roft_eval> '${_ed}/gt.csv' '${_ed}/est_sim3.tum' --align sim3 --plot '${_eo}' && for f in trajectory_xy rpe_over_time ate_over_time ate_box rpe_box; do test -s '${_eo}/'$f.png || exit 1; done")
  add_test(NAME examples.roft_eval.help COMMAND roft_eval --help)
  set_tests_properties(examples.roft_eval.help PROPERTIES PASS_REGULAR_EXPRESSION "usage: roft_eval GT EST")
  add_test(NAME examples.roft_eval.missing_file COMMAND sh -c "$<TARGET_FILE:roft_eval> /nonexistent/gt.csv '${_ed}/est_sim3.tum'; echo rc=$?")
  set_tests_properties(examples.roft_eval.missing_file PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/gt.csv: cannot open file.*rc=2")
  add_test(NAME examples.roft_eval.malformed COMMAND sh -c "$<TARGET_FILE:roft_eval> '${_ed}/gt.csv' '${_ed}/malformed.tum'; echo rc=$?")
  set_tests_properties(examples.roft_eval.malformed PROPERTIES PASS_REGULAR_EXPRESSION "malformed.tum:4: expected 8 space-separated numbers.*got 7.*rc=2")
  add_test(NAME examples.roft_eval.no_overlap COMMAND sh -c "$<TARGET_FILE:roft_eval> '${_ed}/gt.csv' '${_ed}/disjoint.tum'; echo rc=$?")
  set_tests_properties(examples.roft_eval.no_overlap PROPERTIES PASS_REGULAR_EXPRESSION "no matching timestamps.*rc=2")
  add_test(NAME examples.roft_eval.too_few COMMAND sh -c "$<TARGET_FILE:roft_eval> '${_ed}/gt.csv' '${_ed}/two_poses.tum'; echo rc=$?")
  set_tests_properties(examples.roft_eval.too_few PROPERTIES PASS_REGULAR_EXPRESSION "2 matched poses, expected at least 3.*rc=2")
  add_test(NAME examples.roft_eval.bad_usage COMMAND sh -c "$<TARGET_FILE:roft_eval> '${_ed}/gt.csv' '${_ed}/est_sim3.tum' --align affine; echo rc=$?")
  set_tests_properties(examples.roft_eval.bad_usage PROPERTIES PASS_REGULAR_EXPRESSION "--align expects se3, sim3, scale or none, got 'affine'.*rc=2")
endif()

# The numbers against an independent numpy implementation of evo's definitions (bench/evo_reference.py)
# on the committed peer trajectories (tests/data/peers: VINS-Mono on EuRoC, evo's own test pair, OpenVINS): 1e-9 relative.
if(TARGET roft_eval)
  execute_process(COMMAND ${ROFT_PYTHON} -c "import numpy" RESULT_VARIABLE _numpy_rc OUTPUT_QUIET ERROR_QUIET)
  if(_numpy_rc EQUAL 0)
    add_test(NAME eval.vs_numpy
             COMMAND ${ROFT_PYTHON} ${PROJECT_SOURCE_DIR}/bench/evo_reference.py --compare $<TARGET_FILE:roft_eval>
                     --data ${CMAKE_CURRENT_SOURCE_DIR}/data --rtol 1e-9)
  else()
    message(STATUS "roft: ${ROFT_PYTHON} lacks numpy; eval.vs_numpy is not registered")
  endif()
endif()

# roft_compare: two estimates in the same figures, and its errors.
if(TARGET roft_compare)
  set(_ed ${CMAKE_CURRENT_SOURCE_DIR}/eval/data)
  set(_co ${CMAKE_CURRENT_BINARY_DIR}/roft_compare)
  add_test(NAME examples.roft_compare.plots
           COMMAND sh -c "rm -rf '${_co}' && $<TARGET_FILE:roft_compare> '${_ed}/gt.csv' --est 'RAFT=${_ed}/est_sim3.tum' --est 'KLT=${_ed}/est_sim3.tum' --out '${_co}' && for f in trajectory_xy rpe_over_time rpe_box ate_over_time; do test -s '${_co}/'$f.png || exit 1; done")
  set_tests_properties(examples.roft_compare.plots PROPERTIES PASS_REGULAR_EXPRESSION "KLT +ATE \\(SE3\\) rmse")
  add_test(NAME examples.roft_compare.bad_est COMMAND sh -c "$<TARGET_FILE:roft_compare> '${_ed}/gt.csv' --est '${_ed}/est_sim3.tum' --out '${_co}'; echo rc=$?")
  set_tests_properties(examples.roft_compare.bad_est PROPERTIES PASS_REGULAR_EXPRESSION "--est expects LABEL=FILE.*rc=2")
  add_test(NAME examples.roft_compare.malformed COMMAND sh -c "$<TARGET_FILE:roft_compare> '${_ed}/gt.csv' --est 'A=${_ed}/malformed.tum' --out '${_co}'; echo rc=$?")
  set_tests_properties(examples.roft_compare.malformed PROPERTIES PASS_REGULAR_EXPRESSION "malformed.tum:4: expected 8.*rc=1")
endif()
