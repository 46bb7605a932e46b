// roft/sim/scene.hpp — a room of textured planes: floor, ceiling, four walls and axis-aligned
// boxes standing on the floor, sized to contain a trajectory; plus optional bright markers.
//
// World frame W (z up, metres). The room is the axis-aligned box [lo, hi]; a box obstacle is an
// axis-aligned [lo, hi] inside it. Each face shows a Surface: a mip-mapped periodic Texture laid
// on the plane with texel size texel_m (coordinates: walls (horizontal, z), floor and ceiling
// (x, y)), shifted by offset_m, with albedo
//   ρ = clamp(albedo + strength (τ - 0.5), 0, 1),   τ ∈ [0, 1] the texture value
// (strength 0: uniform, "textureless"; 1: the texture's full contrast). A Marker is an emissive
// Gaussian spot on whatever surface lies near it: radiance += intensity exp(-|x - p_w|² / 2σ²),
// for geometry checks (its image centroid is the projection of p_w). Faces are told apart by a
// fixed light from above, a factor on the reflected light by face orientation (s = shading):
// upward faces (floor, box tops) 1, x-facing walls 1 - 0.75 s, y-facing 1 - 1.25 s, downward
// faces (ceiling) 1 - 2 s; s = 0 makes every face equally lit.
//
// build_scene: the room is the bounding box of the trajectory's positions grown by margin_m
// horizontally, floor_margin_m below and ceiling_margin_m above (and to at least min_size_m);
// boxes get random sizes and places on the floor, rejected (re-drawn, up to 400 tries) while
// closer than clearance_m to any trajectory sample. Deterministic for params.seed.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/sim/random.hpp"
#include "roft/sim/texture.hpp"
#include "roft/sim/trajectory.hpp"

namespace roft::sim {

/// How a face looks (see the header's top).
struct Surface {
  int texture = 0;                                      ///< index into Scene::textures
  double texel_m = 0.005;                               ///< texel size on the plane [m]
  double strength = 1.0;                                ///< texture contrast, 0 uniform .. 1 full
  double albedo = 0.5;                                  ///< mean reflectance [0, 1]
  Eigen::Vector2d offset_m = Eigen::Vector2d::Zero();   ///< texture shift on the plane [m]
};

/// An axis-aligned box obstacle [lo, hi] (metres, W) showing `surface` on all its faces.
struct Box {
  Eigen::Vector3d lo, hi;
  int surface = 0;
};

/// An emissive Gaussian spot (see the header's top).
struct Marker {
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();  ///< centre [m]
  double sigma_m = 0.01;                          ///< standard deviation [m]
  double intensity = 1.0;                         ///< peak radiance added (albedo units)
};

/// A ray's first surface: distance t along the unit ray [m], the point, the face's axis
/// (0 x, 1 y, 2 z) and the surface.
struct Hit {
  double t = std::numeric_limits<double>::infinity();
  int surface = -1;
  int axis = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  bool valid() const { return surface >= 0; }
};

/// The room, its boxes and markers.
struct Scene {
  Eigen::Vector3d lo = Eigen::Vector3d(-5, -5, 0), hi = Eigen::Vector3d(5, 5, 3);  ///< the room [m]
  int room_surface[6] = {0, 0, 0, 0, 0, 0};  ///< faces -x, +x, -y, +y, floor (-z), ceiling (+z)
  std::vector<Box> boxes;
  std::vector<Surface> surfaces;
  std::vector<Texture> textures;
  std::vector<Marker> markers;
  double shading = 0.2;  ///< s of the header's top

  /// The orientation factor of the header's top for a hit on a face of `axis` seen along d.
  double face_factor(int axis, const Eigen::Vector3d& d) const {
    if (axis == 2) return d.z() < 0 ? 1.0 : 1.0 - 2.0 * shading;
    return axis == 0 ? 1.0 - 0.75 * shading : 1.0 - 1.25 * shading;
  }

  /// The first surface along o + t d (d unit, o inside the room). Invalid hit if o is outside.
  Hit intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    Hit h;
    if ((o.array() < lo.array()).any() || (o.array() > hi.array()).any()) return h;
    for (int a = 0; a < 3; ++a) {
      if (d[a] == 0) continue;
      const bool up = d[a] > 0;
      const double t = ((up ? hi[a] : lo[a]) - o[a]) / d[a];
      if (t < h.t) h.t = t, h.axis = a, h.surface = room_surface[2 * a + (up ? 1 : 0)];
    }
    for (const Box& b : boxes) {
      double t0 = 0, t1 = h.t;
      int axis = -1;
      bool miss = false;
      for (int a = 0; a < 3 && !miss; ++a) {
        if (d[a] == 0) {
          miss = o[a] < b.lo[a] || o[a] > b.hi[a];
          continue;
        }
        double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        if (ta > t0) t0 = ta, axis = a;
        t1 = std::min(t1, tb);
        miss = t0 > t1;
      }
      if (!miss && axis >= 0 && t0 < h.t) h.t = t0, h.axis = axis, h.surface = b.surface;
    }
    if (h.valid()) h.p = o + h.t * d;
    return h;
  }

  /// The texture coordinates [m] of point p on a face of axis `axis` (see the header's top).
  static Eigen::Vector2d plane_coords(const Eigen::Vector3d& p, int axis) {
    switch (axis) {
      case 0: return {p.y(), p.z()};
      case 1: return {p.x(), p.z()};
      default: return {p.x(), p.y()};
    }
  }

