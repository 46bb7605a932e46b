// roft/flow/photometric_refinement.hpp — sub-pixel refinement of a flow backend's points, with an
// affine brightness model, as a Flow policy wrapper.
//
// RAFT's flow is robust (large motion, lighting changes, weak texture) but, read at a corner, it is
// a smooth field interpolated from a 1/8-resolution grid (1/16 at input scale 0.5): on the
// generator's clean renders its frame-to-frame error at GFTT corners is 0.3-0.4 px (median) against
// KLT's 0.07 px, and chained frame to frame a track drifts 1-2 px in 10 frames (bench/
// track_vs_truth.py). RefinedFlow<Base> keeps Base's estimate as the starting point and refines it
// on the full-resolution images by Gauss-Newton over a (2h+1)^2 patch around the query:
//
//   min_{d, α, β}  Σ_x [ I1'(p + d + x) − α I0(p + x) − β ]²          (I0 previous, I1' next image)
//
// with the displacement d (px) and a gain α and offset β absorbing a brightness change between the
// frames (a gain jump, a flicker, auto-exposure), so the refinement does not undo what makes RAFT
// robust. The refined d replaces Base's only when it is trustworthy: the iterations converged
// (|Δd| < epsilon), it moved at most max_correction_px from Base's estimate, the gain is plausible,
// the patch has texture (smallest eigenvalue of the 2x2 gradient structure tensor per pixel), and the
// zero-mean normalized cross-correlation of the aligned patches is at least min_ncc. By default
// (RefineParams::estimate_noise) RefinedFlow measures the NCC and convergence gates against each
// frame's estimated noise (RefineParams::noise_dn: the NCC of the noise-free patches, convergence at
// the noise-limited precision), so that a dim, noisy frame's precise alignments are not refused.
// Otherwise Base's estimate stands (ok[i] is Base's). Pixel convention: (0, 0) is the centre of the top-left
// pixel; images are bilinearly interpolated, gradients are central differences.
//
// This step is roft's addition to the paper's tracker (which reads RAFT's flow alone); the
// experiment reports both (docs/results.md).
#pragma once

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/flow/flow_policy.hpp"
#include "roft/flow/image_statistics.hpp"

