// RAFT-large with seeded random weights (no pretrained RAFT-large is available here), generated
// at test time by weights_tools/make_reference.py in both checkpoint key layouts (princeton-vl,
// legacy .pth; torchvision, zip .pth) and converted by weights_tools/convert_checkpoint.py.
// Every convolution and batch-norm parameter is random, so batch-norm folding is exercised.
#include <doctest/doctest.h>

#include "raft_battery.hpp"

using namespace roft;

namespace {
io::SafetensorsFile gen(const std::string& name) { return io::SafetensorsFile::read(test::generated_dir() + "/" + name); }
}  // namespace

TEST_SUITE("raft_large") {
  TEST_CASE("both key layouts load to the same model, which matches PyTorch") {
    for (const char* layout : {"princeton", "torchvision"}) {
      CAPTURE(layout);
      std::printf(" from the %s layout:\n", layout);
      raft::RaftLarge model(test::generated_dir() + "/raft_large_random_" + layout + ".safetensors");
      test::check_stages(model, gen("large_stages.safetensors"));
      const auto ref = gen("large_stages.safetensors");
      test::check_end_to_end(model, test::load_tensor(ref, "image1"), test::load_tensor(ref, "image2"), ref,
                             "random weights 160x128");
      test::check_pad_and_warm_start(model, gen("large_warm.safetensors"));
      const auto warm = gen("large_warm.safetensors");
      test::check_sparse_queries(model, test::load_tensor(warm, "image1"), test::load_tensor(warm, "image2"), 4);
    }
  }

  TEST_CASE("OnDemand correlation (radius 4) matches PyTorch too") {
    raft::RaftLargeOnDemand model(test::generated_dir() + "/raft_large_random_torchvision.safetensors");
    test::check_stages(model, gen("large_stages.safetensors"));
    test::check_pad_and_warm_start(model, gen("large_warm.safetensors"));
  }
}
