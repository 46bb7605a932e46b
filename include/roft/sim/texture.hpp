// roft/sim/texture.hpp — deterministic procedural textures with a mip pyramid and filtered lookup.
//
// A Texture is a periodic (tileable) S x S albedo image, S a power of two, values in [0, 1], with
// mip levels l = 1 .. log2 S made by 2x2 box averaging. sample(u, v, lod) reads it trilinearly:
// bilinear at levels floor(lod) and floor(lod) + 1 (wrap-around addressing), blended by the
// fraction; (u, v) are level-0 texel coordinates, texel centres at integer + 0.5; lod = log2 of
// the footprint of one image sample in texels (0: one texel per sample). This is what keeps a
// distant, fine texture from aliasing (it averages instead).
//
// Generators (make_texture), all periodic with period S so a surface can repeat them:
//   noise    fractal value noise: Σ_o 0.5^o N(2^o f0 x), N a smoothstep-interpolated lattice of
//            uniform values, 7 octaves, f0 = 8 cells per period
//   blobs    low-contrast noise under ~350 sharp-edged discs, ellipses and rectangles of random
//            grey (corner- and edge-rich: GFTT finds features, RAFT has structure)
//   bricks   a running-bond brick wall: per-brick grey, dark mortar lines, noise on top
//   mixed    blobs over bricks-like panels (the walls' default)
// Baked with 2x2 supersampling per texel (the sharp edges are anti-aliased; the smooth noise is
// evaluated once per texel). The mean is moved to
// 0.5 and the values clamped to [0, 1]; Surface::strength scales the contrast at render time.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/sim/random.hpp"

namespace roft::sim {

/// A mip-mapped periodic grey texture (see the header's top).
class Texture {
 public:
  Texture() = default;
  /// From a level-0 image of size x size values (row-major), size a power of two >= 1.
  Texture(int size, std::vector<float> level0) {
    require(size >= 1 && (size & (size - 1)) == 0 && level0.size() == static_cast<std::size_t>(size) * size,
            "Texture: size " + std::to_string(size) + " must be a power of two with size² values");
    levels_.push_back(std::move(level0));
    sizes_.push_back(size);
    while (sizes_.back() > 1) {
      const int s = sizes_.back(), h = s / 2;
      const std::vector<float>& a = levels_.back();
      std::vector<float> b(static_cast<std::size_t>(h) * h);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < h; ++x)
          b[y * h + x] = 0.25f * (a[(2 * y) * s + 2 * x] + a[(2 * y) * s + 2 * x + 1] + a[(2 * y + 1) * s + 2 * x] +
                                  a[(2 * y + 1) * s + 2 * x + 1]);
      levels_.push_back(std::move(b));
      sizes_.push_back(h);
    }
  }

  int size() const { return sizes_.empty() ? 0 : sizes_[0]; }
  int num_levels() const { return static_cast<int>(levels_.size()); }
  const std::vector<float>& level(int l) const { return levels_[l]; }
  /// Mean value (the last level).
  float mean() const { return levels_.back()[0]; }

  /// Bilinear value at level l, (u, v) in level-0 texels, wrapped.
  float bilinear(int l, double u, double v) const {
    const int s = sizes_[l];
    const double scale = 1.0 / (1 << l);
    const double x = u * scale - 0.5, y = v * scale - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const float ax = static_cast<float>(x - fx), ay = static_cast<float>(y - fy);
    const int m = s - 1;
    const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
    const int x0 = static_cast<int>(ix & m), x1 = static_cast<int>((ix + 1) & m);
    const int y0 = static_cast<int>(iy & m), y1 = static_cast<int>((iy + 1) & m);
    const float* d = levels_[l].data();
    const float top = d[y0 * s + x0] + ax * (d[y0 * s + x1] - d[y0 * s + x0]);
    const float bot = d[y1 * s + x0] + ax * (d[y1 * s + x1] - d[y1 * s + x0]);
    return top + ay * (bot - top);
  }

  /// Trilinear lookup (see the header's top); lod < 0 is taken as 0 (magnification: bilinear).
  float sample(double u, double v, double lod) const {
    const int L = num_levels();
    if (!(lod > 0)) return bilinear(0, u, v);
    if (lod >= L - 1) return levels_[L - 1][0];
    const int l0 = static_cast<int>(lod);
    const float f = static_cast<float>(lod - l0);
    const float a = bilinear(l0, u, v), b = bilinear(l0 + 1, u, v);
    return a + f * (b - a);
  }

