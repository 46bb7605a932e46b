# The sequence generator (include/roft/sim, issue 3). include()d from tests/CMakeLists.txt, so the
# paths here are relative to tests/ and ROFT_TEST_DATA_DIR is tests/data.
roft_test(test_sim sim/test_trajectory.cpp sim/test_imu_synthesizer.cpp sim/test_renderer.cpp sim/test_lighting.cpp sim/test_flow_vs_raft.cpp sim/test_scenario_asl.cpp sim/test_presets.cpp sim/test_exposure.cpp)
target_compile_definitions(test_sim PRIVATE
  ROFT_SIM_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/examples/scenarios"
  ROFT_SIM_SCRATCH_DIR="${CMAKE_CURRENT_BINARY_DIR}/sim_scratch")
add_test(NAME sim COMMAND test_sim)

# The roft_simulate program: a short random sequence, --help, and its errors (exit status and message).
if(TARGET roft_simulate)
  set(_simout ${CMAKE_CURRENT_BINARY_DIR}/roft_simulate_out)
  add_test(NAME examples.roft_simulate.random
           COMMAND sh -c "rm -rf '${_simout}' && $<TARGET_FILE:roft_simulate> --preset normal --random 3 --duration 0.5 --seed 2 --depth on --out '${_simout}' && test $(wc -l < '${_simout}/mav0/cam0/data.csv') -eq 12 && test $(wc -l < '${_simout}/mav0/imu0/data.csv') -eq 102 && test $(ls '${_simout}/mav0/depth0/data' | wc -l) -eq 11")
  set_tests_properties(examples.roft_simulate.random PROPERTIES PASS_REGULAR_EXPRESSION "11 frames, 101 IMU samples, 0\\.0-0\\.5 s.*frames/s")
  add_test(NAME examples.roft_simulate.help COMMAND roft_simulate --help)
  set_tests_properties(examples.roft_simulate.help PROPERTIES PASS_REGULAR_EXPRESSION "usage: roft_simulate --preset NAME")
  add_test(NAME examples.roft_simulate.bad_preset COMMAND sh -c "$<TARGET_FILE:roft_simulate> --preset foggy --random 1 --out x; echo rc=$?")
  set_tests_properties(examples.roft_simulate.bad_preset PROPERTIES PASS_REGULAR_EXPRESSION "--preset expects normal, textureless, lighting, dark or aggressive, got 'foggy'.*rc=2")
  add_test(NAME examples.roft_simulate.two_trajectories COMMAND sh -c "$<TARGET_FILE:roft_simulate> --preset normal --random 1 --trajectory a.csv --out x; echo rc=$?")
  set_tests_properties(examples.roft_simulate.two_trajectories PROPERTIES PASS_REGULAR_EXPRESSION "give one of --trajectory FILE or --random SEED.*rc=2")
  add_test(NAME examples.roft_simulate.missing_trajectory COMMAND sh -c "$<TARGET_FILE:roft_simulate> --preset normal --trajectory /nonexistent/gt.csv --out x; echo rc=$?")
  set_tests_properties(examples.roft_simulate.missing_trajectory PROPERTIES PASS_REGULAR_EXPRESSION "roft_simulate: /nonexistent/gt.csv.*rc=1")
  add_test(NAME examples.roft_simulate.missing_scenario COMMAND sh -c "$<TARGET_FILE:roft_simulate> --scenario /nonexistent/s.json --random 1 --out x; echo rc=$?")
  set_tests_properties(examples.roft_simulate.missing_scenario PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/s.json: cannot open the scenario file.*rc=1")
  add_test(NAME examples.roft_simulate.bad_trajectory COMMAND sh -c "printf '1403638519492829440,1,2,3\\n' > '${CMAKE_CURRENT_BINARY_DIR}/bad_gt.csv' && $<TARGET_FILE:roft_simulate> --preset normal --trajectory '${CMAKE_CURRENT_BINARY_DIR}/bad_gt.csv' --out x; echo rc=$?")
  set_tests_properties(examples.roft_simulate.bad_trajectory PROPERTIES PASS_REGULAR_EXPRESSION "bad_gt.csv:1: expected 17 comma-separated numbers.*got 4.*rc=1")
  add_test(NAME examples.roft_simulate.short_trajectory COMMAND sh -c "printf '1000,1,2,3,1,0,0,0\\n' > '${CMAKE_CURRENT_BINARY_DIR}/short_gt.csv' && $<TARGET_FILE:roft_simulate> --preset normal --trajectory '${CMAKE_CURRENT_BINARY_DIR}/short_gt.csv' --out x; echo rc=$?")
  set_tests_properties(examples.roft_simulate.short_trajectory PROPERTIES PASS_REGULAR_EXPRESSION "short_gt.csv: Trajectory::fit: 1 poses, expected at least 2.*rc=1")
  add_test(NAME examples.roft_simulate.bad_start COMMAND sh -c "$<TARGET_FILE:roft_simulate> --preset normal --random 1 --start -3 --out x; echo rc=$?")
  set_tests_properties(examples.roft_simulate.bad_start PROPERTIES PASS_REGULAR_EXPRESSION "--start expects a time >= 0 in seconds, got '-3'.*rc=2")
endif()

# bench/track_vs_truth.py on a rendered sequence (1 s of MH_05's motion, noise off, depth on): the
# steps of KLT and of the refined RAFT tracker against the rendered ground truth, bound 0.1 px median
# (measured 0.023 and 0.033 px); the unrefined RAFT-small (scale 0.5, 4 iterations) measures 0.196 px
# there and must fail the same bound. Then the script's error on a bad file.
if(TARGET roft_simulate AND TARGET roft_track)
  execute_process(COMMAND ${ROFT_PYTHON} -c "import numpy, PIL" RESULT_VARIABLE _np_pil_rc OUTPUT_QUIET ERROR_QUIET)
  if(_np_pil_rc EQUAL 0)
    set(_tv ${CMAKE_CURRENT_BINARY_DIR}/track_vs_truth)
    set(_tvpy ${PROJECT_SOURCE_DIR}/bench/track_vs_truth.py)
    set(_tvgt ${CMAKE_CURRENT_SOURCE_DIR}/data/estimator/MH_05_gt_61s_40hz.csv)
    add_test(NAME bench.track_vs_truth
             COMMAND sh -c "rm -rf '${_tv}' && $<TARGET_FILE:roft_simulate> --preset normal --trajectory '${_tvgt}' --start 12 --duration 1 --seed 3 --noise off --depth on --out '${_tv}/seq' > /dev/null && $<TARGET_FILE:roft_track> '${_tv}/seq' --flow klt --no-images --out '${_tv}/klt' > /dev/null && $<TARGET_FILE:roft_track> '${_tv}/seq' --flow raft --refine on --rejector kdtree --iters 4 --no-images --out '${_tv}/raft' && ${ROFT_PYTHON} '${_tvpy}' '${_tv}/seq' '${_tv}/klt/features.csv' '${_tv}/raft/features.csv' --max-step-error 0.1")
    set_tests_properties(bench.track_vs_truth PROPERTIES PASS_REGULAR_EXPRESSION "refined, rejector kdtree: 21 frames.*raft/features.csv: [0-9]+ tracks"
                         FIXTURES_SETUP track_vs_truth_seq)
    add_test(NAME bench.track_vs_truth.unrefined_raft
             COMMAND sh -c "$<TARGET_FILE:roft_track> '${_tv}/seq' --flow raft --refine off --rejector kdtree --iters 4 --no-images --out '${_tv}/raft_plain' > /dev/null && ${ROFT_PYTHON} '${_tvpy}' '${_tv}/seq' '${_tv}/raft_plain/features.csv' --max-step-error 0.1; echo rc=$?")
    set_tests_properties(bench.track_vs_truth.unrefined_raft PROPERTIES PASS_REGULAR_EXPRESSION "median step error above 0.1 px.*raft_plain/features.csv.*rc=1"
                         FIXTURES_REQUIRED track_vs_truth_seq)
    add_test(NAME bench.track_vs_truth.bad_header
             COMMAND sh -c "printf 'a,b,c\\n' > '${CMAKE_CURRENT_BINARY_DIR}/bad_features.csv' && ${ROFT_PYTHON} '${_tvpy}' '${_tv}/seq' '${CMAKE_CURRENT_BINARY_DIR}/bad_features.csv'; echo rc=$?")
    set_tests_properties(bench.track_vs_truth.bad_header PROPERTIES PASS_REGULAR_EXPRESSION "bad_features.csv:1: expected the header.*rc=1"
                         FIXTURES_REQUIRED track_vs_truth_seq)
  endif()
endif()

# The UMA-VI scenario files of the experiment (bench/experiment.py --umavi) render.
if(TARGET roft_simulate)
  foreach(_uv umavi_dark umavi_textureless umavi_sunover)
    add_test(NAME examples.roft_simulate.${_uv}
             COMMAND sh -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/${_uv}' && $<TARGET_FILE:roft_simulate> --scenario '${PROJECT_SOURCE_DIR}/examples/scenarios/${_uv}.json' --random 1 --duration 0.2 --out '${CMAKE_CURRENT_BINARY_DIR}/${_uv}' && grep -q 'resolution: \\[752, 480\\]' '${CMAKE_CURRENT_BINARY_DIR}/${_uv}/mav0/cam0/sensor.yaml'")
    set_tests_properties(examples.roft_simulate.${_uv} PROPERTIES PASS_REGULAR_EXPRESSION "4 frames, 41 IMU samples")
  endforeach()
  # A closed loop too short for one cycle of its motion (24 knots) is refused (it used to come out open).
  add_test(NAME examples.roft_simulate.short_closed_loop
           COMMAND sh -c "$<TARGET_FILE:roft_simulate> --preset normal --random 1 --closed-loop --duration 0.2 --out '${CMAKE_CURRENT_BINARY_DIR}/short_loop'; echo rc=$?")
  set_tests_properties(examples.roft_simulate.short_closed_loop PROPERTIES PASS_REGULAR_EXPRESSION
    "a closed loop needs duration_s >= 24 knot_dt_s \\(2\\.400000 s\\), got 0\\.200000 s.*rc=1")
endif()

# roft_relight (issue 19): a variant of a committed real sequence, and its errors.
if(TARGET roft_relight)
  set(_rlout ${CMAKE_CURRENT_BINARY_DIR}/roft_relight_out)
  set(_rlin ${PROJECT_SOURCE_DIR}/tests/data/euroc/V1_01_mini)
  add_test(NAME examples.roft_relight.dark
           COMMAND sh -c "rm -rf '${_rlout}' && $<TARGET_FILE:roft_relight> --dataset '${_rlin}' --out '${_rlout}' --variant dark && cmp '${_rlin}/mav0/imu0/data.csv' '${_rlout}/mav0/imu0/data.csv' && cmp '${_rlin}/mav0/cam0/data.csv' '${_rlout}/mav0/cam0/data.csv' && test $(ls '${_rlout}/mav0/cam0/data' | wc -l) -eq $(ls '${_rlin}/mav0/cam0/data' | wc -l)")
  set_tests_properties(examples.roft_relight.dark PROPERTIES PASS_REGULAR_EXPRESSION "variant dark: [0-9]+ images, gain 1.000..1.000, exposure 0.250, noise on")
  add_test(NAME examples.roft_relight.not_empty COMMAND sh -c "$<TARGET_FILE:roft_relight> --dataset '${_rlin}' --out '${_rlin}' --variant jumps; echo rc=$?")
  set_tests_properties(examples.roft_relight.not_empty PROPERTIES PASS_REGULAR_EXPRESSION "V1_01_mini: exists and is not empty.*rc=1")
  add_test(NAME examples.roft_relight.bad_variant COMMAND sh -c "$<TARGET_FILE:roft_relight> --dataset x --out y --variant fog; echo rc=$?")
  set_tests_properties(examples.roft_relight.bad_variant PROPERTIES PASS_REGULAR_EXPRESSION "--variant expects jumps, ae or dark, got 'fog'.*rc=2")
  add_test(NAME examples.roft_relight.bad_levels COMMAND sh -c "$<TARGET_FILE:roft_relight> --dataset x --out y --variant jumps --levels 1,-2; echo rc=$?")
  set_tests_properties(examples.roft_relight.bad_levels PROPERTIES PASS_REGULAR_EXPRESSION "--levels expects comma-separated gains in \\[0.001, 1000\\], got '-2'.*rc=2")
  add_test(NAME examples.roft_relight.missing COMMAND sh -c "$<TARGET_FILE:roft_relight> --dataset /nonexistent/seq --out '${_rlout}_missing' --variant ae; echo rc=$?")
  set_tests_properties(examples.roft_relight.missing PROPERTIES PASS_REGULAR_EXPRESSION "roft_relight: .*/nonexistent/seq.*rc=1")
endif()
