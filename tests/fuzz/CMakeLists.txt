# tests/fuzz: one libFuzzer target per parser of user files (README.md here).
#
# Two builds of the same sources:
#  - ROFT_FUZZ=ON (clang only): fuzz_<target>, linked with libFuzzer, ASan and UBSan; scripts/fuzz.sh
#    builds them and runs each for a given time on a copy of its seed corpus.
#  - the ordinary test build (any compiler): fuzz_replay_<target> runs the committed seeds and every
#    past finding (regressions/<target>/) once, as ctest fuzz.<target> (sanitized under ROFT_SANITIZE).
set(ROFT_FUZZ_TARGETS safetensors flo euroc_csv trajectory calibration vins_config features_csv scenario)

foreach(t IN LISTS ROFT_FUZZ_TARGETS)
  if(ROFT_FUZZ)
    set(_exe fuzz_${t})
    add_executable(${_exe} fuzz_${t}.cpp)
    set(_san -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_compile_options(${_exe} PRIVATE ${_san} -g)
    target_link_options(${_exe} PRIVATE ${_san})
  else()
    set(_exe fuzz_replay_${t})
    add_executable(${_exe} fuzz_${t}.cpp replay_main.cpp)
    target_link_libraries(${_exe} PRIVATE roft_build_flags)
    set(_inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
      list(APPEND _inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    endif()
    add_test(NAME fuzz.${t} COMMAND ${_exe} ${_inputs})
    set_tests_properties(fuzz.${t} PROPERTIES PASS_REGULAR_EXPRESSION "inputs replayed, none crashed")
  endif()
  target_link_libraries(${_exe} PRIVATE roft::roft)
  target_include_directories(${_exe} PRIVATE ${PROJECT_SOURCE_DIR}/examples)  # common/features_csv.hpp
endforeach()
