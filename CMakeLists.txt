cmake_minimum_required(VERSION 3.25)
project(roft VERSION 0.1.0 DESCRIPTION "Robust visual-inertial odometry with a CPU RAFT front end" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ROFT_BUILD_TESTS "Build the doctest suite" ${PROJECT_IS_TOP_LEVEL})
option(ROFT_BUILD_EXAMPLES "Build the example programs" ${PROJECT_IS_TOP_LEVEL})
option(ROFT_BUILD_BENCHMARKS "Build the Google Benchmark targets" ${PROJECT_IS_TOP_LEVEL})
option(ROFT_NATIVE "Compile roft's own tests, examples and benchmarks with -march=native" ON)
option(ROFT_SANITIZE "Build roft's own tests, examples and benchmarks with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ROFT_FUZZ "Build the libFuzzer targets (tests/fuzz; clang only) instead of the replay tests" OFF)
set(ROFT_TORCH_TESTS "AUTO" CACHE STRING "Tests that run Debian's PyTorch (/usr/bin/python3): ON, OFF or AUTO")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video calib3d)
find_package(Ceres 2.1 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(yaml-cpp 0.7 REQUIRED)   # io/: the YAML files (calibrations, VINS configs)

# --- the library: header-only, one INTERFACE target per folder of include/roft ------------------
# roft::<module> (target roft_lib_<module>) carries only what the module's headers include: the
# modules below it and its own packages (tests/check_module_deps.py checks every header's includes
# against this table; header.self_contained compiles every header alone against its module's
# target). roft::roft is all of them.
set(ROFT_MODULES "")
function(roft_module name)
  cmake_parse_arguments(M "" "" "MODULES;LIBRARIES" ${ARGN})
  add_library(roft_lib_${name} INTERFACE)
  add_library(roft::${name} ALIAS roft_lib_${name})
  set_target_properties(roft_lib_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(roft_lib_${name} INTERFACE
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(roft_lib_${name} INTERFACE cxx_std_20)
  list(TRANSFORM M_MODULES PREPEND roft_lib_ OUTPUT_VARIABLE _mods)
  target_link_libraries(roft_lib_${name} INTERFACE ${_mods} ${M_LIBRARIES})
  set(ROFT_MODULES ${ROFT_MODULES} ${name} PARENT_SCOPE)
  set(ROFT_MODULE_DEPS_${name} "${M_MODULES}" PARENT_SCOPE)
  set(ROFT_MODULE_LIBS_${name} "${M_LIBRARIES}" PARENT_SCOPE)
endfunction()
roft_module(core LIBRARIES Eigen3::Eigen OpenMP::OpenMP_CXX)
roft_module(camera MODULES core LIBRARIES Eigen3::Eigen)
roft_module(io MODULES core camera LIBRARIES Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs)
roft_module(raft MODULES core io LIBRARIES Eigen3::Eigen nanoflann::nanoflann OpenMP::OpenMP_CXX)
roft_module(flow MODULES core io raft LIBRARIES Eigen3::Eigen opencv_core opencv_imgproc opencv_video)
roft_module(frontend MODULES core camera flow LIBRARIES Eigen3::Eigen nanoflann::nanoflann opencv_core opencv_imgproc opencv_calib3d)
roft_module(estimator MODULES core io frontend LIBRARIES Eigen3::Eigen Ceres::ceres opencv_core opencv_calib3d)
roft_module(eval MODULES core io LIBRARIES Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs)
roft_module(sim MODULES core camera io estimator LIBRARIES Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs)
roft_module(pipeline MODULES core camera io raft flow frontend estimator LIBRARIES opencv_core)
add_library(roft INTERFACE)
add_library(roft::roft ALIAS roft)
list(TRANSFORM ROFT_MODULES PREPEND roft_lib_ OUTPUT_VARIABLE _roft_module_targets)
target_link_libraries(roft INTERFACE ${_roft_module_targets})
# The table, for tests/check_module_deps.py: "module: modules | libraries" per line.
set(_roft_table "")
foreach(m IN LISTS ROFT_MODULES)
  list(JOIN ROFT_MODULE_DEPS_${m} " " _mods)
  list(JOIN ROFT_MODULE_LIBS_${m} " " _libs)
  string(APPEND _roft_table "${m}: ${_mods} | ${_libs}\n")
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/roft_modules.txt "${_roft_table}")

# Flags for roft's own binaries (users choose their own). GCC 12 reports false
# -Wmaybe-uninitialized warnings inside its AVX-512 intrinsics when inlining Eigen 3.4 kernels,
# and false -Wrestrict warnings on std::string concatenation (GCC bug 105329); clang has neither
# warning (and warns about the unknown options), so they are given to GCC only.
set(ROFT_GCC_ONLY_WARNINGS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized;-Wno-restrict>")
add_library(roft_build_flags INTERFACE)
target_compile_options(roft_build_flags INTERFACE -Wall -Wextra ${ROFT_GCC_ONLY_WARNINGS} $<$<BOOL:${ROFT_NATIVE}>:-march=native>)
# ROFT_SANITIZE: GCC or clang (scripts/test_sanitized.sh uses Debian's clang 14 at -O1, cheaper to build).
if(ROFT_SANITIZE)  # every finding is fatal (-fno-sanitize-recover), so a test with one fails
  set(_roft_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_compile_options(roft_build_flags INTERFACE ${_roft_san})
  target_link_options(roft_build_flags INTERFACE ${_roft_san})
endif()

install(TARGETS roft ${_roft_module_targets} EXPORT roftTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(ROFT_INSTALL_WEIGHTSDIR ${CMAKE_INSTALL_DATADIR}/roft/weights)
install(FILES weights/raft-small.safetensors weights/README.md weights/LICENSE-RAFT.txt
        DESTINATION ${ROFT_INSTALL_WEIGHTSDIR})
install(EXPORT roftTargets NAMESPACE roft:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roft)
configure_package_config_file(cmake/roftConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/roftConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roft
                              PATH_VARS ROFT_INSTALL_WEIGHTSDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/roftConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/roftConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/roftConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roft)

# Where roft's programs find the bundled weights: the source tree, then the install prefix.
set(ROFT_DEFAULT_WEIGHTS "${CMAKE_CURRENT_SOURCE_DIR}/weights/raft-small.safetensors")

if(ROFT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(ROFT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(ROFT_FUZZ)  # scripts/fuzz.sh: clang, libFuzzer + ASan + UBSan
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ROFT_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++; "
                        "got ${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER})")
  endif()
  add_subdirectory(tests/fuzz fuzz)
endif()
if(ROFT_BUILD_TESTS)  # last: some tests run the examples and benchmarks
  enable_testing()
  add_subdirectory(tests)
endif()
