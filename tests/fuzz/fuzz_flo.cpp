// libFuzzer target: io::read_flo (Middlebury .flo files).
#include "fuzz_input.hpp"
#include "roft/io/flo.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = roft::fuzz::write_input(data, size, ".flo");
  roft::fuzz::expect_parse_or_error([&] {
    const roft::Tensor t = roft::io::read_flo(path);
    volatile float sink = t.size() > 0 ? t.data()[t.size() - 1] : 0.0f;  // touch the last value
    (void)sink;
  });
  return 0;
}
