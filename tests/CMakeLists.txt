find_package(doctest REQUIRED)

add_library(roft_test_main OBJECT main.cpp)
target_link_libraries(roft_test_main PUBLIC doctest::doctest)

set(ROFT_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(ROFT_PYTHON /usr/bin/python3)

# bench/experiment.py's report arithmetic (the head-to-head counts of docs/results.md) on fabricated runs.
add_test(NAME bench.experiment.report COMMAND ${ROFT_PYTHON} ${PROJECT_SOURCE_DIR}/bench/test_experiment.py)

# The layering (issue 20): every header's includes against its module's declared modules and packages
# (CMakeLists.txt's roft_module table), and every header compiled alone, twice included, against its
# module's target only (one object library per module, built with the tests: a header that leans on
# its includer, or a package its module does not link, fails the build).
add_test(NAME header.module_deps
         COMMAND ${ROFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_module_deps.py ${PROJECT_SOURCE_DIR}/include
                 ${PROJECT_BINARY_DIR}/roft_modules.txt)
set_tests_properties(header.module_deps PROPERTIES PASS_REGULAR_EXPRESSION "headers in 10 modules, 0 violations")
file(GLOB_RECURSE _roft_headers RELATIVE ${PROJECT_SOURCE_DIR}/include/roft CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/include/roft/*.hpp)
set(_header_checks "")
foreach(m IN LISTS ROFT_MODULES)
  set(_tus "")
  foreach(h IN LISTS _roft_headers)
    string(REGEX MATCH "^[^/]+" _first "${h}")
    get_filename_component(_stem "${h}" NAME_WE)
    if(_first STREQUAL m OR h STREQUAL "${m}.hpp")
      string(REPLACE "/" "__" _tu "${h}")
      set(_tu ${CMAKE_CURRENT_BINARY_DIR}/header_check/${_tu}.cpp)
      file(CONFIGURE OUTPUT ${_tu} CONTENT "#include \"roft/${h}\"\n#include \"roft/${h}\"\n")
      list(APPEND _tus ${_tu})
    endif()
  endforeach()
  if(_tus)
    add_library(roft_header_check_${m} OBJECT ${_tus})
    target_link_libraries(roft_header_check_${m} PRIVATE roft::${m})
    target_compile_options(roft_header_check_${m} PRIVATE -O0)
    list(APPEND _header_checks roft_header_check_${m})
  endif()
endforeach()
add_custom_target(roft_header_checks DEPENDS ${_header_checks})
add_test(NAME header.self_contained COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target roft_header_checks)

# PyTorch-backed tests: ON requires Debian's python3-torch, AUTO uses it when present.
if(ROFT_TORCH_TESTS STREQUAL "AUTO")
  execute_process(COMMAND ${ROFT_PYTHON} -c "import torch, torchvision" RESULT_VARIABLE _torch_rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(_torch_rc EQUAL 0)
    set(_torch ON)
  else()
    set(_torch OFF)
    message(WARNING "roft: /usr/bin/python3 lacks torch/torchvision (scripts/install_deps.sh installs them); "
                    "the RAFT-large and converter tests are not registered")
  endif()
else()
  set(_torch ${ROFT_TORCH_TESTS})
endif()

function(roft_test name)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:roft_test_main>)
  target_link_libraries(${name} PRIVATE roft::roft roft_build_flags doctest::doctest)
  target_compile_definitions(${name} PRIVATE
    ROFT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    ROFT_WEIGHTS_DIR="${PROJECT_SOURCE_DIR}/weights"
    ROFT_GENERATED_DIR="${ROFT_GENERATED_DIR}")
endfunction()

# A program's refusal of bad input or usage: SCRIPT runs under sh and passes when its output matches
# MESSAGE (the file, line or field, and what was expected) and it exits with RC (1: bad input, 2: bad
# usage; roft's examples' convention).
function(roft_cli_error_test name rc message script)
  add_test(NAME ${name} COMMAND sh -c "${script}; echo rc=$?")
  set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION "${message}.*rc=${rc}")
endfunction()

roft_test(test_core core/test_tensor.cpp core/test_quantile.cpp core/test_eigen_threads.cpp)
add_test(NAME core COMMAND test_core)
roft_test(test_raft raft/test_raft_small.cpp raft/test_raft_large.cpp raft/test_weights.cpp raft/test_layers.cpp
          raft/test_video.cpp)
add_test(NAME raft.layers COMMAND test_raft --test-suite=raft_layers)
add_test(NAME raft.video COMMAND test_raft --test-suite=raft_video)
# The same RAFT suites built for AVX2 (no AVX-512): the portable im2col + Eigen GEMM kernels.
add_executable(test_raft_portable raft/test_raft_small.cpp raft/test_layers.cpp $<TARGET_OBJECTS:roft_test_main>)
target_link_libraries(test_raft_portable PRIVATE roft::roft doctest::doctest)
target_compile_options(test_raft_portable PRIVATE -march=x86-64-v3 ${ROFT_GCC_ONLY_WARNINGS})
if(ROFT_SANITIZE)
  target_compile_options(test_raft_portable PRIVATE ${_roft_san})
  target_link_options(test_raft_portable PRIVATE ${_roft_san})
endif()
target_compile_definitions(test_raft_portable PRIVATE
  ROFT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  ROFT_WEIGHTS_DIR="${PROJECT_SOURCE_DIR}/weights"
  ROFT_GENERATED_DIR="${ROFT_GENERATED_DIR}")
add_test(NAME raft.portable_kernels COMMAND test_raft_portable --test-suite=raft_small,raft_layers)

roft_test(test_io io/test_safetensors.cpp io/test_flo.cpp)
add_test(NAME io COMMAND test_io)

# --- camera models (include/roft/camera) ---
roft_test(test_camera camera/test_pinhole_radtan.cpp camera/test_equidistant.cpp)
add_test(NAME camera COMMAND test_camera)
# --- dataset and calibration readers (include/roft/io: euroc, vins_config, calibration, uma_vi) ---
roft_test(test_io_datasets io/test_euroc.cpp io/test_vins_config.cpp io/test_calibration.cpp)
target_compile_definitions(test_io_datasets PRIVATE ROFT_EXAMPLES_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")
add_test(NAME io.datasets COMMAND test_io_datasets)
# --- front end (include/roft/flow, include/roft/frontend) ---
roft_test(test_frontend frontend/test_rejectors.cpp frontend/test_feature_tracker.cpp eval/test_epipolar.cpp)
add_test(NAME frontend COMMAND test_frontend --test-suite=frontend)
add_test(NAME eval.epipolar COMMAND test_frontend --test-suite=eval)
add_test(NAME raft.small COMMAND test_raft --test-suite=raft_small)
roft_test(test_flow flow/test_photometric_refinement.cpp flow/test_anchored_refinement.cpp flow/test_patch_warp.cpp
          flow/test_image_statistics.cpp)
add_test(NAME flow.refinement COMMAND test_flow)

if(_torch)
  add_test(NAME weights_tools.make_large_reference
           COMMAND ${ROFT_PYTHON} ${PROJECT_SOURCE_DIR}/weights_tools/make_reference.py large --out ${ROFT_GENERATED_DIR})
  set_tests_properties(weights_tools.make_large_reference PROPERTIES FIXTURES_SETUP raft_large_reference)
  add_test(NAME raft.large COMMAND test_raft --test-suite=raft_large)
  set_tests_properties(raft.large PROPERTIES FIXTURES_REQUIRED raft_large_reference)
endif()

# From the checkpoint to the flow, afresh: convert the official RAFT-small checkpoint (weights/raft-small.pth),
# regenerate the PyTorch references with it, and run the RAFT-small suite on both (the committed
# references and converted weights are checked, not trusted).
if(_torch)
  set(_checkpoint ${PROJECT_SOURCE_DIR}/weights/raft-small.pth)
  add_test(NAME weights_tools.converter COMMAND ${ROFT_PYTHON} ${PROJECT_SOURCE_DIR}/weights_tools/test_weights_tools.py)
  set(_small ${ROFT_GENERATED_DIR}/small)
  add_test(NAME weights_tools.make_small_reference
           COMMAND sh -c "mkdir -p '${_small}' && '${ROFT_PYTHON}' '${PROJECT_SOURCE_DIR}/weights_tools/convert_checkpoint.py' '${_checkpoint}' '${_small}/raft-small.safetensors' && '${ROFT_PYTHON}' '${PROJECT_SOURCE_DIR}/weights_tools/make_reference.py' small --weights '${_small}/raft-small.safetensors' --data '${CMAKE_CURRENT_SOURCE_DIR}/data' --out '${_small}'")
  set_tests_properties(weights_tools.make_small_reference PROPERTIES FIXTURES_SETUP raft_small_reference)
  add_test(NAME raft.small.regenerated COMMAND test_raft --test-suite=raft_small)
  set_tests_properties(raft.small.regenerated PROPERTIES FIXTURES_REQUIRED raft_small_reference
    ENVIRONMENT "ROFT_SMALL_WEIGHTS=${_small}/raft-small.safetensors;ROFT_SMALL_REF_DIR=${_small}")
endif()

# A clone stands alone: no code, build or test file reaches outside it for data (scripts/check_self_contained.sh;
# .ci/run proves it on a bare clone).
add_test(NAME repo.self_contained COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_self_contained.sh)
set_tests_properties(repo.self_contained PROPERTIES PASS_REGULAR_EXPRESSION "self-contained: no file")

# The installed package works for a user's project (find_package(roft CONFIG REQUIRED)).
add_test(NAME install.consumer
         COMMAND ${CMAKE_COMMAND} -DBINARY_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check_install.cmake)

# The roft_flow program: a real run, --help, and its errors (exit status and message).
if(TARGET roft_flow)
  set(_urban ${CMAKE_CURRENT_SOURCE_DIR}/data/flow/middlebury_urban)
  set(_euroc ${CMAKE_CURRENT_SOURCE_DIR}/data/flow/euroc_v2_pair)
  add_test(NAME examples.roft_flow.run
           COMMAND sh -c "$<TARGET_FILE:roft_flow> '${_euroc}/LK1.png' '${_euroc}/LK2.png' --iters 4 --out '${CMAKE_CURRENT_BINARY_DIR}/roft_flow.png' --flo '${CMAKE_CURRENT_BINARY_DIR}/roft_flow.flo' && test -s '${CMAKE_CURRENT_BINARY_DIR}/roft_flow.png' && test $(stat -c %s '${CMAKE_CURRENT_BINARY_DIR}/roft_flow.flo') -eq $((12 + 752 * 480 * 8))")
  add_test(NAME examples.roft_flow.help COMMAND roft_flow --help)
  set_tests_properties(examples.roft_flow.help PROPERTIES PASS_REGULAR_EXPRESSION "usage: roft_flow IMG1 IMG2")
  roft_cli_error_test(examples.roft_flow.missing_image 1 "/nonexistent/a.png: no such image file"
    "$<TARGET_FILE:roft_flow> /nonexistent/a.png '${_urban}/frame11.png'")
  roft_cli_error_test(examples.roft_flow.unreadable_image 1 "main.cpp: cannot decode image"
    "$<TARGET_FILE:roft_flow> '${CMAKE_CURRENT_SOURCE_DIR}/main.cpp' '${_urban}/frame11.png'")
  roft_cli_error_test(examples.roft_flow.size_mismatch 1 "is 752x480 but .*frame11.png is 640x480"
    "$<TARGET_FILE:roft_flow> '${_euroc}/LK1.png' '${_urban}/frame11.png'")
  roft_cli_error_test(examples.roft_flow.bad_weights 1 "flow10.flo: header length .* runs past the end"
    "$<TARGET_FILE:roft_flow> '${_euroc}/LK1.png' '${_euroc}/LK2.png' --weights '${_urban}/flow10.flo'")
  roft_cli_error_test(examples.roft_flow.bad_usage 2 "--iters expects an integer >= 1, got 'x'"
    "$<TARGET_FILE:roft_flow> a.png --iters x")
endif()

# roft_track on the committed V1_01 excerpt with both backends, and its errors.
if(TARGET roft_track)
  set(_v101 ${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/V1_01_mini)
  set(_tout ${CMAKE_CURRENT_BINARY_DIR}/roft_track)
  add_test(NAME examples.roft_track.klt
           COMMAND sh -c "rm -rf '${_tout}_klt' && $<TARGET_FILE:roft_track> '${_v101}' --flow klt --out '${_tout}_klt' && test $(ls '${_tout}_klt/tracks' | wc -l) -eq 40 && head -1 '${_tout}_klt/features.csv' | grep -qx 'timestamp_ns,id,u,v,x,y,vx,vy,track_count' && test $(wc -l < '${_tout}_klt/features.csv') -gt 5000")
  set_tests_properties(examples.roft_track.klt PROPERTIES PASS_REGULAR_EXPRESSION "40 frames, 1[45][0-9]\\.[0-9] tracks alive per frame")
  add_test(NAME examples.roft_track.raft
           COMMAND sh -c "rm -rf '${_tout}_raft' && $<TARGET_FILE:roft_track> '${_v101}' --flow raft --frames 6 --iters 3 --no-images --out '${_tout}_raft' && test $(wc -l < '${_tout}_raft/features.csv') -gt 800")
  set_tests_properties(examples.roft_track.raft PROPERTIES PASS_REGULAR_EXPRESSION "raft-small scale 0.5, 3 iterations, refined, anchored, drop, rejector both: 6 frames.*anchor: [1-9][0-9]* corrected against their first patch")
  # The paper's RAFT tracker, one flag set away.
  add_test(NAME examples.roft_track.raft_paper
           COMMAND sh -c "$<TARGET_FILE:roft_track> '${_v101}' --flow raft --refine off --rejector kdtree --frames 3 --iters 2 --no-images --out '${_tout}_raft_paper'")
  set_tests_properties(examples.roft_track.raft_paper PROPERTIES PASS_REGULAR_EXPRESSION "raft-small scale 0.5, 2 iterations, rejector kdtree: 3 frames")
  roft_cli_error_test(examples.roft_track.bad_refine 2 "--refine expects off, on, drop, anchor or anchor-drop, got 'yes'"
    "$<TARGET_FILE:roft_track> '${_v101}' --refine yes")
  roft_cli_error_test(examples.roft_track.refine_option_without_refine 2 "--refine-window has no effect with --refine off"
    "$<TARGET_FILE:roft_track> '${_v101}' --flow klt --refine-window 7")
  # The excerpt's cam1/data.csv names 20 images that are missing: one warning line for the file, with the count.
  add_test(NAME examples.roft_track.warnings
           COMMAND sh -c "$<TARGET_FILE:roft_track> '${_v101}' --flow klt --frames 2 --no-images --out '${_tout}_warn' 2>&1 | tee '${_tout}_warn.log' && echo warning_lines=$(grep -c 'warning:' '${_tout}_warn.log')")
  set_tests_properties(examples.roft_track.warnings PROPERTIES PASS_REGULAR_EXPRESSION
    "roft_track: warning: [^\n]*/cam1/data.csv:[0-9]+: image [^\n]* does not exist; row skipped \\(and 19 more in this file\\).*warning_lines=1\n")
  add_test(NAME examples.roft_track.help COMMAND roft_track --help)
  set_tests_properties(examples.roft_track.help PROPERTIES PASS_REGULAR_EXPRESSION "usage: roft_track DATASET_DIR")
  roft_cli_error_test(examples.roft_track.missing_dataset 1 "/nonexistent/seq"
    "$<TARGET_FILE:roft_track> /nonexistent/seq")
  roft_cli_error_test(examples.roft_track.bad_usage 2 "--flow expects raft or klt, got 'sift'"
    "$<TARGET_FILE:roft_track> '${_v101}' --flow sift")
  roft_cli_error_test(examples.roft_track.bad_camera 1 "no camera folder 'cam7'"
    "$<TARGET_FILE:roft_track> '${_v101}' --camera cam7")
  # A still camera's drift (issue 19 goal 4; bench/still_drift.py): the excerpt's 40 frames stand on the
  # ground; the net motion of tracks of >= 30 frames, median, under 0.005 px per frame for KLT and the
  # default RAFT tracker (measured 0.0021 and 0.0024; the paper's RAFT tracker 0.17, so the bound can fail).
  execute_process(COMMAND ${ROFT_PYTHON} -c "import numpy" RESULT_VARIABLE _np_rc OUTPUT_QUIET ERROR_QUIET)
  if(_np_rc EQUAL 0)
    set(_sdpy ${PROJECT_SOURCE_DIR}/bench/still_drift.py)
    foreach(_fl klt raft)
      add_test(NAME bench.still_drift.${_fl}
               COMMAND sh -c "$<TARGET_FILE:roft_track> '${_v101}' --flow ${_fl} --no-images --out '${_tout}_still_${_fl}' > /dev/null && ${ROFT_PYTHON} '${_sdpy}' '${_tout}_still_${_fl}/features.csv' --groundtruth '${_v101}/mav0/state_groundtruth_estimate0/data.csv' --json '${_tout}_still_${_fl}/still.json'")
      set_tests_properties(bench.still_drift.${_fl} PROPERTIES PASS_REGULAR_EXPRESSION
        "40 frames, 1[2-5][0-9] tracks of >= 30 frames: net motion median 0\\.00[0-4][0-9], .*body moved at most")
    endforeach()
    roft_cli_error_test(bench.still_drift.bad_row 1 "bad_still.csv: line 3: expected integers timestamp_ns,id and numbers u,v"
      "printf 'timestamp_ns,id,u,v\\n1,0,2,3\\n1,x,2,3\\n' > '${_tout}_bad_still.csv' && ${ROFT_PYTHON} '${_sdpy}' '${_tout}_bad_still.csv'")
  endif()
endif()
if(TARGET refine_gates)
  # A sequence against itself: every gate accepts nearly all (the reference is the same refinement).
  add_test(NAME bench.refine_gates.smoke
           COMMAND refine_gates ${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/MH_01_10s ${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/MH_01_10s --frames 21 --step 10)
  set_tests_properties(bench.refine_gates.smoke PROPERTIES PASS_REGULAR_EXPRESSION
    "2 frame pairs.*\\| noise-relative gates \\(the default\\) \\| [0-9]+ \\((9[0-9]|100) %\\)")
  roft_cli_error_test(bench.refine_gates.mismatch 1 "V1_01_mini: 40 cam0 images, expected 200 as in"
    "$<TARGET_FILE:refine_gates> '${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/MH_01_10s' '${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/V1_01_mini'")
  roft_cli_error_test(bench.refine_gates.bad_step 2 "--step expects an integer >= 1, got '0'"
    "$<TARGET_FILE:refine_gates> a b --step 0")
endif()
if(TARGET tracker_eval)
  add_test(NAME bench.tracker_eval.smoke
           COMMAND tracker_eval ${CMAKE_CURRENT_SOURCE_DIR}/data/euroc --v1-01 ${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/V1_01_mini
                   --mh-01 /nonexistent --sections stereo,temporal --stereo-pairs 1)
  set_tests_properties(bench.tracker_eval.smoke PROPERTIES PASS_REGULAR_EXPRESSION "\\| as recorded \\| RAFT-small 12 it \\| [0-9]+ \\| 9[0-9]\\.[0-9] % \\| 0\\.[0-3]")
endif()

# The estimator on the bundled real EuRoC MH_01 excerpt (10 s of hand-held excitation) with KLT tracks
# against ground truth: initialization and tracking. VINS-Mono scores 0.004-0.005 m on this window.
if(TARGET estimator_real)
  add_test(NAME bench.estimator_real.mh01 COMMAND estimator_real ${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/MH_01_10s)
  set_tests_properties(bench.estimator_real.mh01 PROPERTIES
    PASS_REGULAR_EXPRESSION "ATE \\(SE3\\) 0\\.0[0-2][0-9]* m .*Sim3 scale 0\\.9[5-9]|ATE \\(SE3\\) 0\\.0[0-2][0-9]* m .*Sim3 scale 1\\.0[0-4]")
endif()

# The soak's driver (bench/soak.cpp; its 30-minute runs are made by hand, docs/robustness.md section 6): 6 s of
# stream over a 3 s closed loop with KLT, so that it renders the lap, initializes, reports the memory at the
# given minutes and the ATE; then its refusal of a loop that holds no whole number of frames.
if(TARGET soak)
  set(_soak ${CMAKE_CURRENT_BINARY_DIR}/soak_smoke)
  add_test(NAME bench.soak.smoke
           COMMAND sh -c "rm -rf '${_soak}' && $<TARGET_FILE:soak> --minutes 0.1 --lap-s 3 --report 0.05,0.1 --out '${_soak}' && test $(wc -l < '${_soak}/soak.csv') -eq 3")
  set_tests_properties(bench.soak.smoke PROPERTIES FAIL_REGULAR_EXPRESSION "InitGoogleLogging|Linear solver failure"
    PASS_REGULAR_EXPRESSION
    "rendered the 60 frames of the lap.* 0\\.05 min of stream in .*RSS [0-9.]+ MB, peak [0-9.]+ MB.* 0\\.10 min of stream.*0 reset\\(s\\).*ATE over the whole run \\(SE\\(3\\)-aligned\\): RMSE 0\\.0[0-4][0-9]* m")
  roft_cli_error_test(bench.soak.bad_lap 1 "--lap-s 3.010000 must hold a whole number of camera and IMU periods"
    "$<TARGET_FILE:soak> --lap-s 3.01 --out '${_soak}_bad'")
endif()

# The benchmark binaries run (a few of their fastest cases; timings are not checked).
if(TARGET bench_estimator)
  add_test(NAME bench.estimator.smoke COMMAND bench_estimator --benchmark_min_time=0.01)
endif()
if(TARGET bench_raft)
  add_test(NAME bench.smoke COMMAND bench_raft "--benchmark_filter=SparseQuery150|DenseUpsampleThenSample/0|CorrBuild<raft::OnDemandCorr>/3/30"
                                   --benchmark_min_time=0.01)
endif()
# --- estimator: vision (include/roft/estimator) ---
roft_test(test_estimator_vision estimator/test_projection_factor.cpp estimator/test_feature_manager.cpp estimator/test_marginalization.cpp)
add_test(NAME estimator.vision COMMAND test_estimator_vision)
# --- estimator: initialization ---
roft_test(test_estimator_init estimator/test_initial_sfm.cpp estimator/test_initial_alignment.cpp)
add_test(NAME estimator.init COMMAND test_estimator_init)
# --- estimator: IMU (include/roft/estimator) ---
roft_test(test_estimator_imu estimator/test_imu_preintegration.cpp estimator/test_imu_factor.cpp estimator/test_pose_manifold.cpp
          estimator/test_gauge.cpp)
add_test(NAME estimator.imu COMMAND test_estimator_imu)
# --- estimator: sliding window ---
roft_test(test_estimator_window estimator/test_sliding_window.cpp)
add_test(NAME estimator.window COMMAND test_estimator_window)

# --- sequence generator (include/roft/sim, issue 3) and trajectory evaluation (include/roft/eval) ---
# sim/CMakeLists.txt is include()d, not add_subdirectory()'d: roft_test() and the source paths in it
# are relative to tests/ (write `roft_test(test_sim sim/test_x.cpp)`), and ROFT_TEST_DATA_DIR stays tests/data.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim/CMakeLists.txt)
  include(${CMAKE_CURRENT_SOURCE_DIR}/sim/CMakeLists.txt)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/eval_metrics.cmake)
  include(eval_metrics.cmake)
endif()
# The window against a full batch solution, with and without marginalization; online td / extrinsic.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/estimator/test_window_consistency.cpp)
  roft_test(test_estimator_consistency estimator/test_window_consistency.cpp)
  add_test(NAME estimator.consistency COMMAND test_estimator_consistency)
endif()
# --- the composition (include/roft/pipeline) ---
roft_test(test_pipeline pipeline/test_odometry.cpp pipeline/test_tracker_choice.cpp)
target_compile_definitions(test_pipeline PRIVATE ROFT_EXAMPLES_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")
add_test(NAME pipeline COMMAND test_pipeline)
# roft_vio (issue 7) on the bundled real EuRoC MH_01 excerpt, both trackers, and its bad inputs.
if(TARGET roft_vio)
  set(_mh01 ${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/MH_01_10s)
  set(_vout ${CMAKE_CURRENT_BINARY_DIR}/roft_vio)
  add_test(NAME examples.roft_vio.klt
           COMMAND sh -c "rm -rf '${_vout}_klt' && $<TARGET_FILE:roft_vio> --tracker klt --out '${_vout}_klt' && for f in trajectory.tum trajectory.csv frames.csv events.txt metrics.json trajectory_xy.png ate_over_time.png; do test -s '${_vout}_klt/'$f || exit 1; done && test $(wc -l < '${_vout}_klt/frames.csv') -eq 201")
  # VINS-Mono's published run scores 0.004-0.005 m (SE3) over this window; the bound is 0.02 m (issue 7).
  set_tests_properties(examples.roft_vio.klt PROPERTIES PASS_REGULAR_EXPRESSION
    "0 reset\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[01][0-9][0-9] m")
  # The default RAFT tracker (anchored refinement with affine-warped anchors and drop under noise-relative
  # gates, KD-tree + F-RANSAC; docs/frontend.md sections 6, 8 and 11): 0.0037 m over these 120 frames, 0.0049
  # over all 200 (translated anchors, the default before 2026-12-24: 0.0040 / 0.0054; with the absolute gates
  # of before 0.0051 / 0.0057; the paper's tracker 0.0082 / 0.0144, KLT 0.0051 over 200).
  # It tracks every image (120 here); with --track published (docs/frontend.md section 14) only the 60 the
  # estimator is given: 0.0045 m over these 120 frames (every image 0.0037), Zen 5.
  # The sanitized build (ROFT_SANITIZE: scripts/test_sanitized.sh) runs RAFT 6x slower per core: its
  # RAFT runs of roft_vio take the first 50 images (the estimator initializes at image 20), the same checks.
  if(ROFT_SANITIZE)
    set(_raft_n 50)
  else()
    set(_raft_n 120)
  endif()
  math(EXPR _raft_half "${_raft_n} / 2")
  add_test(NAME examples.roft_vio.raft
           COMMAND $<TARGET_FILE:roft_vio> --tracker raft --frames ${_raft_n} --out ${_vout}_raft)
  set_tests_properties(examples.roft_vio.raft PROPERTIES PASS_REGULAR_EXPRESSION
    "tracker raft \\(refined, anchored, drop\\), KD-tree \\+ F-RANSAC rejectors.*${_raft_n} images in .* \\(${_raft_n} tracked, .*0 reset\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[01][0-9][0-9] m")
  add_test(NAME examples.roft_vio.raft_track_published
           COMMAND $<TARGET_FILE:roft_vio> --tracker raft --track published --frames ${_raft_n} --out ${_vout}_raft_published)
  set_tests_properties(examples.roft_vio.raft_track_published PROPERTIES PASS_REGULAR_EXPRESSION
    "${_raft_n} images in .* \\(${_raft_half} tracked, .*\\(${_raft_half} published, 0 held.*0 reset\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[01][0-9][0-9] m")
  # Live (--realtime): the images come at their timestamps and a stale one is dropped. RAFT tracking every
  # image takes 65-69 ms per image on the Zen 5 (the camera gives one every 50 ms), so some are dropped:
  # 75 of 200 there, ATE 0.0049 m as offline (the estimator takes 10 of the 20 Hz anyway). Its outcome
  # depends on the machine's load, so it runs alone (RUN_SERIAL): beside another RAFT test under ctest -j2
  # RAFT took 700 ms per image, dropped 74 of 80 and never initialized. 120 images (6 s) leave the
  # initialization room on a slower machine (the Xeon's 176 ms per image).
  # The sanitized build: KLT (RAFT there takes 2 s per image on one core) with the stream's clock at 0.2x, so
  # that it too drops some images.
  if(ROFT_SANITIZE)
    set(_rt_args --tracker klt --realtime-speed 0.2)
  else()
    set(_rt_args --tracker raft)
  endif()
  add_test(NAME examples.roft_vio.realtime
           COMMAND $<TARGET_FILE:roft_vio> ${_rt_args} --realtime --frames 120 --out ${_vout}_realtime)
  set_tests_properties(examples.roft_vio.realtime PROPERTIES RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION
    "0 reset\\(s\\).*--realtime: [1-9][0-9]* of 120 images dropped \\(the next one had arrived\\), [56]\\.[0-9] s of stream in [0-9.]+ s.*ATE \\(SE3\\) rmse 0\\.0[01][0-9][0-9] m")
  # The paper's RAFT tracker (RAFT's flow alone, KD-tree rejector).
  add_test(NAME examples.roft_vio.raft_paper
           COMMAND $<TARGET_FILE:roft_vio> --tracker raft --refine off --rejector kdtree --frames ${_raft_n} --out ${_vout}_paper)
  set_tests_properties(examples.roft_vio.raft_paper PROPERTIES PASS_REGULAR_EXPRESSION
    "tracker raft, KD-tree rejector.*0 reset\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[01][0-9][0-9] m")
  # The anchored refinement without drop, KD-tree alone: 0.0065 m over these 120 frames with affine anchors
  # (2026-12-24; 0.0051 with translated ones, 2026-12-21, noise-relative gates); with the absolute gates and
  # translated anchors over all 200 frames 0.0083 m (RAFT alone 0.0144, RefinedFlow 0.0096, KLT 0.0050; docs/frontend.md).
  add_test(NAME examples.roft_vio.refine_anchor
           COMMAND $<TARGET_FILE:roft_vio> --tracker raft --refine anchor --rejector kdtree --frames ${_raft_n} --out ${_vout}_anchor)
  set_tests_properties(examples.roft_vio.refine_anchor PROPERTIES PASS_REGULAR_EXPRESSION
    "tracker raft \\(refined, anchored\\), KD-tree rejector.*0 reset\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[01][0-9][0-9] m")
  # What a user reads: no glog preamble, no Ceres warnings for the initialization's expected failed
  # steps (reported as events), no reader warnings on the bundled excerpt.
  set_tests_properties(examples.roft_vio.raft examples.roft_vio.raft_paper examples.roft_vio.klt PROPERTIES FAIL_REGULAR_EXPRESSION
    "InitGoogleLogging|Linear solver failure|warning:")
  # A 1 s blackout (images 100-119 black) in the bundled excerpt: the default RAFT tracker holds the 20
  # frames (docs/frontend.md section 10), the estimator bridges them on the IMU, no reset: 0.0049 m over
  # 200 frames on the Zen 5 (every frame tracked, --hold-contrast 0: 0.0491 m); KLT with the hold 0.0046
  # m, without it (VINS-Mono) a reset at 6.0 s ("only 0 features tracked") and 0.1233 m.
  # The sanitized build: the blackout at images 40-59 and RAFT over the first 80.
  set(_bo ${CMAKE_CURRENT_BINARY_DIR}/roft_vio_blackout)
  if(ROFT_SANITIZE)
    set(_bo_from 40)
    set(_bo_raft_n 80)
  else()
    set(_bo_from 100)
    set(_bo_raft_n 160)
  endif()
  add_test(NAME examples.roft_vio.blackout_data
           COMMAND ${ROFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_faults.py ${_mh01} ${_bo}_data blackout ${_bo_from} 20)
  set_tests_properties(examples.roft_vio.blackout_data PROPERTIES FIXTURES_SETUP roft_vio_blackout)
  add_test(NAME examples.roft_vio.blackout
           COMMAND $<TARGET_FILE:roft_vio> --dataset ${_bo}_data --tracker raft --frames ${_bo_raft_n} --out ${_bo}_raft)
  add_test(NAME examples.roft_vio.blackout_klt
           COMMAND $<TARGET_FILE:roft_vio> --dataset ${_bo}_data --tracker klt --hold-contrast 2 --out ${_bo}_klt)
  set_tests_properties(examples.roft_vio.blackout examples.roft_vio.blackout_klt PROPERTIES
    FIXTURES_REQUIRED roft_vio_blackout
    PASS_REGULAR_EXPRESSION "20 held, 0 unreadable\\).*, 0 reset\\(s\\), 0 dropped frame\\(s\\), 0 vision gap\\(s\\).*ATE \\(SE3\\) rmse 0\\.00[0-9][0-9] m")
  # roft_track holds the same frames and says so.
  add_test(NAME examples.roft_track.blackout
           COMMAND $<TARGET_FILE:roft_track> ${_bo}_data --flow klt --hold-contrast 2 --frames 130 --no-images --out ${_bo}_track)
  set_tests_properties(examples.roft_track.blackout PROPERTIES FIXTURES_REQUIRED roft_vio_blackout
    PASS_REGULAR_EXPRESSION "130 frames.*; 20 frame\\(s\\) held \\(--hold-contrast 2\\)")
  roft_cli_error_test(examples.roft_track.bad_hold_contrast 2 "--hold-contrast expects a contrast in DN in \\[0, 255\\], got '-1'"
    "$<TARGET_FILE:roft_track> '${_v101}' --hold-contrast -1")
  # A run killed (SIGKILL) once it has written 30 poses leaves a valid trajectory.tum of every pose so far,
  # and no partial final file (metrics.json is written at the end, atomically).
  add_test(NAME examples.roft_vio.killed
           COMMAND sh -c "rm -rf '${_vout}_killed' && { $<TARGET_FILE:roft_vio> --tracker klt --out '${_vout}_killed' > /dev/null 2>&1 & p=$!; i=0; while [ $(cat '${_vout}_killed/trajectory.tum' 2>/dev/null | grep -c '^1') -lt 30 ] && [ $i -lt 1200 ]; do sleep 0.1; i=$((i+1)); done; kill -9 $p; wait $p; } ; echo killed with $(grep -c '^1' '${_vout}_killed/trajectory.tum') poses; test ! -e '${_vout}_killed/metrics.json' && $<TARGET_FILE:roft_eval> '${_mh01}/groundtruth.tum' '${_vout}_killed/trajectory.tum'")
  set_tests_properties(examples.roft_vio.killed PROPERTIES PASS_REGULAR_EXPRESSION "killed with [3-8][0-9] poses.*ATE")
  # SIGINT / SIGTERM midway: the run stops after the frame in progress, writes every file for what it read
  # (metrics.json says so; frames.csv has one row per image tracked) and exits 130 / 143.
  foreach(_sig INT TERM)
    set(_iout ${_vout}_sig${_sig})
    add_test(NAME examples.roft_vio.interrupted_${_sig}
             COMMAND sh -c "rm -rf '${_iout}' && { $<TARGET_FILE:roft_vio> --tracker klt --out '${_iout}' > '${_iout}.log' 2>&1 & p=$!; i=0; while [ $(cat '${_iout}/trajectory.tum' 2>/dev/null | grep -c '^1') -lt 30 ] && [ $i -lt 1200 ]; do sleep 0.1; i=$((i+1)); done; kill -${_sig} $p; wait $p; echo rc=$?; } ; cat '${_iout}.log'; grep -E '\"(images|interrupted|matched)\"' '${_iout}/metrics.json' | tr -d '\n'; echo; n=$(sed -n 's/.*\"images\": \\([0-9]*\\).*/\\1/p' '${_iout}/metrics.json'); rows=$(($(wc -l < '${_iout}/frames.csv') - 1)); [ \"$rows\" -eq \"$n\" ] && [ \"$n\" -lt 200 ] && echo frames.csv has a row for each of the $n images read; $<TARGET_FILE:roft_eval> '${_mh01}/groundtruth.tum' '${_iout}/trajectory.tum'")
  endforeach()
  set_tests_properties(examples.roft_vio.interrupted_INT PROPERTIES PASS_REGULAR_EXPRESSION
    "rc=130.*interrupted by SIGINT after [0-9]+ of 200 images.*\"images\": [0-9]+,.*\"interrupted\": \"SIGINT\".*frames.csv has a row for each of the [0-9]+ images read.*ATE")
  set_tests_properties(examples.roft_vio.interrupted_TERM PROPERTIES PASS_REGULAR_EXPRESSION
    "rc=143.*interrupted by SIGTERM after [0-9]+ of 200 images.*\"interrupted\": \"SIGTERM\".*frames.csv has a row for each of the [0-9]+ images read.*ATE")
  # Faults in the stream (docs/robustness.md; tests/make_faults.py on the bundled excerpt), each through the
  # whole odometry. Measured on the Zen 5 (clean: KLT 0.0051 m, RAFT 0.0049): a 2 s gap in the images (40
  # removed from 5 s on) KLT 0.0144 m (its tracks across the gap, which the IMU contradicts, restarted: a
  # vision gap event; kept, as before, 0.2251); a 2 s blackout (black frames, held) RAFT 0.0110 (tracks kept);
  # an unreadable image 0.0049; a duplicated image row 0.0051; image rows out of order, sorted 0.0051; a 0.5 s
  # IMU gap 0.0059; 10 NaN IMU samples skipped 0.0050; the IMU clipped to +-7 m/s^2, +-0.2 rad/s for 1 s
  # (271 values) 0.0307; IMU rows out of order, sorted 0.0051; a duplicated IMU row 0.0051.
  # The sanitized build runs each over the first 140 images (the faults are at image 100 or 5 s).
  set(_fo ${CMAKE_CURRENT_BINARY_DIR}/roft_vio_fault)
  if(ROFT_SANITIZE)
    set(_fault_frames "--frames 140")
  else()
    set(_fault_frames "")
  endif()
  function(roft_fault_test name fault args regex)
    add_test(NAME examples.roft_vio.fault_${name}
             COMMAND sh -c "${ROFT_PYTHON} '${CMAKE_CURRENT_SOURCE_DIR}/make_faults.py' '${_mh01}' '${_fo}_${name}_data' ${fault} && $<TARGET_FILE:roft_vio> --dataset '${_fo}_${name}_data' ${_fault_frames} ${args} --out '${_fo}_${name}' 2>&1; echo rc=$?")
    set_tests_properties(examples.roft_vio.fault_${name} PROPERTIES PASS_REGULAR_EXPRESSION "${regex}")
  endfunction()
  # ATE bounds: the clean runs score 0.005, the faults' worst 0.0307; a slower machine's solver-time cutoff
  # (max_solver_time) moves the figures a little, so the bounds are 0.03 and, for the gaps, 0.05 m (the
  # tracks kept across them: 0.0793-0.2251).
  set(_ok ", 0 reset\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[0-2][0-9][0-9] m.*rc=0")
  roft_fault_test(image_gap "image-gap 100 40" "--tracker klt"
    "vision gap: 2\\.10 s after the previous frame: the IMU contradicts the tracks across the gap.*, 0 reset\\(s\\), 0 dropped frame\\(s\\), 1 vision gap\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[0-4][0-9][0-9] m.*rc=0")
  # RAFT's tracks across the 2 s blackout: with the translated anchors (before 2026-12-24) the IMU contradicted
  # them (a vision gap event, restarted: 0.0157); with the affine anchors they agree with it and are kept
  # (0.0110, Zen 5). Either outcome is the check working; what must hold is no reset and a bounded ATE.
  # (The sanitized build: the 2 s from image 40, RAFT over the first 110 images.)
  if(ROFT_SANITIZE)
    set(_bo2 "blackout 40 40")
    set(_bo2_args "--tracker raft --frames 110")
  else()
    set(_bo2 "blackout 100 40")
    set(_bo2_args "--tracker raft")
  endif()
  roft_fault_test(blackout_2s "${_bo2}" "${_bo2_args}"
    "40 held, 0 unreadable.*, 0 reset\\(s\\), 0 dropped frame\\(s\\), [01] vision gap\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[0-4][0-9][0-9] m.*rc=0")
  roft_fault_test(image_corrupt "image-corrupt 100" "--tracker klt"
    "1403636589763555584.png: cannot decode the image \\(corrupt or not an image file\\); frame skipped.*1 unreadable.*${_ok}")
  roft_fault_test(image_duplicate "image-duplicate 100" "--tracker klt"
    "cam0/data.csv:103: duplicate timestamp 1403636589763555584 \\(already at line 102\\); later row skipped.*${_ok}")
  roft_fault_test(image_unsorted "image-swap 100" "--tracker klt --unsorted sort"
    "cam0/data.csv:103: timestamp 1403636589763555584 is earlier than 1403636589813555456 at line 102; rows sorted by timestamp.*${_ok}")
  roft_fault_test(imu_gap "imu-gap 5 0.5" "--tracker klt" "${_ok}")
  roft_fault_test(imu_nan_error "imu-nan 5 10" "--tracker klt"
    "imu0/data.csv:1202: field 2 \\(w_x\\): expected a finite number, got 'nan'.*rc=1")
  roft_fault_test(imu_nan "imu-nan 5 10" "--tracker klt --bad-rows skip"
    "imu0/data.csv:1202: field 2 \\(w_x\\): expected a finite number, got 'nan'; row skipped \\(and 9 more in this file\\).*${_ok}")
  roft_fault_test(imu_saturated "imu-saturate 6 1 7 0.2" "--tracker klt"
    ", 0 reset\\(s\\).*ATE \\(SE3\\) rmse 0\\.0[0-4][0-9][0-9] m.*rc=0")
  roft_fault_test(imu_unsorted_error "imu-swap 5" "--tracker klt"
    "imu0/data.csv:1203: timestamp 1403636589763559936 is earlier than 1403636589768560128 at line 1202; expected increasing timestamps.*rc=1")
  roft_fault_test(imu_unsorted "imu-swap 5" "--tracker klt --unsorted sort" "rows sorted by timestamp.*${_ok}")
  roft_fault_test(imu_duplicate "imu-duplicate 5" "--tracker klt"
    "imu0/data.csv:1203: duplicate timestamp 1403636589763559936 \\(already at line 1202\\); later row skipped.*${_ok}")
  roft_cli_error_test(examples.roft_vio.bad_bad_rows 2 "--bad-rows expects error or skip, got 'drop'"
    "$<TARGET_FILE:roft_vio> --bad-rows drop")
  roft_cli_error_test(examples.roft_vio.bad_vision_gap 2 "--vision-gap expects a time in s in \\[0, 3600\\] \\(0: off\\), got '-1'"
    "$<TARGET_FILE:roft_vio> --vision-gap -1")
  roft_cli_error_test(examples.roft_vio.bad_unsorted 2 "--unsorted expects error or sort, got 'yes'"
    "$<TARGET_FILE:roft_vio> --unsorted yes")
  roft_cli_error_test(examples.roft_vio.bad_track 2 "--track expects all or published, got 'half'"
    "$<TARGET_FILE:roft_vio> --track half")
  roft_cli_error_test(examples.roft_vio.bad_realtime_speed 2 "--realtime-speed expects a speed factor in \\[0.001, 1000\\], got '0'"
    "$<TARGET_FILE:roft_vio> --realtime --realtime-speed 0")
  roft_cli_error_test(examples.roft_vio.realtime_speed_alone 2 "--realtime-speed has no effect without --realtime"
    "$<TARGET_FILE:roft_vio> --realtime-speed 0.5")
  roft_cli_error_test(examples.roft_vio.track_published_klt 2 "--track published: only the RAFT tracker's flow spans skipped images"
    "$<TARGET_FILE:roft_vio> --tracker klt --track published")
  # --replay: the estimator alone on a recorded features.csv reproduces the tracked run bit for bit.
  add_test(NAME examples.roft_vio.replay
           COMMAND sh -c "rm -rf '${_vout}_rec' '${_vout}_rep' && $<TARGET_FILE:roft_vio> --tracker klt --frames 100 --features --out '${_vout}_rec' > /dev/null && $<TARGET_FILE:roft_vio> --frames 100 --replay '${_vout}_rec/features.csv' --out '${_vout}_rep' && cmp '${_vout}_rec/trajectory.csv' '${_vout}_rep/trajectory.csv' && cmp '${_vout}_rec/events.txt' '${_vout}_rep/events.txt' && echo replay identical")
  set_tests_properties(examples.roft_vio.replay PROPERTIES PASS_REGULAR_EXPRESSION "tracker replay.*replay identical")
  roft_cli_error_test(examples.roft_vio.replay_bad_header 1 "_badhdr.csv:1: expected the header 'timestamp_ns,id,u,v,x,y,vx,vy,track_count'"
    "printf 'timestamp_ns,id,u,v\\n' > '${_vout}_badhdr.csv' && $<TARGET_FILE:roft_vio> --replay '${_vout}_badhdr.csv' --out '${_vout}_bad'")
  roft_cli_error_test(examples.roft_vio.replay_bad_field 1 "_badfld.csv:3: field 6 \\(y\\) is not a number"
    "printf 'timestamp_ns,id,u,v,x,y,vx,vy,track_count\\n1403636579763555584,0,1,2,0.1,0.2,0,0,1\\n1403636579763555584,1,1,2,0.1,zero,0,0,1\\n' > '${_vout}_badfld.csv' && $<TARGET_FILE:roft_vio> --replay '${_vout}_badfld.csv' --out '${_vout}_bad'")
  roft_cli_error_test(examples.roft_vio.replay_other_dataset 1 "_other.csv: timestamp 17 is not an image of "
    "printf 'timestamp_ns,id,u,v,x,y,vx,vy,track_count\\n17,0,1,2,0.1,0.2,0,0,1\\n' > '${_vout}_other.csv' && $<TARGET_FILE:roft_vio> --replay '${_vout}_other.csv' --out '${_vout}_bad'")
  # bench/replay_runs.py on a one-run runs folder (RUNS/SEED/SEQUENCE/TRACKER, DATA/SEED/SEQUENCE): a config
  # variant that changes nothing reproduces the run (same binary, same ATE to the digit), one that disables
  # the scale check still runs; a key the config lacks is refused by name.
  set(_rr ${CMAKE_CURRENT_BINARY_DIR}/replay_runs)
  # The tool and the binary it replays with; RUNS OUT --set ... follow.
  set(_replay_runs "'${ROFT_PYTHON}' '${PROJECT_SOURCE_DIR}/bench/replay_runs.py' --build '$<TARGET_FILE_DIR:roft_vio>/..'")
  add_test(NAME bench.replay_runs
           COMMAND sh -c "rm -rf '${_rr}' && mkdir -p '${_rr}/runs/s1/mh01' '${_rr}/data/s1' && ln -s '${_mh01}' '${_rr}/data/s1/mh01' && $<TARGET_FILE:roft_vio> --tracker klt --features --dataset '${_mh01}' --out '${_rr}/runs/s1/mh01/klt' > /dev/null && ${_replay_runs} '${_rr}/runs' '${_rr}/same' --set max_num_iterations=8 --data '${_rr}/data' && ${_replay_runs} '${_rr}/runs' '${_rr}/nocheck' --set init_max_scale_rel_std=0 --data '${_rr}/data' && test -s '${_rr}/nocheck/s1/mh01/klt/metrics.json'")
  set_tests_properties(bench.replay_runs PROPERTIES PASS_REGULAR_EXPRESSION
    "1 runs replayed: 0 changed.*1 runs replayed")
  roft_cli_error_test(bench.replay_runs.bad_key 1 "euroc_mono_imu.yaml: no top-level key 'max_iterations' to --set"
    "${_replay_runs} '${CMAKE_CURRENT_SOURCE_DIR}' '${_rr}/bad' --set max_iterations=3")
  add_test(NAME examples.roft_vio.help COMMAND roft_vio --help)
  set_tests_properties(examples.roft_vio.help PROPERTIES PASS_REGULAR_EXPRESSION "usage: roft_vio")
  roft_cli_error_test(examples.roft_vio.bad_tracker 2 "--tracker expects raft or klt, got 'orb'"
    "$<TARGET_FILE:roft_vio> --tracker orb")
  roft_cli_error_test(examples.roft_vio.bad_refine 2 "--refine expects off, on, drop, anchor or anchor-drop, got 'yes'"
    "$<TARGET_FILE:roft_vio> --refine yes")
  roft_cli_error_test(examples.roft_vio.bad_refine_smooth 2 "--refine-smooth expects a Gaussian sigma in px in \\[0, 10\\], got '-1'"
    "$<TARGET_FILE:roft_vio> --refine-smooth -1")
  roft_cli_error_test(examples.roft_vio.bad_refine_noise 2 "--refine-noise expects on or off, got 'yes'"
    "$<TARGET_FILE:roft_vio> --refine-noise yes")
  roft_cli_error_test(examples.roft_vio.bad_refine_window 2 "--refine-window expects an integer half size in \\[1, 20\\], got '0'"
    "$<TARGET_FILE:roft_vio> --refine-window 0")
  roft_cli_error_test(examples.roft_vio.bad_refine_window_noise 2 "--refine-window-noise expects a noise level in DN in \\[0, 255\\] \\(0: fixed patches\\), got '-1'"
    "$<TARGET_FILE:roft_vio> --refine-window-noise -1")
  roft_cli_error_test(examples.roft_vio.bad_refine_max_window 2 "--refine-max-window expects an integer half size in \\[1, 20\\], got '21'"
    "$<TARGET_FILE:roft_vio> --refine-max-window 21")
  roft_cli_error_test(examples.roft_vio.refine_window_noise_without_noise 2 "--refine-max-window has no effect with --refine-noise off \\(the patch grows with the estimated noise\\)"
    "$<TARGET_FILE:roft_vio> --refine-noise off --refine-max-window 8")
  roft_cli_error_test(examples.roft_vio.refine_max_window_without_window_noise 2 "--refine-max-window has no effect without --refine-window-noise \\(the patch is --refine-window's\\)"
    "$<TARGET_FILE:roft_vio> --refine-max-window 8")
  roft_cli_error_test(examples.roft_vio.bad_refine_anchor_window 2 "--refine-anchor-window expects grown or fixed, got 'small'"
    "$<TARGET_FILE:roft_vio> --refine-anchor-window small")
  roft_cli_error_test(examples.roft_vio.bad_refine_max_drop 2 "--refine-max-drop expects a fraction in \\[0, 1\\], got '1.5'"
    "$<TARGET_FILE:roft_vio> --refine-max-drop 1.5")
  roft_cli_error_test(examples.roft_vio.bad_refine_max_flat 2 "--refine-max-flat expects a number of frames in \\[-1, 1000\\] \\(-1: flat tracks kept\\), got '-2'"
    "$<TARGET_FILE:roft_vio> --refine-max-flat -2")
  # An option that cannot take effect is an error, not silently ignored.
  roft_cli_error_test(examples.roft_vio.refine_option_on_klt 2 "--refine-window has no effect: the refinement is the RAFT tracker's"
    "$<TARGET_FILE:roft_vio> --tracker klt --refine-window 7")
  roft_cli_error_test(examples.roft_vio.refine_max_flat_without_drop 2 "--refine-max-flat has no effect with --refine anchor \\(it is anchor-drop's\\)"
    "$<TARGET_FILE:roft_vio> --refine anchor --refine-max-flat 2")
  roft_cli_error_test(examples.roft_vio.bad_refine_warp 2 "--refine-warp expects translation, similarity or affine, got 'rigid'"
    "$<TARGET_FILE:roft_vio> --refine-warp rigid")
  roft_cli_error_test(examples.roft_vio.bad_refine_warp_f 2 "--refine-warp-f expects an F statistic in \\[0, 1000\\], got '-1'"
    "$<TARGET_FILE:roft_vio> --refine-warp-f -1")
  roft_cli_error_test(examples.roft_vio.bad_refine_inside 2 "--refine-inside expects a fraction in \\(0, 1\\], got '0'"
    "$<TARGET_FILE:roft_vio> --refine-inside 0")
  roft_cli_error_test(examples.roft_track.bad_refine_inside 2 "--refine-inside expects a fraction in \\(0, 1\\], got '1.5'"
    "$<TARGET_FILE:roft_track> --refine-inside 1.5 ${CMAKE_CURRENT_SOURCE_DIR}/data/euroc/V1_01_mini")
  roft_cli_error_test(examples.roft_vio.bad_refine_veto_anchor 2 "--refine-veto-anchor expects keep or renew, got 'old'"
    "$<TARGET_FILE:roft_vio> --refine-veto-anchor old")
  roft_cli_error_test(examples.roft_vio.refine_veto_anchor_without_drop 2 "--refine-veto-anchor has no effect with --refine anchor \\(it is anchor-drop's\\)"
    "$<TARGET_FILE:roft_vio> --refine anchor --refine-veto-anchor keep")
  roft_cli_error_test(examples.roft_vio.refine_warp_without_anchor 2 "--refine-warp has no effect with --refine drop \\(it is the anchor modes'\\)"
    "$<TARGET_FILE:roft_vio> --refine drop --refine-warp affine")
  roft_cli_error_test(examples.roft_vio.bad_hold_contrast 2 "--hold-contrast expects a contrast in DN in \\[0, 255\\], got '-1'"
    "$<TARGET_FILE:roft_vio> --hold-contrast -1")
  roft_cli_error_test(examples.roft_vio.hold_contrast_with_replay 2 "--hold-contrast has no effect: --replay reads recorded tracks"
    "$<TARGET_FILE:roft_vio> --hold-contrast 2 --replay x.csv")
  roft_cli_error_test(examples.roft_vio.bad_rejector 2 "--rejector expects kdtree, fransac or both, got 'ransac'"
    "$<TARGET_FILE:roft_vio> --rejector ransac")
  roft_cli_error_test(examples.roft_vio.bad_reanchor 2 "--reanchor expects depth or point, got 'anchor'"
    "$<TARGET_FILE:roft_vio> --reanchor anchor")
  roft_cli_error_test(examples.roft_vio.bad_init_frames 2 "--init-frames expects window or all, got 'some'"
    "$<TARGET_FILE:roft_vio> --init-frames some")
  roft_cli_error_test(examples.roft_vio.no_imu 1 "imu0/data.csv: missing \\(imu0 is mandatory\\)"
    "rm -rf '${_vout}_noimu' && mkdir -p '${_vout}_noimu/mav0' && ln -s '${_mh01}/mav0/cam0' '${_vout}_noimu/mav0/cam0' && $<TARGET_FILE:roft_vio> --dataset '${_vout}_noimu' --out '${_vout}_noimu/out'")
  roft_cli_error_test(examples.roft_vio.wrong_image_size 1 "image is 752x480, the config .* says 640x480"
    "sed 's/^image_width: 752/image_width: 640/' '${PROJECT_SOURCE_DIR}/examples/config/euroc_mono_imu.yaml' > '${_vout}_640.yaml' && $<TARGET_FILE:roft_vio> --tracker klt --frames 3 --config '${_vout}_640.yaml' --out '${_vout}_640'")
  roft_cli_error_test(examples.roft_vio.unsorted 1 "cam0/data.csv:3: "
    "rm -rf '${_vout}_unsorted' && mkdir -p '${_vout}_unsorted/mav0/cam0' && ln -s '${_mh01}/mav0/imu0' '${_vout}_unsorted/mav0/imu0' && ln -s '${_mh01}/mav0/cam0/data' '${_vout}_unsorted/mav0/cam0/data' && cp '${_mh01}/mav0/cam0/sensor.yaml' '${_vout}_unsorted/mav0/cam0/' && (sed -n 1p '${_mh01}/mav0/cam0/data.csv'; sed -n 3p '${_mh01}/mav0/cam0/data.csv'; sed -n 2p '${_mh01}/mav0/cam0/data.csv'; sed -n 4,20p '${_mh01}/mav0/cam0/data.csv') > '${_vout}_unsorted/mav0/cam0/data.csv' && $<TARGET_FILE:roft_vio> --dataset '${_vout}_unsorted' --out '${_vout}_unsorted/out'")
endif()
# DIAGNOSTIC (issue 4's scale drift, docs/estimator.md): not a test and not built by default
# (cmake --build ... --target diag_scale), run by hand (see the file's header).
roft_test(diag_scale estimator/diag_scale.cpp)
set_target_properties(diag_scale PROPERTIES EXCLUDE_FROM_ALL ON)

# The fuzz targets' seeds and past findings, replayed once (tests/fuzz/README.md); the fuzzing
# itself is scripts/fuzz.sh.
if(NOT ROFT_FUZZ)
  add_subdirectory(fuzz)
endif()

# The sanitized build's run (scripts/test_sanitized.sh) gives each test one OpenMP thread, two tests at a
# time (clang's OpenMP spins 200 ms at each barrier: two 2-thread tests on 2 cores ran 20x slower); the
# RAFT suites keep two threads, so the sanitizers see the kernels' parallel paths (a thread's own slice
# of a buffer) as well.
if(ROFT_SANITIZE)
  set(_raft_suites raft.layers raft.video raft.small)
  if(_torch)
    list(APPEND _raft_suites raft.large)
  endif()
  set_tests_properties(${_raft_suites} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;KMP_BLOCKTIME=0")
endif()
