// tests/sim/sim_test_support.hpp — paths and small helpers shared by the simulator's tests.
#pragma once

#include <doctest/doctest.h>

#include <cstdio>
#include <string>

#include "../test_support.hpp"

namespace roft::test::sim {

/// tests/data (the project's committed test data).
inline std::string project_data_dir() { return roft::test::data_dir(); }
/// examples/scenarios (the committed presets).
inline std::string scenarios_dir() { return ROFT_SIM_SCENARIOS_DIR; }
/// A scratch folder in the build tree.
inline std::string scratch_dir() { return ROFT_SIM_SCRATCH_DIR; }
/// EuRoC cam0's sensor.yaml (intrinsics, distortion, T_BS).
inline std::string euroc_cam0_yaml() { return project_data_dir() + "/euroc/V1_01_mini/mav0/cam0/sensor.yaml"; }

/// A committed full-sequence EuRoC ground truth (tests/data/euroc/groundtruth/NAME, ASL 17 columns).
inline std::string euroc_groundtruth(const std::string& name) { return project_data_dir() + "/euroc/groundtruth/" + name; }

}  // namespace roft::test::sim
