// roft/camera.hpp — umbrella header of the camera models (the calibration files are read by io/calibration.hpp).
#pragma once

#include "roft/camera/camera.hpp"
#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"
