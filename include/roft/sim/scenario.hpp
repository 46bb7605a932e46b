// roft/sim/scenario.hpp — a scenario as a small JSON file: camera, IMU, trajectory options,
// scene, rendering and lighting schedule. Every key is optional (defaults below); unknown keys,
// wrong types and out-of-range values are errors naming the file and the key path.
//
//   {
//     "name": "normal", "description": "...",
//     "camera":     {"rate_hz": 20, "td_s": 0.0, "sensor_yaml": "",      // "" = EuRoC cam0 built in;
//                    "uma_vi_config": ""},                               // paths relative to the file
//       sensor_yaml: a EuRoC camN/sensor.yaml (camera, T_BS); uma_vi_config: a VINS-Fusion config of
//       UMA-VI's cam2 (roft/io/uma_vi.hpp: camera, body_T_cam0, td and the IMU densities, which the
//       "imu" keys then override); at most one of the two.
//     "imu":        {"rate_hz": 200, "acc_n": 2e-3, "gyr_n": 1.6968e-4, "acc_w": 3e-3, "gyr_w": 1.9393e-5,
//                    "g_norm": 9.81007, "ba0": [0,0,0], "bg0": [0,0,0]},  // EuRoC's Kalibr densities
//     "trajectory": {"time_scale": 1.0, "knot_dt_s": 0.05, "order": 4,   // GT fit; time_scale > 1 plays faster
//                    "random": {"max_speed_mps": 1.0, "max_angular_rate_rps": 1.0, "knot_dt_s": 0.1,
//                               "half_extent_m": [2, 2, 0.5], "center_m": [0, 0, 1.5], "closed_loop": false}},
//     "scene":      {"wall_strength": 1, "floor_strength": 1, "ceiling_strength": 0.8, "box_strength": 1,
//                    "wall_texture": "mixed", "floor_texture": "bricks", "ceiling_texture": "noise",
//                    "box_texture": "blobs", "boxes": 6, "albedo": 0.5, "shading": 0.2, "margin_m": 1.5,
//                    "floor_margin_m": 0.3, "ceiling_margin_m": 1.2, "clearance_m": 0.6,
//                    "texel_m": 0.005, "texture_size": 1024, "seed": 1},
//     "render":     {"supersample": 2, "exposure": 0.75, "exposure_s": 0.0, "blur_samples": 1,
//                    "read_noise_dn": 1.0, "shot_noise_dn": 0.05},
//     "lighting":   {"ambient": 1.0, "period_s": 0, "events": [          // period_s > 0: repeats
//                      {"type": "gain_jump", "t": 3, "factor": 2.5, "recover_s": 0.7},
//                      {"type": "ramp", "t0": 5, "t1": 15, "to": 0.4},
//                      {"type": "flicker", "t0": 8, "t1": 12, "freq_hz": 3, "depth": 0.3},
//                      {"type": "lights_off", "t0": 20, "t1": 23, "level": 0.05, "fade_s": 0.3},
//                      {"type": "spot", "t0": 0, "t1": 30, "from": [0,0.2,0.5], "to": [0,0.8,0.5],
//                       "radius_m": 0.8, "intensity": 5}]}
//   }
// Times of the lighting events count from the sequence's first frame [s]. Units as in the
// headers of trajectory, imu_synthesizer, scene, renderer and lighting.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <set>
#include <sstream>
#include <string>

#include "roft/camera/pinhole_radtan.hpp"
#include "roft/core/error.hpp"
#include "roft/io/calibration.hpp"
#include "roft/io/uma_vi.hpp"
#include "roft/sim/imu_synthesizer.hpp"
#include "roft/sim/lighting.hpp"
#include "roft/sim/renderer.hpp"
#include "roft/sim/scene.hpp"
#include "roft/sim/trajectory.hpp"

