// tests/estimator/window_run.hpp — a window_sim.hpp Sim fed to a SlidingWindow as a stream: the IMU
// up to each frame, then the frame; what the estimator published, collected for the tests
// (test_sliding_window, test_window_consistency) and the diagnostic (diag_scale).
// It brings Ceres (through sliding_window.hpp): include it, or sliding_window.hpp, before doctest.h,
// whose CHECK must override glog's.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <vector>

#include "roft/estimator/sliding_window.hpp"
#include "window_sim.hpp"

namespace roft::test::window {

/// The estimator's parameters for a Sim: its T_b_c, VINS-Mono's EuRoC noise settings, EuRoC's g, and
/// the solve bounded by iterations, not wall time (results independent of the machine's load).
inline estimator::EstimatorParams sim_params(const Sim& s) {
  estimator::EstimatorParams p;
  p.T_b_c = s.T_b_c;
  p.noise = estimator::ImuNoise::euroc_vins_mono();
  p.g_norm = 9.81007;
  p.max_solver_time = 10.0;
  return p;
}

struct RunResult {
  std::vector<estimator::State> states;    ///< the newest state after each solve
  std::vector<imu::State> truth;           ///< the truth at each state's stamp
  std::vector<estimator::SolveStats> stats;  ///< last_solve() after each solve
  std::vector<double> td;                  ///< td() after each solve, s
  std::vector<double> td_added;            ///< td() when the frame was added (the state lives at stamp + this)
  std::vector<std::int64_t> init_frames;   ///< stamps of the frames the first initialization aligned
  bool initialized = false;

  /// Solve + marginalization time per published state, ms.
  double mean_solve_ms() const {
    double sum = 0;
    for (const auto& st : stats) sum += st.solve_ms + st.marginalization_ms;
    return stats.empty() ? 0.0 : sum / static_cast<double>(stats.size());
  }
  double max_solve_ms() const {
    double m = 0;
    for (const auto& st : stats) m = std::max(m, st.solve_ms + st.marginalization_ms);
    return m;
  }
};

/// Feeds s.imu from index `next` on, up to and including the first sample at or after until_ns (and
/// always sample 0); `next` is left at the first sample not fed.
template <class Estimator>
void feed_imu(Estimator& est, const Sim& s, std::size_t& next, std::int64_t until_ns) {
  while (next < s.imu.size() && (next == 0 || s.imu[next - 1].t_ns < until_ns)) est.add_imu(s.imu[next++]);
}

/// For each frame i: f = hook(i, frame i) (a hook may change or empty it, or read the estimator), the
/// IMU samples up to the first one at or after f's stamp + imu_lead_ns, then f.
template <int N, class Hook>
RunResult run(estimator::SlidingWindow<N>& est, const Sim& s, Hook hook, std::int64_t imu_lead_ns = 0) {
  RunResult r;
  std::size_t next = 0;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const frontend::FeatureFrame fr = hook(i, s.frames[i]);
    feed_imu(est, s, next, fr.timestamp_ns + imu_lead_ns);
    const bool was_initialized = est.initialized();
    const double td_before = est.td();
    const std::optional<estimator::State> st = est.add_frame(fr);
    if (!was_initialized && est.initialized() && !r.initialized) {
      r.initialized = true;
      r.init_frames = est.last_alignment_frames();
    }
    if (st) {
      r.states.push_back(*st);
      r.truth.push_back(s.motion(1e-9 * static_cast<double>(st->t_ns)));
      r.stats.push_back(est.last_solve());
      r.td.push_back(est.td());
      r.td_added.push_back(td_before);
    }
  }
  return r;
}

inline frontend::FeatureFrame identity_hook(std::size_t, const frontend::FeatureFrame& f) { return f; }

inline int count_events(const std::vector<estimator::Event>& ev, estimator::Event::Kind k) {
  int n = 0;
  for (const estimator::Event& e : ev) n += e.kind == k;
  return n;
}

}  // namespace roft::test::window