 private:
  std::vector<std::vector<float>> levels_;
  std::vector<int> sizes_;
};

enum class TextureKind { noise, blobs, bricks, mixed, uniform };

inline const char* to_string(TextureKind k) {
  switch (k) {
    case TextureKind::noise: return "noise";
    case TextureKind::blobs: return "blobs";
    case TextureKind::bricks: return "bricks";
    case TextureKind::mixed: return "mixed";
    case TextureKind::uniform: return "uniform";
  }
  return "?";
}

/// TextureKind from its name; throws roft::Error naming `where` and the accepted names.
inline TextureKind texture_kind_from_string(const std::string& s, const std::string& where) {
  for (TextureKind k : {TextureKind::noise, TextureKind::blobs, TextureKind::bricks, TextureKind::mixed, TextureKind::uniform})
    if (s == to_string(k)) return k;
  throw Error(where + ": texture '" + s + "', expected noise, blobs, bricks, mixed or uniform");
}

struct TextureParams {
  TextureKind kind = TextureKind::mixed;
  int size = 1024;           ///< texels per period (power of two)
  std::uint64_t seed = 1;
  int shapes = 350;          ///< discs/ellipses/rectangles for blobs and mixed
};

namespace detail {

/// Periodic value noise: lattice of `cells` x `cells` uniform values, smoothstep interpolation;
/// x, y in [0, 1) periods.
class ValueNoise {
 public:
  ValueNoise(int cells, Rng& rng) : n_(cells), v_(static_cast<std::size_t>(cells) * cells) {
    for (auto& x : v_) x = static_cast<float>(rng.uniform());
  }
  float operator()(double x, double y) const {
    const double X = x * n_, Y = y * n_;
    const double fx = std::floor(X), fy = std::floor(Y);
    double ax = X - fx, ay = Y - fy;
    ax = ax * ax * (3 - 2 * ax);
    ay = ay * ay * (3 - 2 * ay);
    const int x0 = wrap(static_cast<int64_t>(fx)), y0 = wrap(static_cast<int64_t>(fy));
    const int x1 = wrap(x0 + 1), y1 = wrap(y0 + 1);
    const double a = v_[y0 * n_ + x0], b = v_[y0 * n_ + x1], c = v_[y1 * n_ + x0], d = v_[y1 * n_ + x1];
    return static_cast<float>((a + ax * (b - a)) + ay * ((c + ax * (d - c)) - (a + ax * (b - a))));
  }

 private:
  int wrap(int64_t i) const { return static_cast<int>(((i % n_) + n_) % n_); }
  int n_;
  std::vector<float> v_;
};

/// Fractal sum of `octaves` value noises, 8 · 2^o cells; values in about [0, 1].
class Fbm {
 public:
  Fbm(Rng& rng, int octaves, int base_cells = 8) {
    for (int o = 0; o < octaves; ++o) layers_.emplace_back(base_cells << o, rng);
  }
  float operator()(double x, double y) const {
    double s = 0, w = 1, tot = 0;
    for (const auto& l : layers_) s += w * l(x, y), tot += w, w *= 0.5;
    return static_cast<float>(s / tot);
  }

 private:
  std::vector<ValueNoise> layers_;
};

struct Shape {
  int type;  // 0 disc/ellipse, 1 rectangle
  double cx, cy, rx, ry, angle, grey;
};

/// Whether point (x, y) (periods, unwrapped: the caller wraps) is inside the shape.
inline bool inside(const Shape& s, double x, double y) {
  const double c = std::cos(s.angle), sn = std::sin(s.angle);
  const double dx = x - s.cx, dy = y - s.cy;
  const double u = c * dx + sn * dy, v = -sn * dx + c * dy;
  return s.type == 0 ? (u * u) / (s.rx * s.rx) + (v * v) / (s.ry * s.ry) <= 1.0 : std::abs(u) <= s.rx && std::abs(v) <= s.ry;
}

}  // namespace detail

