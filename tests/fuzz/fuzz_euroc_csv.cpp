// libFuzzer target: the EuRoC/ASL CSV readers (io/euroc.hpp): the image list, the IMU and the
// ground truth. The first byte picks the reader and the read policy (malformed rows an error or
// skipped, unsorted an error or sorted, duplicates skipped or an error); the rest is the file.
#include <vector>

#include "fuzz_input.hpp"
#include "roft/io/euroc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t sel = data[0];
  const std::string path = roft::fuzz::write_input(data + 1, size - 1, ".csv");
  roft::io::ReadPolicy policy;
  policy.malformed = (sel & 4) ? roft::io::OnMalformed::skip : roft::io::OnMalformed::error;
  policy.unsorted = (sel & 8) ? roft::io::OnUnsorted::sort : roft::io::OnUnsorted::error;
  policy.duplicate = (sel & 16) ? roft::io::OnDuplicate::error : roft::io::OnDuplicate::skip_later;
  policy.missing_image = (sel & 32) ? roft::io::OnMissingImage::keep : roft::io::OnMissingImage::skip;
  std::vector<std::string> warnings;
  roft::fuzz::expect_parse_or_error([&] {
    switch (sel % 4) {
      case 0:  // images: names resolved in a folder that holds none of them
      case 3: roft::io::read_image_list(path, "/nonexistent_roft_fuzz_dir", policy, &warnings); break;
      case 1: roft::io::read_imu_csv(path, policy, &warnings); break;
      case 2: roft::io::read_euroc_groundtruth_csv(path, policy, &warnings); break;
    }
  });
  return 0;
}
