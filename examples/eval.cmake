# roft_eval: trajectory evaluation with evo's definitions (include/roft/eval, docs/evaluation.md).
# Included from examples/CMakeLists.txt.
add_executable(roft_eval ${CMAKE_CURRENT_LIST_DIR}/roft_eval.cpp)
target_link_libraries(roft_eval PRIVATE roft::roft roft_build_flags)
