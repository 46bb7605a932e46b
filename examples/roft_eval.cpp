// roft_eval — an estimated trajectory against its ground truth, with evo's definitions.
//
//   roft_eval GT EST [--align se3|sim3|scale|none] [--origin] [--delta N] [--delta-unit f|m] [--json] [--plot DIR]
//
// GT and EST are TUM files (t x y z qx qy qz qw) or EuRoC/ASL CSVs (timestamp_ns, p, q_wxyz, ...),
// detected by extension and content. Prints ATE (APE translation part) and RPE statistics and the
// evo command lines they correspond to; --json prints exactly one JSON object instead. Exit status:
// 0 ok, 2 bad usage or bad input (a missing or malformed file, no matching timestamps, too few
// poses for the alignment, a delta giving no pairs, a plot folder that cannot be written), 1 anything else.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/cli.hpp"
#include "roft/core/error.hpp"
#include "roft/eval/evaluate.hpp"
#include "roft/eval/plot.hpp"
#include "roft/eval/trajectory_file.hpp"

namespace {

const char* kUsage =
    "usage: roft_eval GT EST [options]\n"
    "\n"
    "Evaluates the trajectory EST against the ground truth GT as evo does (evo_ape / evo_rpe,\n"
    "translation part). GT, EST: TUM (t x y z qx qy qz qw) or EuRoC CSV (timestamp_ns,p_x,p_y,p_z,q_w,...).\n"
    "  --align se3|sim3|scale|none  Umeyama alignment of EST to GT (default se3; evo: -a, -a -s, -s, nothing)\n"
    "  --origin                     align EST's first pose to GT's (evo: --align_origin), after --align\n"
    "  --n-to-align N               fit the alignment on the first N matched poses (evo: --n_to_align)\n"
    "  --delta D                    RPE pose distance (default 1; evo: --delta)\n"
    "  --delta-unit f|m             RPE delta in frames (default) or metres of path (evo: --delta_unit)\n"
    "  --all-pairs                  RPE over all pairs at distance delta (evo: --all_pairs)\n"
    "  --pairs-from-reference       pick RPE pairs on GT's path instead of EST's (evo: --pairs_from_reference)\n"
    "  --t-max-diff S               largest timestamp difference of a pair, seconds (default 0.01)\n"
    "  --t-offset S                 added to EST's timestamps, seconds (default 0)\n"
    "  --duplicates keep|first      rows repeating a timestamp: keep all (default, as evo) or the first\n"
    "  --json                       print one JSON object (ate_rmse, ..., rpe_max, pairs, ...) and nothing else\n"
    "  --plot DIR                   write DIR/trajectory_xy.png, DIR/rpe_over_time.png, DIR/ate_over_time.png,\n"
    "                               DIR/ate_box.png, DIR/rpe_box.png\n"
    "  --label NAME                 the estimate's name in the plots (default: EST's file name)\n"
    "  --help                       this text\n";

const roft::examples::Cli cli("roft_eval", kUsage);

struct Args {
  std::string gt, est, plot_dir, label;
  roft::eval::EvalOptions opt;
  roft::eval::Duplicates duplicates = roft::eval::Duplicates::keep;
  bool json = false;
};

std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

Args parse(int argc, char** argv) {
  using namespace roft::eval;
  Args a;
  std::vector<std::string> pos;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--align") {
      const std::string v = value();
      if (v == "se3") a.opt.align.mode = AlignMode::se3;
      else if (v == "sim3") a.opt.align.mode = AlignMode::sim3;
      else if (v == "scale") a.opt.align.mode = AlignMode::scale;
      else if (v == "none") a.opt.align.mode = AlignMode::none;
      else cli.usage_error("--align expects se3, sim3, scale or none, got '" + v + "'");
    } else if (s == "--origin") {
      a.opt.align.origin = true;
    } else if (s == "--n-to-align") {
      a.opt.align.n_to_align = cli.integer(s, value(), 1);
    } else if (s == "--delta") {
      a.opt.rpe.delta = cli.number<double>(s, value(), 1e-12, 1e12, "a positive number");
    } else if (s == "--delta-unit") {
      const std::string v = value();
      if (v == "f") a.opt.rpe.unit = DeltaUnit::frames;
      else if (v == "m") a.opt.rpe.unit = DeltaUnit::metres;
      else cli.usage_error("--delta-unit expects f or m, got '" + v + "'");
    } else if (s == "--all-pairs") {
      a.opt.rpe.all_pairs = true;
    } else if (s == "--pairs-from-reference") {
      a.opt.rpe.pairs_from_reference = true;
    } else if (s == "--t-max-diff") {
      a.opt.association.max_diff_ns = seconds_to_ns(cli.number<double>(s, value(), 0, 1e6, "seconds >= 0"));
    } else if (s == "--t-offset") {
      a.opt.association.offset_ns = seconds_to_ns(cli.number<double>(s, value(), -1e9, 1e9, "seconds"));
    } else if (s == "--duplicates") {
      const std::string v = value();
      if (v == "keep") a.duplicates = Duplicates::keep;
      else if (v == "first") a.duplicates = Duplicates::first;
      else cli.usage_error("--duplicates expects keep or first, got '" + v + "'");
    } else if (s == "--json") {
      a.json = true;
    } else if (s == "--plot") {
      a.plot_dir = value();
    } else if (s == "--label") {
      a.label = value();
    } else if (!s.empty() && s[0] == '-' && s.size() > 1) {
      cli.usage_error("unknown option '" + s + "'");
    } else {
      pos.push_back(s);
    }
  });
  if (pos.size() != 2) cli.usage_error("expected 2 files (GT EST), got " + std::to_string(pos.size()));
  a.gt = pos[0];
  a.est = pos[1];
  if (a.opt.rpe.unit == DeltaUnit::frames && a.opt.rpe.delta != std::floor(a.opt.rpe.delta))
    cli.usage_error("--delta expects an integer >= 1 with --delta-unit f, got " + format_number(a.opt.rpe.delta));
  if (a.label.empty()) a.label = std::filesystem::path(a.est).stem().string();
  return a;
}

