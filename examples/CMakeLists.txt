add_executable(roft_flow roft_flow.cpp)
target_link_libraries(roft_flow PRIVATE roft::roft roft_build_flags)
target_compile_definitions(roft_flow PRIVATE ROFT_DEFAULT_WEIGHTS="${ROFT_DEFAULT_WEIGHTS}")

add_executable(roft_track roft_track.cpp)
target_link_libraries(roft_track PRIVATE roft::roft roft_build_flags)
target_compile_definitions(roft_track PRIVATE ROFT_DEFAULT_WEIGHTS="${ROFT_DEFAULT_WEIGHTS}")
