// roft/sim/renderer.hpp — ray casting of a Scene into a camera model: 8-bit grey images like
// EuRoC's, anti-aliased, with optional motion blur, lighting, sensor noise and depth.
//
// Pixel convention: OpenCV's, integer (u, v) at pixel centres; pixel (u, v) covers
// [u - ½, u + ½] x [v - ½, v + ½]. With supersampling n, the pixel's value is the mean of n x n
// rays through (u - ½ + (i + ½)/n, v - ½ + (j + ½)/n), each unprojected by the camera model once
// (Camera::unproject, kept as unit vectors in C). A ray in W: o = p_w_c, d = R_w_c d_c with
// T_w_c = T_w_b(t) T_b_c. Its texture footprint is t / (f n) / √|cos θ| metres (t the hit
// distance, f the mean focal length, θ the incidence angle), which picks the mip level.
//
// Exposure and blur: render(..., t_s, ...) images the trajectory at time t_s [s], the middle of the
// exposure (generate_sequence passes t_cam + td, Kalibr's t_imu = t_cam + td), integrating over
// [t_s - T_e/2, t_s + T_e/2] (T_e = exposure_s) with blur_samples poses at the centres of equal
// sub-intervals (1: no blur), clamped to the trajectory's ends.
// Value per ray: 255 · exposure · g · (ρ · face factor · illumination + emission) (roft/sim/lighting.hpp,
// scene.hpp).
//
// Noise (noise on): I_noisy = I + N(0, read_noise_dn² + shot_noise_dn · I), i.e. shot noise of a
// sensor with shot_noise_dn DN per electron, then rounding and clamping to [0, 255]. The noise of
// frame k, row y is drawn from Rng(hash(seed, k, y)): deterministic for any thread count.
// Depth (optional): z of the pixel centre's hit in C at the middle of the exposure [m] (0: no hit).
// OpenMP over rows.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "roft/camera/camera.hpp"
#include "roft/core/error.hpp"
#include "roft/sim/lighting.hpp"
#include "roft/sim/random.hpp"
#include "roft/sim/scene.hpp"
#include "roft/sim/trajectory.hpp"

namespace roft::sim {

/// How the renderer forms an image (see the header's top).
struct RenderParams {
  int supersample = 2;          ///< n: n x n rays per pixel
  double exposure_s = 0.0;      ///< T_e [s] (blur only when blur_samples > 1)
  int blur_samples = 1;         ///< poses per exposure
  double exposure = 0.75;       ///< DN scale: albedo 0.5 under light 1 gives 255 · 0.75 · 0.5 ≈ 96 DN
  bool noise = true;
  double read_noise_dn = 1.0;   ///< [DN]
  double shot_noise_dn = 0.05;  ///< DN per electron (variance grows by this times the signal)
  std::uint64_t seed = 1;

