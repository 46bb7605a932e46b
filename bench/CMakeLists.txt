find_package(benchmark REQUIRED)

add_executable(bench_raft bench_raft.cpp)
target_link_libraries(bench_raft PRIVATE roft::roft roft_build_flags benchmark::benchmark)
target_compile_definitions(bench_raft PRIVATE ROFT_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                              ROFT_WEIGHTS_DIR="${PROJECT_SOURCE_DIR}/weights"
                                              ROFT_GENERATED_DIR="${PROJECT_BINARY_DIR}/tests/generated")

add_executable(realtime_modes realtime_modes.cpp)
target_link_libraries(realtime_modes PRIVATE roft::roft roft_build_flags)
target_compile_definitions(realtime_modes PRIVATE ROFT_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                                  ROFT_WEIGHTS_DIR="${PROJECT_SOURCE_DIR}/weights")

add_executable(tracker_eval tracker_eval.cpp)
target_link_libraries(tracker_eval PRIVATE roft::roft roft_build_flags)
target_compile_definitions(tracker_eval PRIVATE ROFT_WEIGHTS_DIR="${PROJECT_SOURCE_DIR}/weights"
                                                ROFT_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

add_executable(bench_estimator bench_estimator.cpp)
target_link_libraries(bench_estimator PRIVATE roft::roft roft_build_flags benchmark::benchmark)

add_executable(estimator_real estimator_real.cpp)
target_link_libraries(estimator_real PRIVATE roft::roft roft_build_flags)
target_compile_definitions(estimator_real PRIVATE ROFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_frontend bench_frontend.cpp)
target_link_libraries(bench_frontend PRIVATE roft::roft roft_build_flags benchmark::benchmark)
target_compile_definitions(bench_frontend PRIVATE ROFT_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

add_executable(refine_gates refine_gates.cpp)
target_link_libraries(refine_gates PRIVATE roft::roft roft_build_flags)

# The soak (docs/robustness.md section 6): a long generated stream through pipeline::Odometry, memory and
# drift per minute. Run by hand (30 minutes); ctest runs a 15-second smoke of it.
add_executable(soak soak.cpp)
target_link_libraries(soak PRIVATE roft::roft roft_build_flags)
target_compile_definitions(soak PRIVATE ROFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