void stats_json(const std::string& prefix, const roft::eval::Statistics& s, nlohmann::json& j) {
  j[prefix + "_rmse"] = s.rmse;
  j[prefix + "_mean"] = s.mean;
  j[prefix + "_median"] = s.median;
  j[prefix + "_std"] = s.std;
  j[prefix + "_min"] = s.min;
  j[prefix + "_max"] = s.max;
  j[prefix + "_sse"] = s.sse;
}

void print_stats(const char* name, const roft::eval::Statistics& s, std::size_t n, const char* what) {
  std::printf("%s [m] over %zu %s: rmse %.6f  mean %.6f  median %.6f  std %.6f  min %.6f  max %.6f  sse %.6f\n", name, n,
              what, s.rmse, s.mean, s.median, s.std, s.min, s.max, s.sse);
}

void write_plots(const Args& a, const roft::eval::EvalResult& r) {
  namespace plot = roft::eval::plot;
  const std::string dir = a.plot_dir;
  plot::FigureOptions top;
  top.title = "Trajectory (top view), alignment " + std::string(roft::eval::to_string(a.opt.align.mode));
  plot::plot_trajectories(dir + "/trajectory_xy.png", r.ref, {{a.label, r.est, plot::colors::ours}}, top);
  const double t0 = 1e-9 * static_cast<double>(r.est.front().t_ns);
  auto seconds = [t0](const std::vector<std::int64_t>& t) {
    std::vector<double> s;
    for (auto v : t) s.push_back(1e-9 * static_cast<double>(v) - t0);
    return s;
  };
  plot::FigureOptions rpe;
  rpe.title = "RPE (translation), delta " + roft::eval::format_number(a.opt.rpe.delta) +
              (a.opt.rpe.unit == roft::eval::DeltaUnit::frames ? " frame(s)" : " m");
  rpe.ylabel = "RPE [m]";
  plot::plot_errors_over_time(dir + "/rpe_over_time.png", {{a.label, seconds(r.rpe.t_ns), r.rpe.errors, plot::colors::ours}},
                              rpe);
  plot::FigureOptions ate;
  ate.title = "ATE (translation)";
  ate.ylabel = "ATE [m]";
  plot::plot_errors_over_time(dir + "/ate_over_time.png", {{a.label, seconds(r.ate.t_ns), r.ate.errors, plot::colors::ours}},
                              ate);
  plot::FigureOptions box;
  box.title = "ATE (translation)";
  box.ylabel = "ATE [m]";
  plot::plot_boxes(dir + "/ate_box.png", {{a.label, r.ate.errors, plot::colors::ours}}, box);
  box.title = rpe.title;
  box.ylabel = "RPE [m]";
  plot::plot_boxes(dir + "/rpe_box.png", {{a.label, r.rpe.errors, plot::colors::ours}}, box);
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  try {
    using namespace roft::eval;
    const TrajectoryFile gt = read_trajectory(a.gt, a.duplicates);
    const TrajectoryFile est = read_trajectory(a.est, a.duplicates);
    for (const auto* f : {&gt, &est})
      for (const auto& w : f->warnings) std::cerr << "roft_eval: warning: " << w << '\n';
    EvalResult r;
    try {
      r = evaluate(gt.poses, est.poses, a.opt);
    } catch (const roft::Error& e) {
      throw roft::Error("evaluating " + a.est + " against " + a.gt + ": " + e.what());
    }
    // evo's subcommand: "euroc" reads a EuRoC CSV ground truth and a TUM estimate.
    const std::string mode = gt.format == TrajectoryFormat::euroc_csv ? "euroc" : "tum";
    const EvoCommands evo = evo_commands(mode, a.gt, a.est, a.opt);
    if (!a.plot_dir.empty()) write_plots(a, r);
    if (a.json) {
      nlohmann::json j;
      stats_json("ate", r.ate.stats, j);
      stats_json("rpe", r.rpe.stats, j);
      j["pairs"] = r.rpe.pairs.size();
      j["matched"] = r.association.size();
      j["max_pairs"] = r.association.max_pairs;
      j["align"] = to_string(a.opt.align.mode);
      j["align_origin"] = a.opt.align.origin;
      j["scale"] = r.alignment.s;
      j["delta"] = a.opt.rpe.delta;
      j["delta_unit"] = a.opt.rpe.unit == DeltaUnit::frames ? "f" : "m";
      j["gt_poses"] = gt.poses.size();
      j["est_poses"] = est.poses.size();
      j["gt_format"] = to_string(gt.format);
      j["est_format"] = to_string(est.format);
      j["duplicate_rows"] = gt.duplicate_rows + est.duplicate_rows;
      j["evo_ape"] = evo.ape;
      j["evo_rpe"] = evo.rpe;
      std::cout << j.dump() << std::endl;
    } else {
      std::printf("ground truth %s (%s, %zu poses), estimate %s (%s, %zu poses)\n", a.gt.c_str(), to_string(gt.format),
                  gt.poses.size(), a.est.c_str(), to_string(est.format), est.poses.size());
      std::printf("matched %zu of max. %zu poses (max. time difference %g s, offset %g s); alignment %s%s, scale %.6f\n",
                  r.association.size(), r.association.max_pairs, 1e-9 * static_cast<double>(a.opt.association.max_diff_ns),
                  1e-9 * static_cast<double>(a.opt.association.offset_ns), to_string(a.opt.align.mode),
                  a.opt.align.origin ? " + origin" : "", r.alignment.s);
      print_stats("ATE", r.ate.stats, r.ate.errors.size(), "poses");
      std::printf("  = %s\n", evo.ape.c_str());
      print_stats("RPE", r.rpe.stats, r.rpe.pairs.size(), "pairs");
      std::printf("  = %s\n", evo.rpe.c_str());
      if (!a.plot_dir.empty()) std::printf("plots written to %s/\n", a.plot_dir.c_str());
    }
    return 0;
  } catch (const roft::Error& e) {
    std::cerr << "roft_eval: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "roft_eval: " << e.what() << '\n';
    return 1;
  }
}
