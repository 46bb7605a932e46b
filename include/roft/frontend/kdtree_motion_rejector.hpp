// roft/frontend/kdtree_motion_rejector.hpp — the paper's neighbourhood-consistency rejector.
//
// A 2-D KD-tree (nanoflann) over the features' previous positions. For feature i, N(i) are its
// nearest neighbours (up to `num_neighbours`, within `radius_px`, i excluded, only current
// inliers), with flows f_j = cur_j - prev_j (pixels). The neighbours predict i's flow:
//
//   * |N(i)| >= affine_min_neighbours: a local affine motion f(p) = b + A (p - p_i), fitted by
//     least trimmed squares: of all subsets without floor(trim_fraction |N(i)|) neighbours, the
//     least-squares fit with the smallest sum of squared residuals (exhaustive; with the defaults,
//     28 subsets of 6 of 8 neighbours), so up to that many outliers among the neighbours cannot
//     drag the fit; the prediction is m_i = b. A camera rotation or a slanted plane makes the
//     flow vary linearly across a neighbourhood, which this follows.
//   * otherwise the component-wise median of the f_j (a constant local motion).
//
//   s_i = median over the (kept) neighbours of |f_j - model(p_j)|      (the fit's own spread)
//   i is an outlier  <=>  |f_i - m_i| > threshold_px + spread_factor * s_i.
//
// The spread term lets the bound grow where the neighbourhood itself disagrees (depth edges,
// non-rigid motion) while a consistent neighbourhood judges to `threshold_px`.
// A feature with fewer than `min_neighbours` neighbours cannot be judged and is kept.
// All judgements use the flows as they were on entry (one pass; order-independent).
#pragma once

#include <nanoflann.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <vector>

#include "roft/frontend/rejector.hpp"

namespace roft::frontend {

struct KdTreeMotionParams {
  int num_neighbours = 8;       ///< n nearest neighbours consulted
  float radius_px = 100.0f;     ///< neighbours farther than this (previous image, pixels) are ignored
  int min_neighbours = 3;       ///< fewer: the feature is kept unjudged
  int affine_min_neighbours = 6;  ///< from this many, a local affine model instead of the median
  float trim_fraction = 0.25f;  ///< share of the neighbours dropped before the affine refit
  float threshold_px = 2.0f;    ///< allowed deviation from the neighbours' median flow, pixels
  float spread_factor = 3.0f;   ///< plus this many times the neighbours' median deviation
};

class KdTreeMotionRejector {
 public:
  KdTreeMotionRejector() : KdTreeMotionRejector(KdTreeMotionParams{}) {}
  explicit KdTreeMotionRejector(const KdTreeMotionParams& p) : p_(p) {
    require(p_.num_neighbours <= 16, "KdTreeMotionRejector: num_neighbours must be <= 16 (exhaustive trimmed fit)");
    require(p_.num_neighbours >= 1 && p_.min_neighbours >= 1 && p_.min_neighbours <= p_.num_neighbours,
            "KdTreeMotionRejector: need 1 <= min_neighbours <= num_neighbours");
    require(p_.affine_min_neighbours >= 3 && p_.trim_fraction >= 0 && p_.trim_fraction < 0.5f,
            "KdTreeMotionRejector: affine_min_neighbours >= 3 and trim_fraction in [0, 0.5)");
    require(p_.radius_px > 0 && p_.threshold_px >= 0 && p_.spread_factor >= 0,
            "KdTreeMotionRejector: radius_px > 0, threshold_px >= 0, spread_factor >= 0");
  }

