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

roft_test(test_core core/test_tensor.cpp)
add_test(NAME core COMMAND test_core)
roft_test(test_raft raft/test_raft_small.cpp raft/test_raft_large.cpp raft/test_weights.cpp raft/test_layers.cpp)
add_test(NAME raft.layers COMMAND test_raft --test-suite=raft_layers)
roft_test(test_io io/test_safetensors.cpp io/test_flo.cpp)
add_test(NAME io COMMAND test_io)
add_test(NAME raft.small COMMAND test_raft --test-suite=raft_small)

if(_torch)
  add_test(NAME weights_tools.make_large_reference
           COMMAND ${ROFT_PYTHON} ${PROJECT_SOURCE_DIR}/weights_tools/make_reference.py large --out ${ROFT_GENERATED_DIR})
  set_tests_properties(weights_tools.make_large_reference PROPERTIES FIXTURES_SETUP raft_large_reference)
  add_test(NAME raft.large COMMAND test_raft --test-suite=raft_large)
  set_tests_properties(raft.large PROPERTIES FIXTURES_REQUIRED raft_large_reference)
endif()

# From the checkpoint to the flow, afresh: convert ../shared's RAFT-small, regenerate the PyTorch
# references with it, and run the RAFT-small suite on both (the committed files must not be needed).
if(_torch)
  if(NOT EXISTS ${ROFT_SHARED_DIR}/weights/raft-small.pth)
    message(FATAL_ERROR "roft: ROFT_TORCH_TESTS needs the checkpoints in ROFT_SHARED_DIR (${ROFT_SHARED_DIR}/weights); "
                        "set -DROFT_SHARED_DIR=... or -DROFT_TORCH_TESTS=OFF")
  endif()
  add_test(NAME weights_tools.converter COMMAND ${ROFT_PYTHON} ${PROJECT_SOURCE_DIR}/weights_tools/test_weights_tools.py)
  set_tests_properties(weights_tools.converter PROPERTIES ENVIRONMENT "ROFT_SHARED_DIR=${ROFT_SHARED_DIR}")
  set(_small ${ROFT_GENERATED_DIR}/small)
  add_test(NAME weights_tools.make_small_reference
           COMMAND sh -c "mkdir -p '${_small}' && '${ROFT_PYTHON}' '${PROJECT_SOURCE_DIR}/weights_tools/convert_checkpoint.py' '${ROFT_SHARED_DIR}/weights/raft-small.pth' '${_small}/raft-small.safetensors' && '${ROFT_PYTHON}' '${PROJECT_SOURCE_DIR}/weights_tools/make_reference.py' small --weights '${_small}/raft-small.safetensors' --data '${CMAKE_CURRENT_SOURCE_DIR}/data' --out '${_small}'")
  set_tests_properties(weights_tools.make_small_reference PROPERTIES FIXTURES_SETUP raft_small_reference)
  add_test(NAME raft.small.regenerated COMMAND test_raft --test-suite=raft_small)
  set_tests_properties(raft.small.regenerated PROPERTIES FIXTURES_REQUIRED raft_small_reference
    ENVIRONMENT "ROFT_SMALL_WEIGHTS=${_small}/raft-small.safetensors;ROFT_SMALL_REF_DIR=${_small}")
endif()

# The installed package works for a user's project (find_package(roft CONFIG REQUIRED)).
add_test(NAME install.consumer
         COMMAND ${CMAKE_COMMAND} -DBINARY_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check_install.cmake)
