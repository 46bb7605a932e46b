find_package(doctest REQUIRED)

add_library(roft_test_main OBJECT main.cpp)
target_link_libraries(roft_test_main PUBLIC doctest::doctest)

set(ROFT_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(ROFT_PYTHON /usr/bin/python3)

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

roft_test(test_raft raft/test_raft_small.cpp raft/test_raft_large.cpp)
add_test(NAME raft.small COMMAND test_raft --test-suite=raft_small)

if(_torch)
  add_test(NAME weights_tools.make_large_reference
           COMMAND ${ROFT_PYTHON} ${PROJECT_SOURCE_DIR}/weights_tools/make_reference.py large --out ${ROFT_GENERATED_DIR})
  set_tests_properties(weights_tools.make_large_reference PROPERTIES FIXTURES_SETUP raft_large_reference)
  add_test(NAME raft.large COMMAND test_raft --test-suite=raft_large)
  set_tests_properties(raft.large PROPERTIES FIXTURES_REQUIRED raft_large_reference)
endif()
