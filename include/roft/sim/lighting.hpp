// roft/sim/lighting.hpp — a schedule of lighting effects on a time line.
//
// Time t [s] counts from the sequence's first frame. A pixel's value (before noise and
// quantization) is, in 8-bit DN,
//   I = 255 · exposure · g(t) · (ρ(x) f(x) · (a(t) + Σ_s S_s(x, t)) + e(x))
// with ρ the albedo, f the face orientation factor, e the markers' emission (roft/sim/scene.hpp), exposure the camera's
// (RenderParams), and from the events, composed in order:
//   gain_jump  {t, factor, recover_s}  the scene brightens by `factor` at t and the camera's
//              auto exposure catches up: g ·= factor^exp(-(t' - t)/recover_s) for t' >= t
//              (recover_s = 0: no auto exposure, g ·= factor from t on)
//   ramp       {t0, t1, to}            slow darkening: g ·= 1 + (to - 1) clamp((t - t0)/(t1 - t0), 0, 1)
//   flicker    {t0, t1, freq_hz, depth} g ·= 1 + depth sin(2π freq (t - t0)) on [t0, t1]
//   lights_off {t0, t1, level, fade_s} ambient a ·= level on [t0 + fade_s, t1], linear fades of
//              fade_s on both sides (the spots stay on)
//   spot       {t0, t1, from, to, radius_m, intensity}  a bright patch (sun through a window):
//              S = intensity exp(-|x - c(t)|² / 2 radius²), c moving linearly from `from` to `to`
//              on [t0, t1]; from/to are room-normalized coordinates in [0, 1]³ (0 the room's lo
//              corner, 1 its hi corner), so a schedule applies to any trajectory's room.
// a(t) starts at `ambient` (1), g(t) at 1. period_s > 0 repeats the schedule: t is taken modulo
// period_s (a preset's few seconds of events then cover a sequence of any length).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::sim {

enum class LightEventType { gain_jump, ramp, flicker, lights_off, spot };

/// One event of the schedule; which fields matter depends on `type` (see the header's top).
struct LightEvent {
  LightEventType type = LightEventType::gain_jump;
  double t0 = 0, t1 = 0;                          ///< [s]; gain_jump uses t0 as its time
  double factor = 1, recover_s = 0;               ///< gain_jump
  double to = 1;                                  ///< ramp's final multiplier
  double freq_hz = 0, depth = 0;                  ///< flicker
  double level = 0.05, fade_s = 0;                ///< lights_off
  Eigen::Vector3d from = Eigen::Vector3d::Zero(), to_pos = Eigen::Vector3d::Zero();  ///< spot, room-normalized
  double radius_m = 0.5, intensity = 3.0;         ///< spot
};

/// A spot at time t, in world coordinates.
struct SpotLight {
  Eigen::Vector3d c_w;
  double radius_m, intensity;
};

/// The lighting at one time.
struct LightState {
  double gain = 1.0;     ///< g(t)
  double ambient = 1.0;  ///< a(t)
  std::vector<SpotLight> spots;

  /// a(t) + Σ S_s(x, t).
  double illumination(const Eigen::Vector3d& x) const {
    double L = ambient;
    for (const SpotLight& s : spots) {
      const double r2 = (x - s.c_w).squaredNorm();
      if (r2 < 25 * s.radius_m * s.radius_m) L += s.intensity * std::exp(-0.5 * r2 / (s.radius_m * s.radius_m));
    }
    return L;
  }
};

/// The schedule (see the header's top).
struct LightingSchedule {
  double ambient = 1.0;
  double period_s = 0.0;  ///< > 0: the schedule repeats with this period [s]
  std::vector<LightEvent> events;

  /// Throws roft::Error naming the event (index and type) whose fields are out of range.
  void validate() const {
    require(ambient >= 0 && std::isfinite(ambient), "lighting: ambient must be finite and >= 0");
    require(period_s >= 0 && std::isfinite(period_s), "lighting: period_s must be finite and >= 0");
    for (std::size_t i = 0; i < events.size(); ++i) {
      const LightEvent& e = events[i];
      const std::string w = "lighting event " + std::to_string(i) + ": ";
      switch (e.type) {
        case LightEventType::gain_jump:
          require(e.factor > 0 && e.recover_s >= 0, w + "gain_jump needs factor > 0 and recover_s >= 0");
          break;
        case LightEventType::ramp: require(e.t1 > e.t0 && e.to >= 0, w + "ramp needs t1 > t0 and to >= 0"); break;
        case LightEventType::flicker:
          require(e.t1 > e.t0 && e.freq_hz > 0 && e.depth >= 0 && e.depth <= 1,
                  w + "flicker needs t1 > t0, freq_hz > 0 and depth in [0, 1]");
          break;
        case LightEventType::lights_off:
          require(e.t1 > e.t0 && e.level >= 0 && e.fade_s >= 0 && 2 * e.fade_s <= e.t1 - e.t0,
                  w + "lights_off needs t1 > t0, level >= 0, 0 <= fade_s <= (t1 - t0)/2");
          break;
        case LightEventType::spot:
          require(e.t1 > e.t0 && e.radius_m > 0 && e.intensity >= 0,
                  w + "spot needs t1 > t0, radius_m > 0 and intensity >= 0");
          break;
      }
    }
  }

  /// The lighting at t [s] in the room [lo, hi] (for the spots' coordinates).
  LightState at(double t, const Eigen::Vector3d& room_lo, const Eigen::Vector3d& room_hi) const {
    if (period_s > 0) t = std::fmod(std::max(t, 0.0), period_s);
    LightState s;
    s.ambient = ambient;
    for (const LightEvent& e : events) {
      switch (e.type) {
        case LightEventType::gain_jump:
          if (t >= e.t0) s.gain *= e.recover_s > 0 ? std::pow(e.factor, std::exp(-(t - e.t0) / e.recover_s)) : e.factor;
          break;
        case LightEventType::ramp:
          s.gain *= 1.0 + (e.to - 1.0) * std::clamp((t - e.t0) / (e.t1 - e.t0), 0.0, 1.0);
          break;
        case LightEventType::flicker:
          if (t >= e.t0 && t <= e.t1) s.gain *= 1.0 + e.depth * std::sin(6.283185307179586 * e.freq_hz * (t - e.t0));
          break;
        case LightEventType::lights_off:
          if (t >= e.t0 && t <= e.t1) {
            double w = 1.0;  // 1 fully off
            if (e.fade_s > 0) w = std::min({1.0, (t - e.t0) / e.fade_s, (e.t1 - t) / e.fade_s});
            s.ambient *= 1.0 + (e.level - 1.0) * w;
          }
          break;
        case LightEventType::spot:
          if (t >= e.t0 && t <= e.t1) {
            const double f = (t - e.t0) / (e.t1 - e.t0);
            const Eigen::Vector3d n = e.from + f * (e.to_pos - e.from);
            s.spots.push_back({room_lo + n.cwiseProduct(room_hi - room_lo), e.radius_m, e.intensity});
          }
          break;
      }
    }
    return s;
  }
};

}  // namespace roft::sim