namespace roft::flow {

/// Settings of the refinement (defaults chosen on the generator's renders, docs/frontend.md).
struct RefineParams {
  int half_window = 5;              ///< patch is (2h+1)^2 pixels
  int max_iterations = 10;          ///< Gauss-Newton steps
  double epsilon_px = 0.01;         ///< converged when the displacement update is below this
  double max_correction_px = 1.5;   ///< farthest the refined point may move from Base's estimate
  double min_gain = 0.25, max_gain = 4.0;  ///< plausible brightness gain α between the frames
  double min_eigenvalue = 4.0;      ///< smallest structure-tensor eigenvalue per pixel (DN^2 / px^2)
  double min_ncc = 0.8;             ///< zero-mean NCC of the aligned patches
  /// Report a point whose refinement diverged, moved too far or correlates poorly as lost (ok = 0)
  /// instead of keeping Base's estimate; flat and out-of-image points keep Base's estimate either way
  /// (AnchoredFlow, which follows tracks, also loses those flat for too long: AnchorParams::max_flat_frames).
  bool drop_untrusted = false;
  /// RefinedFlow / AnchoredFlow: the sigma (px, 0 = none, at most 50) of a Gaussian pre-smoothing of
  /// the images they prepare (RefineImage(img, sigma)); refine_point and align_template take the
  /// images as given.
  double smooth_sigma_px = 0;
  /// The images' noise standard deviation (DN) the gates allow for; 0: the gates are absolute. With
  /// sigma = noise_dn > 0 the NCC gate applies to the NCC the noise-free patches would have,
  ///   ncc / sqrt(f_T f_I),  f = max(1 - sigma^2 / var, 1/2)       (var: the patch's variance, DN^2)
  /// and the iterations have converged when |Δd| < max(epsilon_px, converge_noise_fraction sigma_d),
  /// sigma_d = sigma sqrt(trace (H^-1)_dd) being the displacement's standard deviation (px) under one
  /// image's noise, from the Gauss-Newton matrix H (under both patches' noise it is sqrt(1 + gain^2)
  /// times that; the fraction was chosen with this sigma_d). Points whose patch is noise-dominated (f = 1/2 bound) get at
  /// most a factor 2 on their NCC.
  double noise_dn = 0;
  double converge_noise_fraction = 0.5;   ///< see noise_dn
  /// RefinedFlow / AnchoredFlow: set noise_dn per frame from the two images (estimate_noise_dn, the
  /// root mean square of the two frames' estimates, times what smooth_sigma_px's blur leaves of white
  /// noise: RefinedFlow::smoothed_noise_gain), replacing the field's value. On by default
  /// (docs/frontend.md section 8: in the dark the absolute gates drop precise alignments); false
  /// keeps noise_dn as given (0: the absolute gates of before).
  bool estimate_noise = true;
  /// The fraction of a patch's samples, in (0, 1], that must lie inside the images for a point to be
  /// refined: the samples outside are left out of the fit, the texture test, the NCC and the residual
  /// (RefineResult::samples counts those used). 1 (the default): the whole patch, so a point within
  /// half_window of the border keeps Base's estimate. 0.5 (docs/frontend.md section 12): the tracks that
  /// reach the border err 2-4x less (0.1-0.7 px median after 5-20 frames on the renders, KLT's 0.2-0.6),
  /// every preset's tracks are more precise, and yet the odometry is not better (25 of 36 rendered runs
  /// at or under KLT's ATE against 26; the recorded MH_01 30 s with auto-exposure jumps 0.0221 m against
  /// 0.0093): not the default.
  double min_inside_fraction = 1.0;
  /// With window_noise_ref_dn > 0 the patch grows with the noise (noise_dn > 0, estimated per frame or
  /// given): RefinedFlow and AnchoredFlow use, for a frame whose noise is sigma = noise_dn,
  ///   h = clamp(round(half_window sigma / window_noise_ref_dn), half_window, max_half_window)
  /// A translation's noise-limited standard deviation falls like sigma / sqrt(patch pixels), so a patch
  /// side growing in proportion to sigma keeps the precision a (2 half_window + 1)^2 patch has at
  /// window_noise_ref_dn. 0 (the default): half_window always; docs/frontend.md section 15 measures
  /// 2.75 DN. refine_point and align_template take half_window as given.
  double window_noise_ref_dn = 0;
  int max_half_window = 10;  ///< the largest half size window_noise_ref_dn may choose
};

/// The patch half size RefineParams' noise rule gives for a frame with noise p.noise_dn (DN):
/// clamp(round(half_window noise_dn / window_noise_ref_dn), half_window, max(half_window, max_half_window)),
/// or half_window when either is 0.
inline int noise_half_window(const RefineParams& p) {
  if (!(p.window_noise_ref_dn > 0) || !(p.noise_dn > 0)) return p.half_window;
  const double h = std::round(p.half_window * p.noise_dn / p.window_noise_ref_dn);
  const int hmax = std::max(p.half_window, p.max_half_window);
  return h >= hmax ? hmax : std::max(p.half_window, static_cast<int>(h));
}

/// Why a point's refinement was or was not used (counted per frame in RefineStats).
enum class RefineOutcome : std::uint8_t {
  refined,          ///< accepted
  not_tracked,      ///< Base had no estimate (ok = 0)
  outside,          ///< the patch leaves one of the images (more than RefineParams::min_inside_fraction allows)
  flat,             ///< too little texture
  diverged,         ///< no convergence, singular system, or implausible gain
  moved_too_far,    ///< converged farther than max_correction_px from Base's estimate
  low_correlation,  ///< NCC below min_ncc
};

/// An outcome that says the point's estimate is doubtful (not merely unrefinable: flat or outside).
constexpr bool untrusted(RefineOutcome o) {
  return o == RefineOutcome::diverged || o == RefineOutcome::moved_too_far || o == RefineOutcome::low_correlation;
}

struct RefineStats {
  int refined = 0, not_tracked = 0, outside = 0, flat = 0, diverged = 0, moved_too_far = 0, low_correlation = 0;
  double mean_correction_px = 0;  ///< over the refined points
  void count(RefineOutcome o) {
    switch (o) {
      case RefineOutcome::refined: ++refined; break;
      case RefineOutcome::not_tracked: ++not_tracked; break;
      case RefineOutcome::outside: ++outside; break;
      case RefineOutcome::flat: ++flat; break;
      case RefineOutcome::diverged: ++diverged; break;
      case RefineOutcome::moved_too_far: ++moved_too_far; break;
      case RefineOutcome::low_correlation: ++low_correlation; break;
    }
  }
};

/// A frame prepared for refinement: intensities and central-difference gradients (CV_32F).
struct RefineImage {
  static constexpr double max_smooth_sigma_px = 50;  ///< larger sigmas are refused (the kernel would overflow)
  cv::Mat intensity, grad_x, grad_y;
  double noise_dn = 0;  ///< the 8-bit image's noise std (DN), when RefinedFlow estimates it (else 0)
  RefineImage() = default;
  /// smooth_sigma_px > 0: the intensities are Gaussian-smoothed first (kernel 2 ceil(3 sigma) + 1, replicated border).
  explicit RefineImage(const cv::Mat& gray8, double smooth_sigma_px = 0) {
    require(!gray8.empty() && gray8.type() == CV_8UC1,
            "RefineImage: expected a non-empty 8-bit single-channel image, got type " + std::to_string(gray8.type()));
    check_smooth_sigma("RefineImage", smooth_sigma_px);
    gray8.convertTo(intensity, CV_32F);
    if (smooth_sigma_px > 0) {
      const int k = smoothing_kernel_size(smooth_sigma_px);
      cv::GaussianBlur(intensity, intensity, cv::Size(k, k), smooth_sigma_px, smooth_sigma_px, cv::BORDER_REPLICATE);
    }
    const cv::Mat k = (cv::Mat_<float>(1, 3) << -0.5f, 0.0f, 0.5f);
    cv::filter2D(intensity, grad_x, CV_32F, k, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    cv::filter2D(intensity, grad_y, CV_32F, k.t(), cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  }
  /// The pre-smoothing kernel's size for sigma > 0 px: 2 ceil(3 sigma) + 1.
  static int smoothing_kernel_size(double sigma) { return 2 * static_cast<int>(std::ceil(3 * sigma)) + 1; }
  /// Throws roft::Error naming `who` unless sigma is in [0, max_smooth_sigma_px] (NaN included).
  static void check_smooth_sigma(const char* who, double sigma) {
    if (sigma >= 0 && sigma <= max_smooth_sigma_px) return;
    char range[96];
    std::snprintf(range, sizeof range, ": smooth_sigma_px must be in [0, %g] px, got %g", max_smooth_sigma_px, sigma);
    throw Error(std::string(who) + range);
  }
  int width() const { return intensity.cols; }
  int height() const { return intensity.rows; }
  /// True when (x, y) can be interpolated (inside [0, W-1] x [0, H-1]).
  bool inside(double x, double y) const { return x >= 0 && y >= 0 && x <= width() - 1 && y <= height() - 1; }
};

namespace internal {
/// Bilinear sample of a CV_32F image at (x, y), which must be inside.
inline float bilinear(const cv::Mat& m, double x, double y) {
  const int x0 = std::min(static_cast<int>(x), m.cols - 2), y0 = std::min(static_cast<int>(y), m.rows - 2);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const float* r0 = m.ptr<float>(y0) + x0;
  const float* r1 = m.ptr<float>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}
}  // namespace internal

/// The refinement of one point: displacement d (px), gain and offset, and the outcome.
struct RefineResult {
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  double gain = 1, offset = 0, ncc = 0;
  /// Σ_x [next(...) − α T(x) − β]² at the result (DN²), once the patch could be sampled there.
  double residual_ss = 0;
  int samples = 0;  ///< the patch samples inside both images that the result used (all, away from the border)
  int iterations = 0;
  /// The iterations met the convergence test (RefineParams::epsilon_px / noise_dn); a `diverged` result
  /// with converged true failed the gain or warp plausibility instead (its gain is the fitted one).
  bool converged = false;
  RefineOutcome outcome = RefineOutcome::diverged;
};

/// A (2h+1)^2 template sampled around p in `img` (row-major, bilinear), for refine_point and for
/// aligning a track's anchor patch; `outside` when less than params.min_inside_fraction of the patch
/// is inside the image (the samples outside are NaN in T, and left out wherever T is used), `flat`
/// when its smallest structure-tensor eigenvalue per sample is below min_eigenvalue, else `refined`
/// (usable).
inline RefineOutcome sample_template(const RefineImage& img, const Eigen::Vector2d& p, const RefineParams& params,
                                     Eigen::VectorXd& T) {
  const int h = params.half_window, n = (2 * h + 1) * (2 * h + 1);
  const bool whole = img.inside(p.x() - h, p.y() - h) && img.inside(p.x() + h, p.y() + h);
  int m = n;  // the samples inside
  if (!whole) {
    m = 0;
    for (int j = -h; j <= h; ++j)
      for (int i = -h; i <= h; ++i) m += img.inside(p.x() + i, p.y() + j);
    if (m < params.min_inside_fraction * n) return RefineOutcome::outside;
  }
  T.resize(n);
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (int j = -h, k = 0; j <= h; ++j)
    for (int i = -h; i <= h; ++i, ++k) {
      if (!whole && !img.inside(p.x() + i, p.y() + j)) {
        T[k] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      T[k] = internal::bilinear(img.intensity, p.x() + i, p.y() + j);
      const double gx = internal::bilinear(img.grad_x, p.x() + i, p.y() + j);
      const double gy = internal::bilinear(img.grad_y, p.x() + i, p.y() + j);
      S += Eigen::Vector2d(gx, gy) * Eigen::RowVector2d(gx, gy);
    }
  const double lambda_min = 0.5 * (S.trace() - std::sqrt(std::pow(S(0, 0) - S(1, 1), 2) + 4 * S(0, 1) * S(0, 1)));
  return lambda_min / m < params.min_eigenvalue ? RefineOutcome::flat : RefineOutcome::refined;
}

namespace internal {
/// align_template_warped for a warp of NW parameters (2: similarity, 4: affine; 0: A_io held, only
/// the displacement, gain and offset estimated).
template <int NW>
RefineResult align_warped(const Eigen::VectorXd& T, const RefineImage& next, const Eigen::Vector2d& p,
                          const Eigen::Vector2d& d0, Eigen::Matrix2d& A_io, const RefineParams& params,
                          double max_warp_scale, const char* who = "align_template_warped") {
  constexpr int N = 2 + NW + 2;  // displacement, warp, gain, offset
  using MatN = Eigen::Matrix<double, N, N>;
  using VecN = Eigen::Matrix<double, N, 1>;
  RefineResult res;
  res.d = d0;
  const int h = params.half_window, n = (2 * h + 1) * (2 * h + 1);
  if (T.size() != n)
    throw Error(std::string(who) + ": the template has " + std::to_string(T.size()) + " samples, expected " +
                std::to_string(n) + " (half_window " + std::to_string(h) + ")");
  Eigen::Vector2d d = d0;
  Eigen::Matrix2d A = A_io;
  if constexpr (NW == 2) A = (Eigen::Matrix2d() << 0.5 * (A(0, 0) + A(1, 1)), -0.5 * (A(1, 0) - A(0, 1)),
                              0.5 * (A(1, 0) - A(0, 1)), 0.5 * (A(0, 0) + A(1, 1))).finished();
  // The patch's four corners decide whether it is whole inside (a linear warp maps the square's hull
  // to the hull of the corners' images). Near the border (or with a template cut by it: NaN samples)
  // only the samples inside both images are used, if they are at least min_inside_fraction of the
  // patch; `valid` marks them, for the current c and A.
  auto inside = [&](const Eigen::Vector2d& c, const Eigen::Matrix2d& W) {
    for (const double sx : {-1.0, 1.0})
      for (const double sy : {-1.0, 1.0}) {
        const Eigen::Vector2d q = c + W * Eigen::Vector2d(sx * h, sy * h);
        if (!next.inside(q.x(), q.y())) return false;
      }
    return true;
  };
  const bool T_whole = T.allFinite();
  bool whole = true;
  int used = n;
  Eigen::Array<bool, Eigen::Dynamic, 1> valid;
  auto mark = [&](const Eigen::Vector2d& c) {  // whole, valid and used for c, A; false when too few are inside
    whole = T_whole && inside(c, A);
    if (whole) {
      used = n;
      return true;
    }
    if (params.min_inside_fraction >= 1) return false;
    valid.resize(n);
    used = 0;
    for (int j = -h, k = 0; j <= h; ++j)
      for (int i = -h; i <= h; ++i, ++k) {
        const Eigen::Vector2d q = c + A * Eigen::Vector2d(i, j);
        valid[k] = std::isfinite(T[k]) && next.inside(q.x(), q.y());
        used += valid[k];
      }
    return used >= params.min_inside_fraction * n;
  };
  // The used samples of a patch vector, in order (for the moments and the NCC off the border's patches).
  auto compact = [&](const Eigen::VectorXd& v) {
    Eigen::VectorXd out(used);
    for (int k = 0, o = 0; k < n; ++k)
      if (valid[k]) out[o++] = v[k];
    return out;
  };
  Eigen::VectorXd I(n);
  auto sample_next = [&] {
    const Eigen::Vector2d c = p + d;
    if (!mark(c)) return false;
    for (int j = -h, k = 0; j <= h; ++j)
      for (int i = -h; i <= h; ++i, ++k) {
        if (!whole && !valid[k]) {
          I[k] = 0;
          continue;
        }
        const Eigen::Vector2d q = c + A * Eigen::Vector2d(i, j);
        I[k] = internal::bilinear(next.intensity, q.x(), q.y());
      }
    return true;
  };
  if (!sample_next()) {
    res.outcome = RefineOutcome::outside;
    return res;
  }
  double alpha = 1, beta = 0;  // gain and offset start from the patches' moments at Base's estimate
  {
    auto moments = [&](const Eigen::VectorXd& Tu, const Eigen::VectorXd& Iu) {
      const double mt = Tu.mean(), mi = Iu.mean();
      const double st = std::sqrt((Tu.array() - mt).square().mean()), si = std::sqrt((Iu.array() - mi).square().mean());
      alpha = st > 1e-6 ? si / st : 1.0;
      beta = mi - alpha * mt;
    };
    if (whole) moments(T, I);
    else moments(compact(T), compact(I));
  }
  bool converged = false;
  for (int it = 0; it < params.max_iterations; ++it) {
    res.iterations = it + 1;
    const Eigen::Vector2d c = p + d;
    if (!mark(c)) {
      res.outcome = RefineOutcome::outside;
      res.d = d0;
      return res;
    }
    MatN H = MatN::Zero();
    VecN b = VecN::Zero();
    VecN J;
    for (int j = -h, k = 0; j <= h; ++j)
      for (int i = -h; i <= h; ++i, ++k) {
        if (!whole && !valid[k]) continue;
        const Eigen::Vector2d q = c + A * Eigen::Vector2d(i, j);
        const double r = internal::bilinear(next.intensity, q.x(), q.y()) - alpha * T[k] - beta;
        const double gx = internal::bilinear(next.grad_x, q.x(), q.y()), gy = internal::bilinear(next.grad_y, q.x(), q.y());
        J[0] = gx;
        J[1] = gy;
        if constexpr (NW == 0) {  // the warp held
        } else if constexpr (NW == 2) {  // A = [a -b; b a]: d/da (A x) = x, d/db (A x) = (-y, x)
          J[2] = gx * i + gy * j;
          J[3] = -gx * j + gy * i;
        } else {  // A = [a00 a01; a10 a11]
          J[2] = gx * i;
          J[3] = gx * j;
          J[4] = gy * i;
          J[5] = gy * j;
        }
        J[N - 2] = -T[k];
        J[N - 1] = -1.0;
        H.noalias() += J * J.transpose();
        b.noalias() += J * r;
      }
    const Eigen::LDLT<MatN> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-9 * H.trace())) break;
    const VecN delta = -ldlt.solve(b);
    if (!delta.allFinite()) break;
    Eigen::Matrix2d dA = Eigen::Matrix2d::Zero();
    if constexpr (NW == 2) dA << delta[2], -delta[3], delta[3], delta[2];
    else if constexpr (NW == 4) dA << delta[2], delta[3], delta[4], delta[5];
    d += delta.template head<2>();
    A += dA;
    alpha += delta[N - 2];
    beta += delta[N - 1];
    // Converged when the largest move of a patch sample in this step (the corners move most under a
    // linear warp) is below epsilon_px, or (noise_dn > 0) below the fraction of the displacement's
    // noise-limited std, from the (d, d) block of H^-1 (its two diagonal entries, solved only when
    // epsilon is not met).
    double step = 0;
    for (const double sx : {-1.0, 1.0})
      for (const double sy : {-1.0, 1.0})
        step = std::max(step, (delta.template head<2>() + dA * Eigen::Vector2d(sx * h, sy * h)).norm());
    auto noise_limited = [&] {
      const double hinv_xx = ldlt.solve(VecN::Unit(0))[0], hinv_yy = ldlt.solve(VecN::Unit(1))[1];
      return params.converge_noise_fraction * params.noise_dn * std::sqrt(std::max(hinv_xx + hinv_yy, 0.0));
    };
    if (step < params.epsilon_px || (params.noise_dn > 0 && step < noise_limited())) {
      converged = true;
      break;
    }
  }
  bool warp_ok = true;  // a held warp (NW = 0) was checked when it was estimated
  if constexpr (NW > 0) {
    const Eigen::Vector2d sv = Eigen::JacobiSVD<Eigen::Matrix2d>(A).singularValues();
    warp_ok = sv[0] <= max_warp_scale && sv[1] >= 1 / max_warp_scale && A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0) > 0;
  }
  if (!converged || !(alpha >= params.min_gain && alpha <= params.max_gain) || !warp_ok) {
    res.outcome = RefineOutcome::diverged;
    res.converged = converged;
    res.gain = alpha;  // (d stays d0)
    res.offset = beta;
    return res;
  }
  res.converged = true;
  if ((d - d0).norm() > params.max_correction_px) {
    res.outcome = RefineOutcome::moved_too_far;
    return res;
  }
  if (!sample_next()) {
    res.outcome = RefineOutcome::outside;
    return res;
  }
  auto score = [&](const Eigen::VectorXd& Tu, const Eigen::VectorXd& Iu) {
    const Eigen::ArrayXd tz = Tu.array() - Tu.mean(), iz = Iu.array() - Iu.mean();
    const double den = std::sqrt((tz.square().sum()) * (iz.square().sum()));
    res.ncc = den > 0 ? (tz * iz).sum() / den : 0.0;
    if (params.noise_dn > 0 && den > 0) {  // the NCC of the noise-free patches (RefineParams::noise_dn)
      const double s2 = params.noise_dn * params.noise_dn;
      const double f_t = std::max(1 - s2 / tz.square().mean(), 0.5), f_i = std::max(1 - s2 / iz.square().mean(), 0.5);
      res.ncc /= std::sqrt(f_t * f_i);
    }
    res.residual_ss = (Iu.array() - alpha * Tu.array() - beta).square().sum();
  };
  if (whole) score(T, I);
  else score(compact(T), compact(I));
  res.samples = used;
  res.gain = alpha;
  res.offset = beta;
  if (res.ncc < params.min_ncc) {
    res.outcome = RefineOutcome::low_correlation;
    return res;
  }
  res.d = d;
  res.outcome = RefineOutcome::refined;
  A_io = A;
  return res;
}
}  // namespace internal

/// Aligns the template T (from sample_template, any image) in `next` around p + d, starting at d0:
///   min_{d, α, β}  Σ_x [ next(p + d + x) − α T(x) − β ]²
/// with refine_point's gates (convergence, gain, max_correction_px from d0, min_ncc). On any outcome
/// but `refined`, result.d is d0.
/// (internal::align_warped with the warp held at the identity.)
inline RefineResult align_template(const Eigen::VectorXd& T, const RefineImage& next, const Eigen::Vector2d& p,
                                   const Eigen::Vector2d& d0, const RefineParams& params = {}) {
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  return internal::align_warped<0>(T, next, p, d0, A, params, 1.0, "align_template");
}

/// How a track's anchor patch may deform in later frames (AnchoredFlow): the template's sample x (px,
/// relative to the patch centre) is compared with next(p + d + A x), A a 2x2 linear warp.
///   translation: A = I (align_template);
///   similarity:  A = [a -b; b a], a rotation about the optical axis and a scale change (a camera that
///                rolls or moves along its axis: the patch turns and grows);
///   affine:      A any 2x2 (also the shear a slanted surface gets; Shi and Tomasi's monitoring model,
///                "Good features to track", CVPR 1994).
enum class PatchWarp : std::uint8_t { translation, similarity, affine };

/// align_template with the template warped by A (PatchWarp; A_io the starting warp, replaced by the
/// aligned one on `refined`):
///   min_{d, A, α, β}  Σ_x [ next(p + d + A x) − α T(x) − β ]²
/// by Gauss-Newton on (d, the warp's parameters, α, β), converged when no sample of the patch moves by
/// more than the tolerance in a step (epsilon_px, or the noise-limited one of RefineParams::noise_dn,
/// from the displacement's block of H^-1). Gates: align_template's, and the warp's singular values in
/// [1 / max_warp_scale, max_warp_scale] (`diverged` otherwise: the view has changed too much for the
/// patch). translation: align_template itself (A_io untouched).
inline RefineResult align_template_warped(const Eigen::VectorXd& T, const RefineImage& next, const Eigen::Vector2d& p,
                                          const Eigen::Vector2d& d0, Eigen::Matrix2d& A_io, PatchWarp warp,
                                          const RefineParams& params = {}, double max_warp_scale = 2.0) {
  // (a throw, not require(): this runs per point and frame, and require builds its message every call)
  if (!(max_warp_scale >= 1)) throw Error("align_template_warped: max_warp_scale must be >= 1");
  switch (warp) {
    case PatchWarp::similarity: return internal::align_warped<2>(T, next, p, d0, A_io, params, max_warp_scale);
    case PatchWarp::affine: return internal::align_warped<4>(T, next, p, d0, A_io, params, max_warp_scale);
    case PatchWarp::translation: break;
  }
  return align_template(T, next, p, d0, params);
}

/// Refines the displacement d0 of point p (pixels of `prev`) into `next` (see the header comment):
/// the template around p in `prev`, aligned in `next`. On any outcome but `refined`, result.d is d0.
inline RefineResult refine_point(const RefineImage& prev, const RefineImage& next, const Eigen::Vector2d& p,
                                 const Eigen::Vector2d& d0, const RefineParams& params = {}) {
  Eigen::VectorXd T;
  if (const RefineOutcome o = sample_template(prev, p, params, T); o != RefineOutcome::refined) {
    RefineResult res;
    res.d = d0;
    res.outcome = o;
    return res;
  }
  return align_template(T, next, p, d0, params);
}

/// A Flow policy: Base's flow, refined per point on the full-resolution images (header comment).
template <FlowPolicy Base>
class RefinedFlow {
 public:
  explicit RefinedFlow(Base base, const RefineParams& params = {})
      : base_(std::move(base)), params_(params), frame_params_(params) {
    require(params.half_window >= 1 && params.max_iterations >= 1 && params.max_correction_px > 0,
            "RefinedFlow: half_window and max_iterations must be >= 1 and max_correction_px > 0");
    require(params.window_noise_ref_dn >= 0 && params.max_half_window >= 1 && params.max_half_window <= 50,
            "RefinedFlow: window_noise_ref_dn must be >= 0 and max_half_window in [1, 50]");
    require(params.min_inside_fraction > 0 && params.min_inside_fraction <= 1,
            "RefinedFlow: min_inside_fraction must be in (0, 1], got " + std::to_string(params.min_inside_fraction));
    RefineImage::check_smooth_sigma("RefinedFlow", params.smooth_sigma_px);
    noise_gain_ = smoothed_noise_gain(params.smooth_sigma_px);
  }

