// roft_flow — dense optical flow between two images with roft's CPU RAFT.
//
//   roft_flow IMG1 IMG2 [--weights F] [--iters N] [--out flow.png] [--flo out.flo] [--threads N]
//
// Writes the flow as a Middlebury colour-coded PNG (--out, default flow.png) and optionally as a
// Middlebury .flo file. The architecture (RAFT-small or -large) is read from the weights file's
// metadata. Exit status: 0 on success, 1 on a runtime error (message on stderr), 2 on bad usage.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "common/cli.hpp"
#include "roft/io/flo.hpp"
#include "roft/io/flow_color.hpp"
#include "roft/io/image.hpp"
#include "roft/raft.hpp"

namespace {

const char* kUsage =
    "usage: roft_flow IMG1 IMG2 [--weights F] [--iters N] [--out flow.png] [--flo out.flo] [--threads N]\n"
    "\n"
    "Optical flow from IMG1 to IMG2 with RAFT on the CPU.\n"
    "  --weights F   RAFT weights in roft's safetensors format (default: the bundled RAFT-small,\n"
    "                " ROFT_DEFAULT_WEIGHTS ")\n"
    "  --iters N     refinement iterations (default 12)\n"
    "  --out F       colour-coded flow PNG (Middlebury colour wheel; default flow.png)\n"
    "  --flo F       also write the flow as a Middlebury .flo file\n"
    "  --threads N   OpenMP threads (default: OMP_NUM_THREADS or all cores)\n"
    "  --help        this text\n";

struct Args {
  std::string img1, img2, weights = ROFT_DEFAULT_WEIGHTS, out = "flow.png", flo;
  int iters = 12, threads = 0;
};

const roft::examples::Cli cli("roft_flow", kUsage);

Args parse(int argc, char** argv) {
  Args a;
  std::vector<std::string> pos;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--weights") {
      a.weights = value();
    } else if (s == "--iters") {
      a.iters = cli.integer(s, value(), 1);
    } else if (s == "--out") {
      a.out = value();
    } else if (s == "--flo") {
      a.flo = value();
    } else if (s == "--threads") {
      a.threads = cli.integer(s, value(), 1);
    } else if (s.rfind("--", 0) == 0) {
      cli.usage_error("unknown option " + s);
    } else {
      pos.push_back(s);
    }
  });
  if (pos.size() != 2) cli.usage_error("expected two images, got " + std::to_string(pos.size()) + " arguments");
  a.img1 = pos[0];
  a.img2 = pos[1];
  return a;
}

template <class Model>
roft::raft::FlowResult run(const roft::io::SafetensorsFile& weights, const roft::Tensor& i1, const roft::Tensor& i2,
                           int iters) {
  Model model(weights);
  return model.compute(i1, i2, iters);
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  try {
    if (a.threads > 0) omp_set_num_threads(a.threads);
    roft::Tensor i1 = roft::io::read_image(a.img1), i2 = roft::io::read_image(a.img2);
    if (i1.height() != i2.height() || i1.width() != i2.width())
      throw roft::Error(a.img1 + " is " + std::to_string(i1.width()) + "x" + std::to_string(i1.height()) + " but " +
                        a.img2 + " is " + std::to_string(i2.width()) + "x" + std::to_string(i2.height()) +
                        ": the images must have the same size");
    if (i1.channels() != i2.channels()) {  // one grayscale, one colour: use both as colour
      i1 = roft::io::to_rgb(i1);
      i2 = roft::io::to_rgb(i2);
    }
    const auto weights = roft::io::SafetensorsFile::read(a.weights);
    const auto it = weights.metadata().find("architecture");
    const std::string arch = it == weights.metadata().end() ? "raft-small" : it->second;
    const auto t0 = std::chrono::steady_clock::now();
    roft::raft::FlowResult r;
    if (arch == "raft-small")
      r = run<roft::raft::RaftSmall>(weights, i1, i2, a.iters);
    else if (arch == "raft-large")
      r = run<roft::raft::RaftLarge>(weights, i1, i2, a.iters);
    else
      throw roft::Error(a.weights + ": unknown architecture '" + arch + "' in metadata (expected raft-small or raft-large)");
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!cv::imwrite(a.out, roft::io::flow_to_color(r.flow))) throw roft::Error(a.out + ": cannot write PNG");
    if (!a.flo.empty()) roft::io::write_flo(a.flo, r.flow);
    std::printf("%s %dx%d, %d iterations, %d threads: %.3f s (model load and run) -> %s%s%s\n", arch.c_str(),
                i1.width(), i1.height(), a.iters, omp_get_max_threads(), secs, a.out.c_str(),
                a.flo.empty() ? "" : ", ", a.flo.c_str());
  } catch (const std::exception& e) {
    std::cerr << "roft_flow: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
