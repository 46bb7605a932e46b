// libFuzzer target: the VINS-Mono / VINS-Fusion config reader (io/vins_config.hpp) and UMA-VI's
// profile on it (io/uma_vi.hpp). The camera file a config names is resolved beside it and read
// when the config parses (none exists beside the fuzz input unless the input names itself).
#include "fuzz_input.hpp"
#include "roft/camera/pinhole_radtan.hpp"
#include "roft/io/uma_vi.hpp"
#include "roft/io/vins_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = roft::fuzz::write_input(data, size, ".yaml");
  roft::fuzz::expect_parse_or_error([&] {
    const roft::io::VinsConfig c = roft::io::read_vins_config(path);
    c.camera<roft::camera::PinholeRadtan<double>>();
  });
  roft::fuzz::expect_parse_or_error([&] { roft::io::read_uma_vi_profile(path); });
  return 0;
}
