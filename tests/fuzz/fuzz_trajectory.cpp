// libFuzzer target: the trajectory readers a user's estimate goes through: io::read_tum_trajectory
// and eval::read_trajectory (TUM or EuRoC CSV, detected), as roft_eval reads them.
#include "fuzz_input.hpp"
#include "roft/eval/trajectory_file.hpp"
#include "roft/io/euroc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = roft::fuzz::write_input(data, size, ".txt");
  roft::fuzz::expect_parse_or_error([&] { roft::io::read_tum_trajectory(path); });
  roft::fuzz::expect_parse_or_error([&] { roft::eval::read_trajectory(path, roft::eval::Duplicates::keep); });
  roft::fuzz::expect_parse_or_error([&] { roft::eval::read_trajectory(path, roft::eval::Duplicates::first); });
  return 0;
}
