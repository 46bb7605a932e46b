// bench/refine_gates — what the refinement's gates accept on noisy images, and how precise what they
// accept is, against the same points refined on a clean recording of the same frames.
//
//   build/bench/refine_gates CLEAN_DIR NOISY_DIR [--step K] [--frames N] [--perturb PX] [--seed S]
//
// CLEAN_DIR and NOISY_DIR are EuRoC/ASL folders with the same cam0 timestamps: a recording and its
// `roft_relight --variant dark` copy, or two roft_simulate presets of one trajectory and seed (the
// `normal` and `dark` renders share the geometry). Every K-th frame pair (k, k+1) of the first N:
// GFTT corners on the noisy frame k (150, quality 0.01, 30 px apart, as the tracker detects them);
// each corner's reference displacement is KLT's on the clean pair refined there by refine_point
// (kept only when refined with NCC >= 0.95); the estimate handed to the gates is the reference plus
// Gaussian noise of PX px per axis (default 0.4: RAFT's step error at half resolution,
// docs/frontend.md section 4). Each variant of the gates then refines that estimate on the noisy pair.
// Printed per variant: the outcomes, and the error of the accepted points against the reference
// (median, 90th percentile; the reference's own error is ~0.07 px on clean images). The rejected
// points keep the estimate (PX px off); `diverged` is split into the iterations that did not settle
// and those that settled on a gain under min_gain. Last, VINS-Mono's KLT (CLAHE, 21x21, 3 levels) on the
// noisy pair, its error against the same reference at the points the default gates accept and at those
// they refuse.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "../examples/common/cli.hpp"
#include "roft/core/error.hpp"
#include "roft/core/internal/quantile.hpp"
#include "roft/flow/photometric_refinement.hpp"
#include "roft/io/euroc.hpp"

using namespace roft;
using flow::RefineOutcome;
using flow::RefineParams;

