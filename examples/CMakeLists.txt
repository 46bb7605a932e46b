add_executable(roft_flow roft_flow.cpp)
target_link_libraries(roft_flow PRIVATE roft::roft roft_build_flags)
target_compile_definitions(roft_flow PRIVATE ROFT_DEFAULT_WEIGHTS="${ROFT_DEFAULT_WEIGHTS}")

add_executable(roft_track roft_track.cpp)
target_link_libraries(roft_track PRIVATE roft::roft roft_build_flags)
target_compile_definitions(roft_track PRIVATE ROFT_DEFAULT_WEIGHTS="${ROFT_DEFAULT_WEIGHTS}")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim.cmake)
  include(sim.cmake)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/eval.cmake)
  include(eval.cmake)
endif()

# roft_vio: the whole odometry (issue 7); defaults to the bundled real EuRoC MH_01 excerpt.
add_executable(roft_vio roft_vio.cpp)
target_link_libraries(roft_vio PRIVATE roft::roft roft_build_flags)
target_compile_definitions(roft_vio PRIVATE
  ROFT_DEFAULT_WEIGHTS="${ROFT_DEFAULT_WEIGHTS}"
  ROFT_DEFAULT_DATASET="${PROJECT_SOURCE_DIR}/tests/data/euroc/MH_01_10s"
  ROFT_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/examples/config/euroc_mono_imu.yaml")
