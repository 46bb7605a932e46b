// libFuzzer target: io::SafetensorsFile (the weights format), parsed from memory as read() does
// after loading the file, then every tensor's bytes read through its view.
#include <vector>

#include "fuzz_input.hpp"
#include "roft/io/safetensors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  roft::fuzz::expect_parse_or_error([&] {
    const auto file = roft::io::SafetensorsFile::parse(std::vector<unsigned char>(data, data + size), "fuzz.safetensors");
    volatile unsigned sink = 0;
    for (const auto& t : file.tensors()) {
      for (std::size_t i = 0; i < t.nbytes; ++i) sink = sink + t.bytes[i];  // ASan checks every view
      if (t.dtype == roft::io::DType::F32) sink = sink + static_cast<unsigned>(t.to_floats("fuzz").size());
    }
    for (const auto& [k, v] : file.metadata()) sink = sink + static_cast<unsigned>(k.size() + v.size());
  });
  return 0;
}