/// A procedural texture (see the header's top). Deterministic for params.seed.
inline Texture make_texture(const TextureParams& p) {
  require(p.size >= 8 && (p.size & (p.size - 1)) == 0,
          "make_texture: size " + std::to_string(p.size) + ", expected a power of two >= 8");
  Rng rng(p.seed * 0x9E3779B97F4A7C15ull + 12345);
  const int S = p.size;
  std::vector<float> img(static_cast<std::size_t>(S) * S, 0.5f);
  if (p.kind == TextureKind::uniform) return Texture(S, std::move(img));
  const detail::Fbm fbm(rng, 7);
  std::vector<detail::Shape> shapes;
  if (p.kind == TextureKind::blobs || p.kind == TextureKind::mixed) {
    for (int i = 0; i < p.shapes; ++i) {
      detail::Shape s;
      s.type = rng.uniform() < 0.45 ? 1 : 0;
      s.cx = rng.uniform(), s.cy = rng.uniform();
      const double r = 0.006 + 0.05 * std::pow(rng.uniform(), 2.0);
      s.rx = r * rng.uniform(0.5, 1.5), s.ry = r * rng.uniform(0.5, 1.5);
      s.angle = rng.uniform(0, 3.14159);
      s.grey = rng.uniform(0.05, 0.95);
      shapes.push_back(s);
    }
  }
  // Bricks: rows of 16 per period, 8 bricks per row, running bond.
  const int rows = 16, per_row = 8;
  std::vector<double> brick_grey(rows * per_row);
  for (auto& g : brick_grey) g = rng.uniform(0.3, 0.8);
  auto bricks = [&](double x, double y) {
    const double Y = y * rows;
    const int r = static_cast<int>(std::floor(Y)) % rows;
    const double X = x * per_row + (r % 2 ? 0.5 : 0.0);
    const int c = static_cast<int>(std::floor(X)) % per_row;
    const double fx = X - std::floor(X), fy = Y - std::floor(Y);
    const double mortar = 0.04;
    if (fy < mortar * 2 || fx < mortar) return 0.12;
    return brick_grey[r * per_row + c];
  };
  // Base layer at 2S x 2S (2x2 supersampling), shapes painted over their bounding boxes in
  // order (wrapped), then averaged down to S x S.
  const int S2 = 2 * S;
  std::vector<float> hi(static_cast<std::size_t>(S2) * S2);
  std::vector<float> noise_hi(hi.size());
  // The noise is smooth at the texel scale (finest octave: 2 texels per cell): evaluated per texel.
  std::vector<float> noise_lo(static_cast<std::size_t>(S) * S);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) noise_lo[static_cast<std::size_t>(y) * S + x] = fbm((x + 0.5) / S, (y + 0.5) / S);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < S2; ++y)
    for (int x = 0; x < S2; ++x) {
      const double u = (x + 0.5) / S2, v = (y + 0.5) / S2;
      const double n = noise_lo[static_cast<std::size_t>(y / 2) * S + x / 2];
      double val = 0.5;
      switch (p.kind) {
        case TextureKind::noise: val = 0.5 + 1.6 * (n - 0.5); break;
        case TextureKind::bricks: val = bricks(u, v) + 0.5 * (n - 0.5); break;
        case TextureKind::blobs: val = 0.5 + 0.6 * (n - 0.5); break;
        case TextureKind::mixed: val = 0.6 * bricks(u, v) + 0.2 + 0.5 * (n - 0.5); break;
        case TextureKind::uniform: break;
      }
      hi[static_cast<std::size_t>(y) * S2 + x] = static_cast<float>(val);
      noise_hi[static_cast<std::size_t>(y) * S2 + x] = static_cast<float>(n - 0.5);
    }
  for (const auto& sh : shapes) {
    const double r = std::max(sh.rx, sh.ry);
    const int x0 = static_cast<int>(std::floor((sh.cx - r) * S2)), x1 = static_cast<int>(std::ceil((sh.cx + r) * S2));
    const int y0 = static_cast<int>(std::floor((sh.cy - r) * S2)), y1 = static_cast<int>(std::ceil((sh.cy + r) * S2));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double u = (x + 0.5) / S2, v = (y + 0.5) / S2;
        if (!detail::inside(sh, u, v)) continue;
        const std::size_t i = static_cast<std::size_t>(((y % S2) + S2) % S2) * S2 + ((x % S2) + S2) % S2;
        hi[i] = static_cast<float>(sh.grey + 0.15 * noise_hi[i]);
      }
  }
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      const std::size_t a = static_cast<std::size_t>(2 * y) * S2 + 2 * x;
      img[static_cast<std::size_t>(y) * S + x] = 0.25f * (hi[a] + hi[a + 1] + hi[a + S2] + hi[a + S2 + 1]);
    }
  double mean = 0;
  for (float v : img) mean += v;
  mean /= img.size();
  for (float& v : img) v = std::clamp(static_cast<float>(v - mean + 0.5), 0.0f, 1.0f);
  return Texture(S, std::move(img));
}

}  // namespace roft::sim
