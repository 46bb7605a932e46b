# roft_simulate (issue 3): include()d from examples/CMakeLists.txt.
add_executable(roft_simulate roft_simulate.cpp)
target_link_libraries(roft_simulate PRIVATE roft::roft roft_build_flags)
target_compile_definitions(roft_simulate PRIVATE ROFT_SCENARIOS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")

# roft_relight (issue 19): photometric variants of a recorded sequence (gain jumps, low light).
add_executable(roft_relight roft_relight.cpp)
target_link_libraries(roft_relight PRIVATE roft::roft roft_build_flags)
