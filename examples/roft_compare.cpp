// roft_compare — several estimates of one run against its ground truth, in the same figures (the
// paper's Fig. 3-9): trajectories overlaid (top view), RPE over time and RPE box plots per method.
//
//   roft_compare GT --est LABEL=FILE [--est LABEL=FILE ...] --out DIR [--title TEXT] [--delta N]
//
// GT: EuRoC ground-truth CSV or TUM; each FILE a TUM trajectory (roft_vio's trajectory.tum). Each
// estimate is SE3-aligned to the ground truth on its own (evo_ape/evo_rpe ... -a, RPE delta N
// frames, default 1), as roft_eval does. Colours: a label containing "KLT" is the baseline (purple),
// one containing "refined" or "paper" orange (a RAFT variant beside roft's), the others ROFT green (the
// paper's colours). Writes
// DIR/trajectory_xy.png, DIR/rpe_over_time.png, DIR/rpe_box.png, DIR/ate_over_time.png and prints one
// line per estimate (ATE RMSE, mean RPE). A FILE that cannot be read or evaluated is an error naming it.
// Exit status: 0 done, 1 bad data, 2 bad usage.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "roft/eval/evaluate.hpp"
#include "roft/eval/plot.hpp"
#include "roft/eval/trajectory_file.hpp"

namespace {

const char* kUsage =
    "usage: roft_compare GT --est LABEL=FILE [--est LABEL=FILE ...] --out DIR [--title TEXT] [--delta N]\n"
    "  GT                EuRoC ground-truth CSV or TUM trajectory\n"
    "  --est LABEL=FILE  an estimate (TUM) and its name in the legends; repeat for each method\n"
    "  --out DIR         writes trajectory_xy.png, rpe_over_time.png, rpe_box.png, ate_over_time.png\n"
    "  --title TEXT      figure title prefix (default: GT's folder name)\n"
    "  --delta N         RPE delta in frames (default 1, evo's)\n";

struct Estimate {
  std::string label, path;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace roft;
  namespace plot = eval::plot;
  const examples::Cli cli("roft_compare", kUsage);
  std::string gt_path, out, title;
  std::vector<Estimate> ests;
  int delta = 1;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--est") {
      const std::string v = value();
      const auto eq = v.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == v.size())
        cli.usage_error("--est expects LABEL=FILE, got '" + v + "'");
      ests.push_back({v.substr(0, eq), v.substr(eq + 1)});
    } else if (s == "--out") out = value();
    else if (s == "--title") title = value();
    else if (s == "--delta") delta = cli.integer(s, value(), 1);
    else if (s.rfind("--", 0) == 0) cli.usage_error("unknown option " + s);
    else if (gt_path.empty()) gt_path = s;
    else cli.usage_error("unexpected argument " + s + " (one ground truth; estimates go with --est)");
  });
  if (gt_path.empty()) cli.usage_error("expected the ground truth file");
  if (ests.empty()) cli.usage_error("expected at least one --est LABEL=FILE");
  if (out.empty()) cli.usage_error("expected --out DIR");
  if (title.empty()) title = std::filesystem::path(gt_path).parent_path().filename().string();
  try {
    const eval::TrajectoryFile gt = eval::read_trajectory(gt_path);
    eval::EvalOptions eo;
    eo.rpe.delta = delta;
    std::vector<plot::TrajectorySeries> traj;
    std::vector<plot::ErrorSeries> rpe, ate;
    std::vector<plot::BoxGroup> boxes;
    std::int64_t t_first = 0, t_last = 0;
    for (const auto& e : ests) {
      const eval::TrajectoryFile est = eval::read_trajectory(e.path);
      eval::EvalResult r;
      try {
        r = eval::evaluate(gt.poses, est.poses, eo);
      } catch (const Error& err) {
        throw Error("evaluating " + e.path + " against " + gt_path + ": " + err.what());
      }
      const plot::Color c = e.label.find("KLT") != std::string::npos       ? plot::colors::klt
                            : e.label.find("refined") != std::string::npos || e.label.find("paper") != std::string::npos
                                ? plot::colors::orange
                                                                           : plot::colors::ours;
      if (traj.empty() || r.est.front().t_ns < t_first) t_first = r.est.front().t_ns;
      t_last = std::max(t_last, r.est.back().t_ns);
      traj.push_back({e.label, r.est, c});
      const double t0 = 1e-9 * static_cast<double>(gt.poses.front().t_ns);
      auto seconds = [t0](const std::vector<std::int64_t>& t) {
        std::vector<double> s;
        for (auto v : t) s.push_back(1e-9 * static_cast<double>(v) - t0);
        return s;
      };
      rpe.push_back({e.label, seconds(r.rpe.t_ns), r.rpe.errors, c});
      ate.push_back({e.label, seconds(r.ate.t_ns), r.ate.errors, c});
      boxes.push_back({e.label, r.rpe.errors, c});
      std::printf("roft_compare: %-24s ATE (SE3) rmse %.4f m over %zu poses, RPE (delta %d) mean %.5f m over %zu pairs\n",
                  e.label.c_str(), r.ate.stats.rmse, r.ate.errors.size(), delta, r.rpe.stats.mean, r.rpe.errors.size());
    }
    std::filesystem::create_directories(out);
    std::vector<StampedPose> gt_span;
    for (const auto& g : gt.poses)
      if (g.t_ns >= t_first && g.t_ns <= t_last) gt_span.push_back(g);
    plot::FigureOptions f;
    f.title = title + ": trajectory (top view), SE3-aligned";
    plot::plot_trajectories(out + "/trajectory_xy.png", gt_span, traj, f);
    f.title = title + ": RPE (translation), delta " + std::to_string(delta) + " frame(s)";
    f.ylabel = "RPE [m]";
    plot::plot_errors_over_time(out + "/rpe_over_time.png", rpe, f);
    plot::plot_boxes(out + "/rpe_box.png", boxes, f);
    f.title = title + ": position error after SE3 alignment";
    f.ylabel = "ATE [m]";
    plot::plot_errors_over_time(out + "/ate_over_time.png", ate, f);
    std::printf("roft_compare: wrote %s/{trajectory_xy, rpe_over_time, rpe_box, ate_over_time}.png\n", out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "roft_compare: %s\n", e.what());
    return 1;
  }
  return 0;
}
