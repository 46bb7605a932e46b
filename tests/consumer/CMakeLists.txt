# A user's project: finds the installed roft package and builds against it.
#   ROFT_CONSUMER_RAFT_ONLY=ON: find_package(roft COMPONENTS raft), the RAFT user (main.cpp) linked to
#   roft::raft alone; check_install.cmake configures it with Ceres unfindable
#   (CMAKE_DISABLE_FIND_PACKAGE_Ceres), as on a system without it.
#   OFF: find_package(roft), main.cpp and the whole-pipeline user (main_full.cpp) linked to roft::roft.
cmake_minimum_required(VERSION 3.25)
project(roft_consumer LANGUAGES CXX)
option(ROFT_CONSUMER_RAFT_ONLY "Only the RAFT component" OFF)
if(ROFT_CONSUMER_RAFT_ONLY)
  find_package(roft 0.1 CONFIG REQUIRED COMPONENTS raft)
  add_executable(consumer main.cpp)
  target_link_libraries(consumer PRIVATE roft::raft)
  if(TARGET Ceres::ceres)
    message(FATAL_ERROR "roft's RAFT component found Ceres")
  endif()
else()
  find_package(roft 0.1 CONFIG REQUIRED)
  add_executable(consumer main.cpp)
  target_link_libraries(consumer PRIVATE roft::roft)
  add_executable(consumer_full main_full.cpp)
  target_link_libraries(consumer_full PRIVATE roft::roft)
endif()
target_compile_definitions(consumer PRIVATE ROFT_WEIGHTS="${roft_WEIGHTS_DIR}/raft-small.safetensors")
