# A user's project: finds the installed roft package and builds against roft::roft.
cmake_minimum_required(VERSION 3.25)
project(roft_consumer LANGUAGES CXX)
find_package(roft 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE roft::roft)
target_compile_definitions(consumer PRIVATE ROFT_WEIGHTS="${roft_WEIGHTS_DIR}/raft-small.safetensors")
