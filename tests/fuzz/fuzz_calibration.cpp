// libFuzzer target: the camera calibration readers (io/calibration.hpp): the YAML reader
// (io/internal/yaml.hpp over yaml-cpp) and the four formats (EuRoC sensor.yaml, Kalibr camchain, VINS camera YAML, AirVO stereo),
// each detected as read_camera_calibration and roft_vio do, read as both camera models; the
// first byte picks the Kalibr camera / AirVO side, the rest is the file.
#include "fuzz_input.hpp"
#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"
#include "roft/io/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const names[4] = {"", "cam1", "RIGHT", "cam0"};
  const std::string camera = names[data[0] % 4];
  const std::string path = roft::fuzz::write_input(data + 1, size - 1, ".yaml");
  using namespace roft::io;
  using roft::camera::Equidistant;
  using roft::camera::PinholeRadtan;
  roft::fuzz::expect_parse_or_error([&] { detect_calibration_format(path); });
  roft::fuzz::expect_parse_or_error([&] { detect_camera_model(path, camera); });
  roft::fuzz::expect_parse_or_error([&] { read_camera_calibration<PinholeRadtan<double>>(path, camera); });
  roft::fuzz::expect_parse_or_error([&] { read_camera_calibration<Equidistant<double>>(path, camera); });
  return 0;
}