  void validate() const {
    require(supersample >= 1 && supersample <= 8, "render: supersample must be in 1..8");
    require(blur_samples >= 1 && blur_samples <= 64, "render: blur_samples must be in 1..64");
    require(exposure_s >= 0 && exposure > 0, "render: exposure_s must be >= 0 and exposure > 0");
    require(read_noise_dn >= 0 && shot_noise_dn >= 0, "render: noise parameters must be >= 0");
  }
};

/// One rendered frame.
struct RenderedFrame {
  cv::Mat image;     ///< CV_8UC1, the camera's size
  cv::Mat radiance;  ///< CV_32FC1 [DN], before noise, rounding and clamping
  cv::Mat depth;     ///< CV_32FC1 [m], z in C; empty unless asked
};

/// Renders a Scene through a camera model mounted at T_b_c on a body.
template <class Camera>
class Renderer {
 public:
  Renderer(const Camera& camera, const Eigen::Isometry3d& T_b_c, const RenderParams& params)
      : cam_(camera), T_b_c_(T_b_c), p_(params) {
    p_.validate();
    const int W = cam_.width(), H = cam_.height(), n = p_.supersample;
    rays_.resize(static_cast<std::size_t>(W) * H * n * n * 3);
    centre_.resize(static_cast<std::size_t>(W) * H * 3);
    f_ = 0.5 * (cam_.params()[0] + cam_.params()[1]);
#pragma omp parallel for schedule(static)
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i)
            store(&rays_[((static_cast<std::size_t>(v) * W + u) * n * n + j * n + i) * 3],
                  u - 0.5 + (i + 0.5) / n, v - 0.5 + (j + 0.5) / n);
        store(&centre_[(static_cast<std::size_t>(v) * W + u) * 3], u, v);
      }
  }

  const Camera& camera() const { return cam_; }
  const Eigen::Isometry3d& T_b_c() const { return T_b_c_; }
  const RenderParams& params() const { return p_; }

  /// The frame at trajectory time t_s [s] (the exposure's middle; clamped into the trajectory),
  /// lighting time t_light_s [s] (the schedule's clock); frame_index seeds the noise.
  RenderedFrame render(const Scene& scene, const Trajectory& traj, const LightingSchedule& light, double t_s,
                       double t_light_s, std::uint64_t frame_index, bool want_depth = false) const {
    const int J = p_.exposure_s > 0 ? p_.blur_samples : 1;
    std::vector<Eigen::Isometry3d> poses;
    std::vector<LightState> lights;
    for (int j = 0; j < J; ++j) {
      const double dt = J > 1 ? ((j + 0.5) / J - 0.5) * p_.exposure_s : 0.0;
      const double t = std::clamp(t_s + dt, traj.t_begin(), traj.t_end());
      poses.push_back(traj.at(t).T_w_b * T_b_c_);
      lights.push_back(light.at(t_light_s + dt, scene.lo, scene.hi));
    }
    const Eigen::Isometry3d mid = traj.at(std::clamp(t_s, traj.t_begin(), traj.t_end())).T_w_b * T_b_c_;
    return render_poses(scene, poses, lights, frame_index, want_depth ? &mid : nullptr);
  }

  /// The frame seen from camera poses T_w_c (one per sub-exposure) under lights (one per pose);
  /// depth from *depth_pose if given.
  RenderedFrame render_poses(const Scene& scene, const std::vector<Eigen::Isometry3d>& T_w_c,
                             const std::vector<LightState>& lights, std::uint64_t frame_index,
                             const Eigen::Isometry3d* depth_pose = nullptr) const {
    require(!T_w_c.empty() && T_w_c.size() == lights.size(), "render_poses: expected one light state per pose");
    const int W = cam_.width(), H = cam_.height(), n = p_.supersample, nn = n * n;
    RenderedFrame out;
    out.radiance = cv::Mat(H, W, CV_32FC1);
    out.image = cv::Mat(H, W, CV_8UC1);
    if (depth_pose) out.depth = cv::Mat(H, W, CV_32FC1);
    const double scale = 255.0 * p_.exposure / (static_cast<double>(nn) * T_w_c.size());
    const double foot = 1.0 / (f_ * n);
#pragma omp parallel for schedule(dynamic, 4)
    for (int v = 0; v < H; ++v) {
      float* rad = out.radiance.ptr<float>(v);
      for (int u = 0; u < W; ++u) {
        double acc = 0;
        const float* rp = &rays_[(static_cast<std::size_t>(v) * W + u) * nn * 3];
        for (std::size_t k = 0; k < T_w_c.size(); ++k) {
          const Eigen::Matrix3d R = T_w_c[k].linear();
          const Eigen::Vector3d o = T_w_c[k].translation();
          const LightState& L = lights[k];
          double a = 0;
          for (int s = 0; s < nn; ++s) {
            const float* r = rp + 3 * s;
            if (!std::isfinite(r[0])) continue;
            const Eigen::Vector3d d = R * Eigen::Vector3d(r[0], r[1], r[2]);
            a += L.gain * shade(scene, L, o, d, foot);
          }
          acc += a;
        }
        rad[u] = static_cast<float>(acc * scale);
      }
      if (depth_pose) {
        float* dp = out.depth.ptr<float>(v);
        const Eigen::Matrix3d R = depth_pose->linear();
        const Eigen::Vector3d o = depth_pose->translation();
        for (int u = 0; u < W; ++u) {
          const float* r = &centre_[(static_cast<std::size_t>(v) * W + u) * 3];
          dp[u] = 0.f;
          if (!std::isfinite(r[0])) continue;
          const Hit h = scene.intersect(o, R * Eigen::Vector3d(r[0], r[1], r[2]));
          if (h.valid()) dp[u] = static_cast<float>(h.t * r[2]);
        }
      }
      expose_row(rad, out.image.ptr<unsigned char>(v), W, v, frame_index);
    }
    return out;
  }

  /// The 8-bit image of a noise-free radiance (CV_32FC1 [DN], e.g. RenderedFrame::radiance): the noise of
  /// frame frame_index (when noise is on), rounding and clamping, as render() does; so a frame rendered
  /// once gives the images of any number of frame indices, each with its own noise (bench/soak.cpp).
  cv::Mat expose(const cv::Mat& radiance, std::uint64_t frame_index) const {
    require(radiance.type() == CV_32FC1 && !radiance.empty(), "Renderer::expose: expected a non-empty CV_32FC1 radiance");
    cv::Mat image(radiance.rows, radiance.cols, CV_8UC1);
#pragma omp parallel for schedule(static)
    for (int v = 0; v < radiance.rows; ++v)
      expose_row(radiance.ptr<float>(v), image.ptr<unsigned char>(v), radiance.cols, v, frame_index);
    return image;
  }

 private:
  // Row v of frame frame_index: noise drawn from Rng(hash(seed, frame_index, v)), rounded, clamped.
  void expose_row(const float* rad, unsigned char* img, int W, int v, std::uint64_t frame_index) const {
    Rng rng(p_.seed * 0x9E3779B97F4A7C15ull ^ (frame_index * 0xBF58476D1CE4E5B9ull + static_cast<std::uint64_t>(v) * 0x94D049BB133111EBull));
    for (int u = 0; u < W; ++u) {
      double x = rad[u];
      if (p_.noise) x += std::sqrt(p_.read_noise_dn * p_.read_noise_dn + p_.shot_noise_dn * std::max(x, 0.0)) * rng.normal();
      img[u] = static_cast<unsigned char>(std::clamp(std::lround(x), 0L, 255L));
    }
  }

  /// ρ · illumination + emission along one ray (0 if it hits nothing).
  static double shade(const Scene& scene, const LightState& L, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                      double foot) {
    const Hit h = scene.intersect(o, d);
    if (!h.valid()) return 0.0;
    const double cosi = std::max(std::abs(d[h.axis]), 0.02);
    const double rho = scene.albedo(h, h.t * foot / std::sqrt(cosi));
    return rho * scene.face_factor(h.axis, d) * L.illumination(h.p) + scene.emission(h.p);
  }

  void store(float* out, double u, double v) const {
    typename Camera::Vec3 xyz;
    if (!cam_.unproject(typename Camera::Vec2(u, v), xyz)) {
      out[0] = out[1] = out[2] = std::numeric_limits<float>::quiet_NaN();
      return;
    }
    const Eigen::Vector3d d = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]).normalized();
    out[0] = static_cast<float>(d.x()), out[1] = static_cast<float>(d.y()), out[2] = static_cast<float>(d.z());
  }

  Camera cam_;
  Eigen::Isometry3d T_b_c_;
  RenderParams p_;
  double f_ = 1.0;
  std::vector<float> rays_;    ///< per pixel, per sub-sample: unit d_c (x, y, z)
  std::vector<float> centre_;  ///< per pixel: unit d_c through the pixel centre
};

}  // namespace roft::sim