  void reset(const cv::Mat& first) {
    base_.reset(first);
    prev_ = RefineImage(first, params_.smooth_sigma_px);
    if (params_.estimate_noise) prev_.noise_dn = estimate_noise_dn(first);
  }

  void track(const cv::Mat& next, std::span<const Eigen::Vector2f> queries, std::span<Eigen::Vector2f> flow,
             std::span<std::uint8_t> ok) {
    require(!prev_.intensity.empty(), "RefinedFlow: track() before reset()");
    base_.track(next, queries, flow, ok);
    RefineImage cur(next, params_.smooth_sigma_px);
    RefineParams params = params_;
    if (params_.estimate_noise) {
      cur.noise_dn = estimate_noise_dn(next);
      params.noise_dn = noise_gain_ * std::sqrt(0.5 * (prev_.noise_dn * prev_.noise_dn + cur.noise_dn * cur.noise_dn));
    }
    params.half_window = noise_half_window(params);
    frame_params_ = params;
    stats_ = {};
    outcomes_.assign(queries.size(), RefineOutcome::not_tracked);
    double moved = 0;
    for (std::size_t i = 0; i < queries.size(); ++i) {
      if (!ok[i]) {
        stats_.count(RefineOutcome::not_tracked);
        continue;
      }
      const RefineResult r =
          refine_point(prev_, cur, queries[i].cast<double>(), flow[i].cast<double>(), params);
      stats_.count(r.outcome);
      outcomes_[i] = r.outcome;
      if (params_.drop_untrusted && untrusted(r.outcome)) ok[i] = 0;
      if (r.outcome == RefineOutcome::refined) {
        moved += (r.d - flow[i].cast<double>()).norm();
        flow[i] = r.d.cast<float>();
      }
    }
    stats_.mean_correction_px = stats_.refined > 0 ? moved / stats_.refined : 0.0;
    prev_ = std::move(cur);
  }

