// libFuzzer target: the simulator's scenario files (sim/scenario.hpp), as roft_simulate reads them.
#include "fuzz_input.hpp"
#include "roft/sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = roft::fuzz::write_input(data, size, ".json");
  roft::fuzz::expect_parse_or_error([&] { roft::sim::read_scenario(path); });
  return 0;
}
