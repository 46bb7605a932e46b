// roft/camera.hpp — umbrella header of the camera models and calibration readers.
#pragma once

#include "roft/camera/calibration_yaml.hpp"
#include "roft/camera/camera.hpp"
#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"