  /// The factor by which RefineImage's Gaussian pre-smoothing (sigma px; 0: none) scales white noise's
  /// std: the 2-D kernel g g^T has sum of squares (sum_i g_i^2)^2, so the std scales by sum_i g_i^2.
  static double smoothed_noise_gain(double sigma_px) {
    if (!(sigma_px > 0)) return 1.0;
    const cv::Mat g = cv::getGaussianKernel(RefineImage::smoothing_kernel_size(sigma_px), sigma_px, CV_64F);
    return g.dot(g);
  }

  /// What happened to the last frame's points.
  const RefineStats& last_stats() const { return stats_; }
  /// Each query's outcome in the last track() call (index-aligned with its queries).
  std::span<const RefineOutcome> last_outcomes() const { return outcomes_; }
  const RefineParams& params() const { return params_; }
  /// The parameters the last track() call used (params() with noise_dn estimated, if asked, and the
  /// half_window noise_half_window gives for it).
  const RefineParams& frame_params() const { return frame_params_; }
  /// The last image given to reset() or track(), prepared for refinement.
  const RefineImage& image() const { return prev_; }
  Base& base() { return base_; }
  const Base& base() const { return base_; }

 private:
  Base base_;
  RefineParams params_, frame_params_;
  double noise_gain_ = 1.0;  ///< smoothed_noise_gain(params_.smooth_sigma_px), computed once
  RefineImage prev_;
  RefineStats stats_;
  std::vector<RefineOutcome> outcomes_;
};

}  // namespace roft::flow
