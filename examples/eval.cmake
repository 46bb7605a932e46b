# roft_eval: trajectory evaluation with evo's definitions (include/roft/eval, docs/evaluation.md).
# Included from examples/CMakeLists.txt.
add_executable(roft_eval ${CMAKE_CURRENT_LIST_DIR}/roft_eval.cpp)
target_link_libraries(roft_eval PRIVATE roft::roft roft_build_flags)
# roft_compare: several estimates against one ground truth in the same figures (docs/results.md).
add_executable(roft_compare ${CMAKE_CURRENT_LIST_DIR}/roft_compare.cpp)
target_link_libraries(roft_compare PRIVATE roft::roft roft_build_flags)
