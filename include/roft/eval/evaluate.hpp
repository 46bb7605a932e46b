// roft/eval/evaluate.hpp — evo's whole evaluation of one estimate: associate (association.hpp),
// align (alignment.hpp), then ATE (ate.hpp) and RPE (rpe.hpp) on the same matched, aligned poses.
// One call gives what the two commands
//   evo_ape <tum|euroc> GT EST <align flags> [--t_max_diff S] [--t_offset S]
//   evo_rpe <tum|euroc> GT EST <align flags> --delta D --delta_unit <f|m> [--all_pairs] ...
// print (their translation-part statistics); evo_commands() writes those two lines out.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "roft/core/measurements.hpp"
#include "roft/eval/alignment.hpp"
#include "roft/eval/association.hpp"
#include "roft/eval/ate.hpp"
#include "roft/eval/rpe.hpp"

namespace roft::eval {

struct EvalOptions {
  AssociationParams association;
  AlignOptions align;
  RpeOptions rpe;
};

struct EvalResult {
  Association association;
  std::vector<StampedPose> ref;  ///< the matched reference poses
  std::vector<StampedPose> est;  ///< the matched estimated poses, aligned
  Sim3 alignment;                ///< what moved the estimate (identity for AlignMode::none)
  AteResult ate;
  RpeResult rpe;
};

/// The evaluation of `est` against `ref`. Throws roft::Error (no matching timestamps, too few or
/// degenerate poses for the alignment, a delta giving no pair).
inline EvalResult evaluate(const std::vector<StampedPose>& ref, const std::vector<StampedPose>& est,
                           const EvalOptions& opt = {}) {
  EvalResult r;
  MatchedTrajectories m = associate(ref, est, opt.association);
  r.association = std::move(m.association);
  r.ref = std::move(m.ref);
  Alignment a = align(r.ref, m.est, opt.align);
  r.alignment = a.transform;
  r.est = std::move(a.est);
  r.ate = ate(r.ref, r.est);
  r.rpe = rpe(r.ref, r.est, opt.rpe);
  return r;
}

/// Shortest text of a number for a command line ("0.01", "1").
inline std::string format_number(double v) {
  std::ostringstream s;
  s.precision(15);
  s << v;
  return s.str();
}

/// The evo command lines whose translation-part numbers evaluate() reproduces. `ref_format` is
/// evo's file-format subcommand ("tum" or "euroc": evo's euroc mode reads the ground truth as
/// EuRoC CSV and the estimate as TUM).
struct EvoCommands {
  std::string ape, rpe;
};
inline EvoCommands evo_commands(const std::string& ref_format, const std::string& gt, const std::string& est,
                                const EvalOptions& opt) {
  std::string common = ref_format + " " + gt + " " + est;
  switch (opt.align.mode) {
    case AlignMode::none: break;
    case AlignMode::se3: common += " -a"; break;
    case AlignMode::sim3: common += " -a -s"; break;
    case AlignMode::scale: common += " -s"; break;
  }
  if (opt.align.n_to_align != -1 && opt.align.mode != AlignMode::none)
    common += " --n_to_align " + std::to_string(opt.align.n_to_align);
  if (opt.align.origin) common += " --align_origin";
  if (opt.association.max_diff_ns != 10'000'000)
    common += " --t_max_diff " + format_number(1e-9 * static_cast<double>(opt.association.max_diff_ns));
  if (opt.association.offset_ns != 0)
    common += " --t_offset " + format_number(1e-9 * static_cast<double>(opt.association.offset_ns));
  EvoCommands c;
  c.ape = "evo_ape " + common + " -r trans_part";
  c.rpe = "evo_rpe " + common + " -r trans_part --delta " + format_number(opt.rpe.delta) + " --delta_unit " +
          (opt.rpe.unit == DeltaUnit::frames ? "f" : "m");
  if (opt.rpe.all_pairs) {
    c.rpe += " --all_pairs";
    if (opt.rpe.unit == DeltaUnit::metres && opt.rpe.rel_delta_tol != 0.1)
      c.rpe += " --delta_tol " + format_number(opt.rpe.rel_delta_tol);
  }
  if (opt.rpe.pairs_from_reference) c.rpe += " --pairs_from_reference";
  return c;
}

}  // namespace roft::eval
