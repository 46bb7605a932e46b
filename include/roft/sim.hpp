// roft/sim.hpp — the harsh-environment sequence generator (umbrella header): trajectories with
// exact derivatives, IMU synthesis, a textured room, a ray-casting renderer with lighting effects,
// scenarios and the EuRoC/ASL writer; photometric variants of recorded images (exposure.hpp). See
// docs/simulator.md.
#pragma once

#include "roft/sim/allan_deviation.hpp"
#include "roft/sim/asl_writer.hpp"
#include "roft/sim/bspline.hpp"
#include "roft/sim/exposure.hpp"
#include "roft/sim/imu_synthesizer.hpp"
#include "roft/sim/lighting.hpp"
#include "roft/sim/random.hpp"
#include "roft/sim/renderer.hpp"
#include "roft/sim/scenario.hpp"
#include "roft/sim/scene.hpp"
#include "roft/sim/sequence.hpp"
#include "roft/sim/texture.hpp"
#include "roft/sim/trajectory.hpp"