  void reject(const MotionPairs& m, std::span<std::uint8_t> inlier) {
    m.check(inlier.size());
    pts_.xy.clear();
    index_.clear();
    for (std::size_t i = 0; i < m.size(); ++i)
      if (inlier[i]) {
        pts_.xy.push_back(m.prev_px[i]);
        index_.push_back(i);
      }
    const std::size_t n = index_.size();
    if (n < 2) return;
    Tree tree(2, pts_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    const std::size_t k = std::min<std::size_t>(n, static_cast<std::size_t>(p_.num_neighbours) + 1);
    std::vector<std::uint32_t> nn(k);
    std::vector<float> d2(k);
    verdict_.assign(n, 1);
    const float r2 = p_.radius_px * p_.radius_px;
    for (std::size_t a = 0; a < n; ++a) {
      const Eigen::Vector2f q = pts_.xy[a];
      const std::size_t found = tree.knnSearch(q.data(), k, nn.data(), d2.data());
      nb_p_.clear();
      nb_f_.clear();
      for (std::size_t t = 0; t < found; ++t) {
        if (nn[t] == a || d2[t] > r2) continue;
        nb_p_.push_back((pts_.xy[nn[t]] - q) / p_.radius_px);  // offsets in units of the radius: a well-scaled fit
        nb_f_.push_back(flow(m, index_[nn[t]]));
      }
      if (static_cast<int>(nb_p_.size()) < p_.min_neighbours) continue;
      float spread = 0;
      const Eigen::Vector2f pred = predict(spread);
      if ((flow(m, index_[a]) - pred).norm() > p_.threshold_px + p_.spread_factor * spread) verdict_[a] = 0;
    }
    for (std::size_t a = 0; a < n; ++a)
      if (!verdict_[a]) inlier[index_[a]] = 0;
  }

  const KdTreeMotionParams& params() const { return p_; }

 private:
  struct Points {
    std::vector<Eigen::Vector2f> xy;
    std::size_t kdtree_get_point_count() const { return xy.size(); }
    float kdtree_get_pt(std::size_t i, std::size_t d) const { return xy[i][static_cast<int>(d)]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Points>, Points, 2, std::uint32_t>;

  static Eigen::Vector2f flow(const MotionPairs& m, std::size_t i) { return m.cur_px[i] - m.prev_px[i]; }

  /// The neighbours' prediction of the flow at the query (nb_p_ relative to it) and their spread.
  Eigen::Vector2f predict(float& spread) {
    const std::size_t k = nb_p_.size();
    if (static_cast<int>(k) < p_.affine_min_neighbours) return predict_median(spread);
    return predict_affine(spread);
  }

  Eigen::Vector2f predict_median(float& spread) {
    const std::size_t k = nb_f_.size();
    fx_.resize(k);
    fy_.resize(k);
    for (std::size_t t = 0; t < k; ++t) fx_[t] = nb_f_[t].x(), fy_[t] = nb_f_[t].y();
    const Eigen::Vector2f med(median(fx_), median(fy_));
    res_.resize(k);
    for (std::size_t t = 0; t < k; ++t) res_[t] = (nb_f_[t] - med).norm();
    spread = median(res_);
    return med;
  }

  Eigen::Vector2f predict_affine(float& spread) {
    const std::size_t k = nb_p_.size();
    // Least trimmed squares, exhaustively over the subsets that leave out `drop` neighbours.
    const std::size_t drop = static_cast<std::size_t>(std::floor(p_.trim_fraction * static_cast<float>(k)));
    Eigen::Matrix3d AtA_all = Eigen::Matrix3d::Zero();
    Eigen::Matrix<double, 3, 2> AtF_all = Eigen::Matrix<double, 3, 2>::Zero();
    rows_.resize(k);
    for (std::size_t t = 0; t < k; ++t) {
      rows_[t] = Eigen::Vector3d(1.0, nb_p_[t].x(), nb_p_[t].y());
      AtA_all += rows_[t] * rows_[t].transpose();
      AtF_all += rows_[t] * nb_f_[t].cast<double>().transpose();
    }
    Eigen::Matrix<float, 2, 3> best = Eigen::Matrix<float, 2, 3>::Zero();
    double best_cost = std::numeric_limits<double>::infinity();
    std::uint32_t best_mask = 0;
    for (std::uint32_t out = 0; out < (1u << k); ++out) {
      if (static_cast<std::size_t>(std::popcount(out)) != drop) continue;
      Eigen::Matrix3d AtA = AtA_all;
      Eigen::Matrix<double, 3, 2> AtF = AtF_all;
      for (std::size_t t = 0; t < k; ++t)
        if (out >> t & 1u) {
          AtA -= rows_[t] * rows_[t].transpose();
          AtF -= rows_[t] * nb_f_[t].cast<double>().transpose();
        }
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(AtA);
      if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-6) continue;  // (nearly) collinear subset
      const Eigen::Matrix<float, 2, 3> M = ldlt.solve(AtF).transpose().cast<float>();
      double cost = 0;
      for (std::size_t t = 0; t < k; ++t)
        if (!(out >> t & 1u)) cost += static_cast<double>(residual(M, t)) * residual(M, t);
      if (cost < best_cost) best_cost = cost, best = M, best_mask = out;
    }
    if (!std::isfinite(best_cost)) return predict_median(spread);  // all subsets collinear
    res_.clear();
    for (std::size_t t = 0; t < k; ++t)
      if (!(best_mask >> t & 1u)) res_.push_back(residual(best, t));
    spread = median(res_);
    return best.col(0);
  }

  float residual(const Eigen::Matrix<float, 2, 3>& M, std::size_t t) const {
    return (nb_f_[t] - M.col(0) - M.rightCols<2>() * nb_p_[t]).norm();
  }

  /// Median (the mean of the two middle values for even counts); reorders v.
  static float median(std::vector<float>& v) {
    if (v.empty()) return 0.0f;
    const std::size_t h = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
    const float hi = v[h];
    if (v.size() % 2) return hi;
    const float lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h));
    return 0.5f * (lo + hi);
  }

  KdTreeMotionParams p_;
  Points pts_;
  std::vector<std::size_t> index_;
  std::vector<std::uint8_t> verdict_;
  std::vector<Eigen::Vector3d> rows_;
  std::vector<Eigen::Vector2f> nb_p_, nb_f_;
  std::vector<float> fx_, fy_, res_;
};

static_assert(RejectorPolicy<KdTreeMotionRejector>);

}  // namespace roft::frontend