namespace {

struct Variant {
  const char* name;
  RefineParams params;
  bool noise;  // noise_dn from the pair's estimates
};

/// roft::internal::quantile of a copy (rank floor(q (n - 1))), NaN for an empty sample.
double quantile(std::vector<double> v, double q) { return v.empty() ? std::nan("") : internal::quantile(v, q); }

cv::Mat read_gray(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw Error(path + ": cannot read the image");
  return m;
}

const examples::Cli cli("refine_gates",
                        "usage: refine_gates CLEAN_DIR NOISY_DIR [--step K] [--frames N] [--perturb PX] [--seed S]\n");

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> pos;
  int step = 2, frames = 200;
  double perturb = 0.4;
  unsigned seed = 1;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--step") step = cli.integer(s, value(), 1);
    else if (s == "--frames") frames = cli.integer(s, value(), 2);
    else if (s == "--perturb") perturb = cli.number<double>(s, value(), 0.0, 100.0, "a perturbation in px in [0, 100]");
    else if (s == "--seed") seed = static_cast<unsigned>(cli.integer(s, value(), 0));
    else if (s.rfind("--", 0) == 0) cli.usage_error("unknown option " + s);
    else pos.push_back(s);
  });
  if (pos.size() != 2) cli.usage_error("expected CLEAN_DIR and NOISY_DIR");
  try {
    io::ReadPolicy quiet;
    quiet.on_warning = [](const std::string&) {};
    const io::EurocDataset clean = io::read_euroc(pos[0], quiet), noisy = io::read_euroc(pos[1], quiet);
    const auto& ci = clean.cameras.at(0).images;
    const auto& ni = noisy.cameras.at(0).images;
    require(ci.size() == ni.size(), pos[1] + ": " + std::to_string(ni.size()) + " cam0 images, expected " +
                                        std::to_string(ci.size()) + " as in " + pos[0]);
    for (std::size_t k = 0; k < ci.size(); ++k)
      require(ci[k].t_ns == ni[k].t_ns, pos[1] + ": cam0 image " + std::to_string(k) + " has timestamp " +
                                            std::to_string(ni[k].t_ns) + ", expected " + std::to_string(ci[k].t_ns));

    std::vector<Variant> variants;
    variants.push_back({"absolute gates (--refine-noise off)", {}, false});
    variants.push_back({"noise-relative gates (the default)", {}, true});
    {
      RefineParams p;
      p.max_iterations = 30;
      variants.push_back({"absolute, 30 iterations", p, false});
    }
    {
      RefineParams p;
      p.min_ncc = -1;
      variants.push_back({"absolute, no NCC gate", p, false});
    }
    {
      RefineParams p;
      p.max_iterations = 30;
      variants.push_back({"noise-relative, 30 iterations", p, true});
    }
    {
      RefineParams p;
      p.min_gain = 0.1;
      variants.push_back({"noise-relative, gain >= 0.1", p, true});
    }
    for (const int h : {7, 10}) {
      RefineParams p;
      p.half_window = h;
      variants.push_back({h == 7 ? "noise-relative, 15x15" : "noise-relative, 21x21", p, true});
    }
    struct Tally {
      int outcomes[7] = {};
      int not_converged = 0, low_gain = 0;  // of the diverged: the iterations did not settle; settled, gain < min_gain
      std::vector<double> err;
    };
    std::vector<Tally> tally(variants.size());
    // KLT (VINS-Mono's: CLAHE, 21x21, 3 levels) on the noisy pair, its error against the reference, apart for
    // the points the default gates accept and those they do not
    std::vector<double> klt_err_accepted, klt_err_refused;
    int klt_lost_accepted = 0, klt_lost_refused = 0;
    const cv::Ptr<cv::CLAHE> clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
    std::mt19937 rng(seed);
    std::normal_distribution<double> offset(0.0, perturb);
    double noise_clean = 0, noise_noisy = 0;
    int pairs = 0, points = 0;
    const int last = std::min<int>(frames, static_cast<int>(ci.size())) - 1;
    for (int k = 0; k < last; k += step) {
      const cv::Mat c0 = read_gray(ci[k].path), c1 = read_gray(ci[k + 1].path);
      const cv::Mat n0 = read_gray(ni[k].path), n1 = read_gray(ni[k + 1].path);
      const double s0 = flow::estimate_noise_dn(n0), s1 = flow::estimate_noise_dn(n1);
      noise_clean += flow::estimate_noise_dn(c0), noise_noisy += s0, ++pairs;
      std::vector<cv::Point2f> corners, next;
      cv::goodFeaturesToTrack(n0, corners, 150, 0.01, 30);
      if (corners.empty()) continue;
      std::vector<std::uint8_t> status;
      std::vector<float> err;
      cv::calcOpticalFlowPyrLK(c0, c1, corners, next, status, err, cv::Size(21, 21), 3);
      const flow::RefineImage C0(c0), C1(c1), N0(n0), N1(n1);
      cv::Mat e0, e1;
      clahe->apply(n0, e0);
      clahe->apply(n1, e1);
      std::vector<cv::Point2f> next_noisy;
      std::vector<std::uint8_t> status_noisy;
      std::vector<float> err_noisy;
      cv::calcOpticalFlowPyrLK(e0, e1, corners, next_noisy, status_noisy, err_noisy, cv::Size(21, 21), 3);
      for (std::size_t i = 0; i < corners.size(); ++i) {
        if (!status[i]) continue;
        const Eigen::Vector2d p(corners[i].x, corners[i].y), d_klt(next[i].x - corners[i].x, next[i].y - corners[i].y);
        const flow::RefineResult ref = flow::refine_point(C0, C1, p, d_klt);
        if (ref.outcome != RefineOutcome::refined || ref.ncc < 0.95) continue;
        const Eigen::Vector2d d0 = ref.d + Eigen::Vector2d(offset(rng), offset(rng));
        ++points;
        for (std::size_t v = 0; v < variants.size(); ++v) {
          RefineParams rp = variants[v].params;
          if (variants[v].noise) rp.noise_dn = std::sqrt(0.5 * (s0 * s0 + s1 * s1));
          const flow::RefineResult r = flow::refine_point(N0, N1, p, d0, rp);
          ++tally[v].outcomes[static_cast<int>(r.outcome)];
          if (r.outcome == RefineOutcome::diverged) {
            if (!r.converged) ++tally[v].not_converged;
            else if (r.gain < rp.min_gain) ++tally[v].low_gain;
          }
          if (r.outcome == RefineOutcome::refined) tally[v].err.push_back((r.d - ref.d).norm());
          if (v == 1) {  // the default
            const bool accepted = r.outcome == RefineOutcome::refined;
            if (!status_noisy[i]) ++(accepted ? klt_lost_accepted : klt_lost_refused);
            else
              (accepted ? klt_err_accepted : klt_err_refused)
                  .push_back((Eigen::Vector2d(next_noisy[i].x - corners[i].x, next_noisy[i].y - corners[i].y) - ref.d).norm());
          }
        }
      }
    }
    std::printf("refine_gates: %s vs %s, %d frame pairs (every %d of the first %d), %d reference points\n",
                clean.root.c_str(), noisy.root.c_str(), pairs, step, last + 1, points);
    std::printf("estimated noise (estimate_noise_dn, mean): clean %.2f DN, noisy %.2f DN; estimates %.2f px off per axis\n\n",
                pairs ? noise_clean / pairs : 0.0, pairs ? noise_noisy / pairs : 0.0, perturb);
    std::printf("| gates | accepted | outside | flat | diverged (not settled, gain low) | moved too far | low NCC | accepted error median (p90) px |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const int* o = tally[v].outcomes;
      std::printf("| %s | %d (%.0f %%) | %d | %d | %d (%d, %d) | %d | %d | %.3f (%.3f) |\n", variants[v].name, o[0],
                  points ? 100.0 * o[0] / points : 0.0, o[2], o[3], o[4], tally[v].not_converged, tally[v].low_gain, o[5], o[6],
                  quantile(tally[v].err, 0.5),
                  quantile(tally[v].err, 0.9));
    }
    std::printf("\nKLT on the noisy pair (CLAHE, 21x21, 3 levels), error against the reference, median (p90) px: at the "
                "points the default gates accept %.3f (%.3f), %d lost; at those they refuse %.3f (%.3f), %d lost\n",
                quantile(klt_err_accepted, 0.5), quantile(klt_err_accepted, 0.9), klt_lost_accepted,
                quantile(klt_err_refused, 0.5), quantile(klt_err_refused, 0.9), klt_lost_refused);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "refine_gates: %s\n", e.what());
    return 1;
  }
  return 0;
}
