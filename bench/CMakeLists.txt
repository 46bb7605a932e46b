find_package(benchmark REQUIRED)

add_executable(bench_raft bench_raft.cpp)
target_link_libraries(bench_raft PRIVATE roft::roft roft_build_flags benchmark::benchmark)
target_compile_definitions(bench_raft PRIVATE ROFT_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                              ROFT_WEIGHTS_DIR="${PROJECT_SOURCE_DIR}/weights"
                                              ROFT_GENERATED_DIR="${PROJECT_BINARY_DIR}/tests/generated")