namespace roft::sim {

/// Everything a scenario file sets (see the header's top).
struct Scenario {
  std::string name = "default", description, source;  ///< source: the file it came from ("" if none)
  double camera_rate_hz = 20.0;
  double td_s = 0.0;         ///< camera-IMU clock offset [s]: t_imu = t_cam + td
  std::string sensor_yaml;   ///< EuRoC camN/sensor.yaml to use ("" = EuRoC cam0 built in), absolute
  std::string uma_vi_config; ///< or a UMA-VI VINS-Fusion config (camera, extrinsics, td, IMU), absolute
  /// The camera read from sensor_yaml or uma_vi_config (empty: EuRoC cam0 built in).
  std::optional<io::CameraCalibration<camera::PinholeRadtan<double>>> calibration;
  ImuSynthParams imu;
  double time_scale = 1.0;
  FitParams fit;
  RandomParams random;
  SceneParams scene;
  RenderParams render;
  LightingSchedule lighting;
  nlohmann::json json;       ///< the document as read (written next to generated sequences)
};

namespace detail {

/// Reads typed fields of a JSON object, rejecting unknown keys; errors are "file: path: ...".
class JsonFields {
 public:
  JsonFields(const nlohmann::json& j, std::string file, std::string path, std::initializer_list<const char*> keys)
      : j_(j), file_(std::move(file)), path_(std::move(path)) {
    if (!j_.is_object()) fail(path_.empty() ? "the document" : path_, "expected a JSON object, got " + type(j_));
    std::set<std::string> allowed(keys.begin(), keys.end());
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!allowed.count(it.key())) {
        std::string list;
        for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        fail(key(it.key()), "unknown key; expected one of: " + list);
      }
  }
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw Error(file_ + ": " + where + ": " + what);
  }
  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  bool has(const char* k) const { return j_.contains(k); }
  const nlohmann::json& at(const char* k) const { return j_.at(k); }
  const std::string& file() const { return file_; }

  void number(const char* k, double& out, double lo = -1e300, double hi = 1e300) const {
    if (!has(k)) return;
    const auto& v = j_.at(k);
    if (!v.is_number()) fail(key(k), "expected a number, got " + type(v));
    const double x = v.get<double>();
    if (!(x >= lo && x <= hi)) fail(key(k), "is " + v.dump() + ", expected a value in [" + fmt(lo) + ", " + fmt(hi) + "]");
    out = x;
  }
  void integer(const char* k, int& out, int lo, int hi) const {
    if (!has(k)) return;
    const auto& v = j_.at(k);
    if (!v.is_number_integer()) fail(key(k), "expected an integer, got " + type(v));
    const auto x = v.get<long long>();
    if (x < lo || x > hi) fail(key(k), "is " + v.dump() + ", expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    out = static_cast<int>(x);
  }
  void u64(const char* k, std::uint64_t& out) const {
    if (!has(k)) return;
    const auto& v = j_.at(k);
    if (!v.is_number_unsigned()) fail(key(k), "expected a non-negative integer, got " + v.dump());
    out = v.get<std::uint64_t>();
  }
  void boolean(const char* k, bool& out) const {
    if (!has(k)) return;
    const auto& v = j_.at(k);
    if (!v.is_boolean()) fail(key(k), "expected true or false, got " + type(v));
    out = v.get<bool>();
  }
  void string(const char* k, std::string& out) const {
    if (!has(k)) return;
    const auto& v = j_.at(k);
    if (!v.is_string()) fail(key(k), "expected a string, got " + type(v));
    out = v.get<std::string>();
  }
  void vec3(const char* k, Eigen::Vector3d& out) const {
    if (!has(k)) return;
    const auto& v = j_.at(k);
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
      fail(key(k), "expected an array of 3 numbers, got " + v.dump());
    out = Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  }
  void texture(const char* k, TextureKind& out) const {
    std::string s;
    if (!has(k)) return;
    string(k, s);
    out = texture_kind_from_string(s, file_ + ": " + key(k));
  }

 private:
  static std::string type(const nlohmann::json& v) { return std::string(v.type_name()) + " " + v.dump(); }
  static std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }
  const nlohmann::json& j_;
  std::string file_, path_;
};

}  // namespace detail

