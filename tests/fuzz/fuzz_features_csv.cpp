// libFuzzer target: the features.csv reader behind roft_vio --replay (examples/common/features_csv.hpp).
#include "fuzz_input.hpp"
#include "common/features_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = roft::fuzz::write_input(data, size, ".csv");
  roft::fuzz::expect_parse_or_error([&] { roft::examples::read_feature_csv(path); });
  return 0;
}