  /// The albedo at a hit, the texture read with footprint `footprint_m` [m] per image sample.
  double albedo(const Hit& h, double footprint_m) const {
    const Surface& s = surfaces[h.surface];
    if (s.strength == 0.0) return s.albedo;
    const Eigen::Vector2d c = (plane_coords(h.p, h.axis) + s.offset_m) / s.texel_m;
    const double lod = std::log2(std::max(footprint_m / s.texel_m, 1e-6));
    const double tau = textures[s.texture].sample(c.x(), c.y(), lod);
    return std::clamp(s.albedo + s.strength * (tau - 0.5), 0.0, 1.0);
  }

  /// Emissive radiance of the markers at p.
  double emission(const Eigen::Vector3d& p) const {
    double e = 0;
    for (const Marker& m : markers) {
      const double r2 = (p - m.p_w).squaredNorm();
      if (r2 < 50 * m.sigma_m * m.sigma_m) e += m.intensity * std::exp(-0.5 * r2 / (m.sigma_m * m.sigma_m));
    }
    return e;
  }
};

/// Parameters of build_scene (see the header's top). Strengths 0 .. 1 per surface group.
struct SceneParams {
  double margin_m = 1.5, floor_margin_m = 0.3, ceiling_margin_m = 1.2, min_size_m = 4.0;
  int boxes = 6;
  double box_min_m = 0.4, box_max_m = 1.2, clearance_m = 0.6;
  double texel_m = 0.005;
  int texture_size = 1024;
  double albedo = 0.5;
  double shading = 0.2;  ///< Scene::shading
  double wall_strength = 1.0, floor_strength = 1.0, ceiling_strength = 0.8, box_strength = 1.0;
  TextureKind wall_texture = TextureKind::mixed, floor_texture = TextureKind::bricks,
              ceiling_texture = TextureKind::noise, box_texture = TextureKind::blobs;
  std::uint64_t seed = 1;
};

/// The room around `positions` (W, metres; e.g. the trajectory's camera positions).
inline Scene build_scene(const std::vector<Eigen::Vector3d>& positions, const SceneParams& p) {
  require(!positions.empty(), "build_scene: no trajectory positions to contain");
  require(p.shading >= 0 && p.shading <= 0.5, "build_scene: shading must be in [0, 0.5]");
  require(p.texel_m > 0 && p.margin_m >= 0 && p.box_min_m > 0 && p.box_max_m >= p.box_min_m && p.boxes >= 0,
          "build_scene: texel_m, box sizes must be > 0 (box_max_m >= box_min_m), margins and boxes >= 0");
  Scene s;
  Eigen::Vector3d lo = positions.front(), hi = lo;
  for (const auto& q : positions) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
  lo -= Eigen::Vector3d(p.margin_m, p.margin_m, p.floor_margin_m);
  hi += Eigen::Vector3d(p.margin_m, p.margin_m, p.ceiling_margin_m);
  for (int a = 0; a < 3; ++a) {
    const double need = (a == 2 ? 0.6 : 1.0) * p.min_size_m - (hi[a] - lo[a]);
    if (need > 0) lo[a] -= (a == 2 ? 0.0 : 0.5 * need), hi[a] += (a == 2 ? need : 0.5 * need);
  }
  s.lo = lo, s.hi = hi;
  s.shading = p.shading;
  Rng rng(p.seed);
  auto add_surface = [&](TextureKind kind, double strength) {
    TextureParams tp;
    tp.kind = strength > 0 ? kind : TextureKind::uniform;
    tp.size = p.texture_size;
    tp.seed = rng.bits();
    s.textures.push_back(make_texture(tp));
    Surface sf;
    sf.texture = static_cast<int>(s.textures.size()) - 1;
    sf.texel_m = p.texel_m;
    sf.strength = strength;
    sf.albedo = p.albedo;
    sf.offset_m = Eigen::Vector2d(rng.uniform(0, 10), rng.uniform(0, 10));
    s.surfaces.push_back(sf);
    return static_cast<int>(s.surfaces.size()) - 1;
  };
  for (int f = 0; f < 4; ++f) s.room_surface[f] = add_surface(p.wall_texture, p.wall_strength);
  s.room_surface[4] = add_surface(p.floor_texture, p.floor_strength);
  s.room_surface[5] = add_surface(p.ceiling_texture, p.ceiling_strength);
  for (int b = 0; b < p.boxes; ++b) {
    for (int attempt = 0; attempt < 400; ++attempt) {
      const Eigen::Vector3d size(rng.uniform(p.box_min_m, p.box_max_m), rng.uniform(p.box_min_m, p.box_max_m),
                                 rng.uniform(p.box_min_m, p.box_max_m));
      Box bx;
      bx.lo = Eigen::Vector3d(rng.uniform(lo.x(), hi.x() - size.x()), rng.uniform(lo.y(), hi.y() - size.y()), lo.z());
      bx.hi = bx.lo + size;
      bool clear = true;
      for (const auto& q : positions) {
        const Eigen::Vector3d d = (bx.lo - q).cwiseMax(q - bx.hi).cwiseMax(0.0);
        if (d.norm() < p.clearance_m) {
          clear = false;
          break;
        }
      }
      if (!clear) continue;
      bx.surface = add_surface(p.box_texture, p.box_strength);
      s.boxes.push_back(bx);
      break;
    }
  }
  return s;
}

/// The positions of frame C (e.g. the camera, T_b_c) along a trajectory over [t_a, t_b] [s], every step_s.
inline std::vector<Eigen::Vector3d> sample_positions(const Trajectory& tr, double t_a, double t_b,
                                                     const Eigen::Isometry3d& T_b_c = Eigen::Isometry3d::Identity(),
                                                     double step_s = 0.05) {
  std::vector<Eigen::Vector3d> out;
  for (double t = t_a;; t += step_s) {
    const double tt = std::min(t, t_b);
    out.push_back((tr.at(tt).T_w_b * T_b_c).translation());
    if (tt >= t_b) break;
  }
  return out;
}

}  // namespace roft::sim