/// A scenario from a parsed JSON document; `file` names it in errors and anchors relative paths.
inline Scenario parse_scenario(const nlohmann::json& doc, const std::string& file) {
  using detail::JsonFields;
  Scenario sc;
  sc.source = file;
  sc.json = doc;
  const JsonFields top(doc, file, "", {"name", "description", "camera", "imu", "trajectory", "scene", "render", "lighting"});
  top.string("name", sc.name);
  top.string("description", sc.description);
  if (top.has("camera")) {
    const JsonFields c(top.at("camera"), file, "camera", {"rate_hz", "td_s", "sensor_yaml", "uma_vi_config"});
    c.number("rate_hz", sc.camera_rate_hz, 0.1, 1000);
    c.string("sensor_yaml", sc.sensor_yaml);
    c.string("uma_vi_config", sc.uma_vi_config);
    auto resolve = [&](std::string& p) {
      if (!p.empty() && std::filesystem::path(p).is_relative())
        p = (std::filesystem::path(file).parent_path() / p).lexically_normal().string();
    };
    resolve(sc.sensor_yaml);
    resolve(sc.uma_vi_config);
    if (!sc.sensor_yaml.empty() && !sc.uma_vi_config.empty())
      c.fail("camera", "give at most one of sensor_yaml and uma_vi_config");
    if (!sc.sensor_yaml.empty()) {
      sc.calibration = io::read_euroc_sensor_yaml<camera::PinholeRadtan<double>>(sc.sensor_yaml);
      if (!sc.calibration->T_b_c) c.fail("camera.sensor_yaml", sc.sensor_yaml + " has no T_BS");
    }
    if (!sc.uma_vi_config.empty()) {
      const io::UmaViProfile u = io::read_uma_vi_profile(sc.uma_vi_config);
      sc.calibration = io::CameraCalibration<camera::PinholeRadtan<double>>{u.camera, u.T_b_c, std::nullopt, u.td,
                                                                                 u.config_path};
      sc.td_s = u.td;
      sc.imu.noise.acc_n = u.acc_n, sc.imu.noise.gyr_n = u.gyr_n, sc.imu.noise.acc_w = u.acc_w,
      sc.imu.noise.gyr_w = u.gyr_w, sc.imu.noise.g_norm = u.g_norm;
    }
    c.number("td_s", sc.td_s, -1, 1);
  }
  if (top.has("imu")) {
    const JsonFields m(top.at("imu"), file, "imu", {"rate_hz", "acc_n", "gyr_n", "acc_w", "gyr_w", "g_norm", "ba0", "bg0"});
    m.number("rate_hz", sc.imu.rate_hz, 1, 100000);
    m.number("acc_n", sc.imu.noise.acc_n, 1e-12, 10);
    m.number("gyr_n", sc.imu.noise.gyr_n, 1e-12, 10);
    m.number("acc_w", sc.imu.noise.acc_w, 1e-12, 10);
    m.number("gyr_w", sc.imu.noise.gyr_w, 1e-12, 10);
    m.number("g_norm", sc.imu.noise.g_norm, 1, 20);
    m.vec3("ba0", sc.imu.ba0);
    m.vec3("bg0", sc.imu.bg0);
  }
  if (top.has("trajectory")) {
    const JsonFields t(top.at("trajectory"), file, "trajectory", {"time_scale", "knot_dt_s", "order", "random"});
    t.number("time_scale", sc.time_scale, 0.01, 100);
    t.number("knot_dt_s", sc.fit.knot_dt_s, 0.005, 10);
    t.integer("order", sc.fit.order, 4, 6);
    if (sc.fit.order == 5) t.fail(t.key("order"), "is 5, expected 4 (cubic) or 6 (quintic)");
    sc.random.order = sc.fit.order;
    if (t.has("random")) {
      const JsonFields r(t.at("random"), file, "trajectory.random",
                         {"max_speed_mps", "max_angular_rate_rps", "knot_dt_s", "half_extent_m", "center_m", "closed_loop"});
      r.number("max_speed_mps", sc.random.max_speed_mps, 1e-3, 100);
      r.number("max_angular_rate_rps", sc.random.max_angular_rate_rps, 1e-3, 100);
      r.number("knot_dt_s", sc.random.knot_dt_s, 0.005, 10);
      r.vec3("half_extent_m", sc.random.half_extent_m);
      if (!(sc.random.half_extent_m.array() > 0).all()) r.fail(r.key("half_extent_m"), "expected 3 values > 0");
      r.vec3("center_m", sc.random.center_w);
      r.boolean("closed_loop", sc.random.closed_loop);
    }
  }
  if (top.has("scene")) {
    const JsonFields s(top.at("scene"), file, "scene",
                       {"wall_strength", "floor_strength", "ceiling_strength", "box_strength", "wall_texture",
                        "floor_texture", "ceiling_texture", "box_texture", "boxes", "albedo", "shading", "margin_m",
                        "floor_margin_m", "ceiling_margin_m", "clearance_m", "texel_m", "texture_size", "seed"});
    SceneParams& p = sc.scene;
    s.number("wall_strength", p.wall_strength, 0, 2);
    s.number("floor_strength", p.floor_strength, 0, 2);
    s.number("ceiling_strength", p.ceiling_strength, 0, 2);
    s.number("box_strength", p.box_strength, 0, 2);
    s.texture("wall_texture", p.wall_texture);
    s.texture("floor_texture", p.floor_texture);
    s.texture("ceiling_texture", p.ceiling_texture);
    s.texture("box_texture", p.box_texture);
    s.integer("boxes", p.boxes, 0, 100);
    s.number("albedo", p.albedo, 0, 1);
    s.number("shading", p.shading, 0, 0.5);
    s.number("margin_m", p.margin_m, 0, 100);
    s.number("floor_margin_m", p.floor_margin_m, 0, 100);
    s.number("ceiling_margin_m", p.ceiling_margin_m, 0, 100);
    s.number("clearance_m", p.clearance_m, 0, 100);
    s.number("texel_m", p.texel_m, 1e-4, 1);
    s.integer("texture_size", p.texture_size, 8, 8192);
    if (p.texture_size & (p.texture_size - 1)) s.fail(s.key("texture_size"), "is " + std::to_string(p.texture_size) + ", expected a power of two");
    s.u64("seed", p.seed);
  }
  if (top.has("render")) {
    const JsonFields r(top.at("render"), file, "render",
                       {"supersample", "exposure", "exposure_s", "blur_samples", "read_noise_dn", "shot_noise_dn"});
    r.integer("supersample", sc.render.supersample, 1, 8);
    r.number("exposure", sc.render.exposure, 1e-4, 100);
    r.number("exposure_s", sc.render.exposure_s, 0, 1);
    r.integer("blur_samples", sc.render.blur_samples, 1, 64);
    r.number("read_noise_dn", sc.render.read_noise_dn, 0, 100);
    r.number("shot_noise_dn", sc.render.shot_noise_dn, 0, 100);
  }
  if (top.has("lighting")) {
    const JsonFields l(top.at("lighting"), file, "lighting", {"ambient", "period_s", "events"});
    l.number("ambient", sc.lighting.ambient, 0, 100);
    l.number("period_s", sc.lighting.period_s, 0, 1e6);
    if (l.has("events")) {
      const auto& ev = l.at("events");
      if (!ev.is_array()) l.fail("lighting.events", "expected an array of events, got " + ev.dump());
      for (std::size_t i = 0; i < ev.size(); ++i) {
        const std::string path = "lighting.events[" + std::to_string(i) + "]";
        if (!ev[i].is_object() || !ev[i].contains("type") || !ev[i]["type"].is_string())
          throw Error(file + ": " + path + ": expected an object with a \"type\" string");
        const std::string type = ev[i]["type"].get<std::string>();
        LightEvent e;
        if (type == "gain_jump") {
          const JsonFields f(ev[i], file, path, {"type", "t", "factor", "recover_s"});
          e.type = LightEventType::gain_jump;
          f.number("t", e.t0, 0, 1e6);
          f.number("factor", e.factor, 1e-3, 1e3);
          f.number("recover_s", e.recover_s, 0, 1e6);
        } else if (type == "ramp") {
          const JsonFields f(ev[i], file, path, {"type", "t0", "t1", "to"});
          e.type = LightEventType::ramp;
          f.number("t0", e.t0, 0, 1e6);
          f.number("t1", e.t1, 0, 1e6);
          f.number("to", e.to, 0, 1e3);
        } else if (type == "flicker") {
          const JsonFields f(ev[i], file, path, {"type", "t0", "t1", "freq_hz", "depth"});
          e.type = LightEventType::flicker;
          f.number("t0", e.t0, 0, 1e6);
          f.number("t1", e.t1, 0, 1e6);
          f.number("freq_hz", e.freq_hz, 1e-3, 1e4);
          f.number("depth", e.depth, 0, 1);
        } else if (type == "lights_off") {
          const JsonFields f(ev[i], file, path, {"type", "t0", "t1", "level", "fade_s"});
          e.type = LightEventType::lights_off;
          f.number("t0", e.t0, 0, 1e6);
          f.number("t1", e.t1, 0, 1e6);
          f.number("level", e.level, 0, 1);
          f.number("fade_s", e.fade_s, 0, 1e6);
        } else if (type == "spot") {
          const JsonFields f(ev[i], file, path, {"type", "t0", "t1", "from", "to", "radius_m", "intensity"});
          e.type = LightEventType::spot;
          f.number("t0", e.t0, 0, 1e6);
          f.number("t1", e.t1, 0, 1e6);
          f.vec3("from", e.from);
          f.vec3("to", e.to_pos);
          f.number("radius_m", e.radius_m, 1e-3, 100);
          f.number("intensity", e.intensity, 0, 1e3);
        } else {
          throw Error(file + ": " + path + ".type: '" + type +
                      "', expected gain_jump, ramp, flicker, lights_off or spot");
        }
        sc.lighting.events.push_back(e);
      }
    }
    try {
      sc.lighting.validate();
    } catch (const Error& e) {
      throw Error(file + ": " + e.what());
    }
  }
  return sc;
}

/// Reads a scenario file (see the header's top); roft::Error names the file, and the line and
/// column of a JSON syntax error.
inline Scenario read_scenario(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  require(f.good(), path + ": cannot open the scenario file");
  std::stringstream ss;
  ss << f.rdbuf();
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(ss.str(), nullptr, true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for a number beyond double
    throw Error(path + ": not valid JSON: " + e.what());
  }
  return parse_scenario(doc, path);
}

}  // namespace roft::sim
