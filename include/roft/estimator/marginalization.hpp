// roft/estimator/marginalization.hpp — the Schur-complement prior of the sliding window (VINS-Mono's
// MarginalizationInfo and MarginalizationFactor).
//
// The residual blocks that touch the states leaving the window (a frame's pose, speed and biases, the
// features anchored in it, the previous prior) are collected with the parameter blocks they use and which
// of those are dropped. At the linearization point x0 (the parameter values when marginalize() runs) each
// block is evaluated and its Jacobian taken in tangent coordinates:
//   Euclidean block (size k): J_tangent = J (k columns)
//   Pose block [p (3), q (4, xyzw)], tangent (δp, δθ): p <- p + δp, q <- q ⊗ Exp(δθ):
//     J_tangent = J_ambient · PlusJacobian(q),  PlusJacobian(q) = blockdiag(I_3, ½ L(q) [I_3; 0])
//   (factors whose ambient Jacobian satisfies J_ambient · PlusJacobian = J_tangent, as this estimator's
//   do, and Ceres autodiff ones, are used as they are).
// A robust loss ρ is folded in as Ceres does (Triggs' correction, ceres/internal/corrector.cc): with
// s = |r|², r <- r √ρ'/(1-α), J <- √ρ' (I - α r rᵀ/s) J, α = 1 - √(1 + 2 s ρ''/ρ') (α = 0 if s = 0 or
// ρ'' <= 0), so that ½ρ's Gauss-Newton model is ½|r + J δ|².
//
// Summing over blocks, the quadratic model of the cost is ½ δᵀ H δ + bᵀ δ + c with H = Σ Jᵀ J, b = Σ Jᵀ r,
// over the tangent coordinates ordered (dropped d: m of them, kept k: n). Minimizing over δ_d:
//   H* = H_kk - H_kd H_dd⁺ H_dk,   b* = b_k - H_kd H_dd⁺ b_d,
// H_dd⁺ the pseudo-inverse from the eigen-decomposition of H_dd with eigenvalues <= eps (1e-8, VINS-Mono)
// treated as zero. The prior is written as a residual: with H* = V diag(σ) Vᵀ and σ_i <= eps set to 0,
//   J_p = diag(√σ) Vᵀ,   r_p = diag(1/√σ) Vᵀ b*   (0 where σ_i = 0)
// so that |r_p + J_p dx|² = dxᵀ H* dx + 2 b*ᵀ dx + const on the range of H* (J_pᵀ J_p = H* exactly
// after the clamp; J_pᵀ r_p = b* projected on that range). H* is positive semi-definite by construction
// (a Schur complement of a sum of JᵀJ), the clamp removes the rounding-level negative eigenvalues.
//
// MarginalizationFactor evaluates r = r_p + J_p dx at the current values, dx = x ⊟ x0 per kept block:
//   Euclidean: x - x0;   Pose: (p - p0, Log(q0⁻¹ ⊗ q))   (Log with the sign of q0⁻¹ ⊗ q chosen w >= 0:
//   the manifold's Minus, the inverse of q0 ⊗ Exp(·); VINS-Mono uses 2 vec(q0⁻¹ ⊗ q), equal to first order)
// with the exact Jacobian: for a pose block the ambient columns are J_p · [I_3, 0; 0, (∂Log/∂r) L(q0⁻¹)],
// r = q0⁻¹ ⊗ q, whose product with PlusJacobian(q) is J_p · blockdiag(I_3, J_r⁻¹(dθ)) (J_r the right
// Jacobian of SO(3)): exact away from x0 too, while VINS-Mono keeps J_p (first-estimate Jacobians).
// The linearization point stays fixed (VINS-Mono's choice); the prior is exact for linear-Gaussian
// problems and first-order exact at x0 otherwise.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/so3.hpp"
#include "roft/estimator/pose_manifold.hpp"

namespace roft::estimator {

/// How the marginalization treats a parameter block: Euclidean (tangent = ambient), or a 7-dim pose
/// [p, q_xyzw] with the 6-dim tangent (δp, δθ). By default 7-dim blocks are poses, all others Euclidean.
enum class BlockKind { Euclidean, Pose };



/// Collects the residual blocks to marginalize and forms the prior (see the top of the file).
class MarginalizationInfo {
 public:
  /// A residual block: `cost` evaluated at `blocks` (pointers to the parameter values, which must stay
  /// valid until marginalize()), `loss` may be null; `drop`: indices into `blocks` of the parameter blocks
  /// to marginalize out (a block dropped by one residual block is dropped for all). The cost and loss are
  /// shared (pass std::make_unique / std::make_shared results; a Ceres-owned function needs a non-owning
  /// shared_ptr).
  void add_residual_block(std::shared_ptr<const ceres::CostFunction> cost,
                          std::shared_ptr<const ceres::LossFunction> loss, std::vector<double*> blocks,
                          std::vector<int> drop = {}) {
    require(cost != nullptr, "MarginalizationInfo::add_residual_block: null cost function");
    const std::vector<int32_t>& sizes = cost->parameter_block_sizes();
    require(sizes.size() == blocks.size(), "MarginalizationInfo::add_residual_block: the cost function has " +
                                               std::to_string(sizes.size()) + " parameter blocks, " +
                                               std::to_string(blocks.size()) + " given");
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      require(blocks[i] != nullptr, "MarginalizationInfo::add_residual_block: null parameter block " + std::to_string(i));
      auto [it, inserted] = index_.try_emplace(blocks[i], static_cast<int>(params_.size()));
      if (inserted) {
        Param p;
        p.data = blocks[i];
        p.size = sizes[i];
        p.kind = sizes[i] == 7 ? BlockKind::Pose : BlockKind::Euclidean;
        params_.push_back(std::move(p));
      } else {
        require(params_[static_cast<std::size_t>(it->second)].size == sizes[i],
                "MarginalizationInfo::add_residual_block: parameter block " + std::to_string(i) + " has size " +
                    std::to_string(sizes[i]) + " here but " +
                    std::to_string(params_[static_cast<std::size_t>(it->second)].size) + " in an earlier block");
      }
    }
    for (int d : drop) {
      require(d >= 0 && d < static_cast<int>(blocks.size()),
              "MarginalizationInfo::add_residual_block: drop index " + std::to_string(d) + " outside 0.." +
                  std::to_string(blocks.size() - 1));
      params_[static_cast<std::size_t>(index_.at(blocks[static_cast<std::size_t>(d)]))].drop = true;
    }
    residuals_.push_back({std::move(cost), std::move(loss), std::move(blocks)});
    done_ = false;
  }

  /// Overrides the kind of a parameter block already added (e.g. a 7-dim Euclidean block).
  void set_block_kind(const double* block, BlockKind kind) {
    const auto it = index_.find(block);
    require(it != index_.end(), "MarginalizationInfo::set_block_kind: unknown parameter block");
    Param& p = params_[static_cast<std::size_t>(it->second)];
    require(kind != BlockKind::Pose || p.size == 7, "MarginalizationInfo::set_block_kind: a pose block has size 7, not " +
                                                        std::to_string(p.size));
    p.kind = kind;
  }

  /// Evaluates every residual block at the current parameter values (the linearization point) and forms
  /// the prior. Throws roft::Error if a cost function fails to evaluate.
  void marginalize(double eps = 1e-8) {
    eps_ = eps;
    // Tangent layout: dropped blocks first (m), then kept (n), each in order of first appearance.
    int pos = 0;
    for (int pass = 0; pass < 2; ++pass) {
      for (Param& p : params_) {
        if (p.drop != (pass == 0)) continue;
        p.offset = pos;
        pos += tangent_size(p);
      }
      if (pass == 0) m_ = pos;
    }
    n_ = pos - m_;
    for (Param& p : params_) p.x0 = Eigen::Map<const Eigen::VectorXd>(p.data, p.size);

    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(pos, pos);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(pos);
    cost_ = 0;
    for (std::size_t k = 0; k < residuals_.size(); ++k) {
      const Residual& res = residuals_[k];
      const int nr = res.cost->num_residuals();
      const std::size_t nb = res.blocks.size();
      Eigen::VectorXd r(nr);
      std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(nb);
      std::vector<double*> jac_ptr(nb);
      std::vector<const Param*> ps(nb);
      for (std::size_t i = 0; i < nb; ++i) {
        ps[i] = &params_[static_cast<std::size_t>(index_.at(res.blocks[i]))];
        J[i].resize(nr, ps[i]->size);
        jac_ptr[i] = J[i].data();
      }
      require(res.cost->Evaluate(res.blocks.data(), r.data(), jac_ptr.data()) && r.allFinite(),
              "MarginalizationInfo::marginalize: residual block " + std::to_string(k) + " failed to evaluate");
      std::vector<Eigen::MatrixXd> Jt(nb);
      for (std::size_t i = 0; i < nb; ++i) {
        Jt[i] = ps[i]->kind == BlockKind::Pose
                    ? Eigen::MatrixXd(J[i] * PoseManifold::plus_jacobian(ps[i]->x0.data()))
                    : Eigen::MatrixXd(J[i]);
      }
      const double sq = r.squaredNorm();
      if (res.loss) {
        double rho[3];
        res.loss->Evaluate(sq, rho);
        cost_ += 0.5 * rho[0];
        const double sqrt_rho1 = std::sqrt(rho[1]);
        double scaling = sqrt_rho1, alpha_sq = 0;
        if (sq > 0 && rho[2] > 0) {
          const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * sq * rho[2] / rho[1]);
          scaling = sqrt_rho1 / (1.0 - alpha);
          alpha_sq = alpha / sq;
        }
        for (std::size_t i = 0; i < nb; ++i) Jt[i] = sqrt_rho1 * (Jt[i] - alpha_sq * r * (r.transpose() * Jt[i]));
        r *= scaling;
      } else {
        cost_ += 0.5 * sq;
      }
      for (std::size_t i = 0; i < nb; ++i) {
        const int oi = ps[i]->offset, si = tangent_size(*ps[i]);
        for (std::size_t j = 0; j < nb; ++j) {
          const int oj = ps[j]->offset, sj = tangent_size(*ps[j]);
          H.block(oi, oj, si, sj) += Jt[i].transpose() * Jt[j];
        }
        b.segment(oi, si) += Jt[i].transpose() * r;
      }
    }
    H_full_ = H;
    b_full_ = b;

    const auto m = static_cast<Eigen::Index>(m_), n = static_cast<Eigen::Index>(n_);
    Eigen::MatrixXd Hdd_inv = Eigen::MatrixXd::Zero(m, m);
    if (m > 0) {
      const Eigen::MatrixXd Hdd = 0.5 * (H.topLeftCorner(m, m) + H.topLeftCorner(m, m).transpose());
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hdd);
      const Eigen::VectorXd inv = (es.eigenvalues().array() > eps).select(es.eigenvalues().array().inverse(), 0.0);
      Hdd_inv = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
    }
    const Eigen::MatrixXd Hkd_Hdd_inv = H.bottomLeftCorner(n, m) * Hdd_inv;
    information_ = H.bottomRightCorner(n, n) - Hkd_Hdd_inv * H.topRightCorner(m, n);
    information_ = 0.5 * (information_ + information_.transpose()).eval();
    gradient_ = b.tail(n) - Hkd_Hdd_inv * b.head(m);

    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(information_);
    eigenvalues_ = es.eigenvalues();
    const Eigen::ArrayXd sigma = (eigenvalues_.array() > eps).select(eigenvalues_.array(), 0.0);
    const Eigen::ArrayXd sigma_inv_sqrt = (eigenvalues_.array() > eps).select(eigenvalues_.array().rsqrt(), 0.0);
    rank_ = static_cast<int>((eigenvalues_.array() > eps).count());
    linearized_jacobian_ = sigma.sqrt().matrix().asDiagonal() * es.eigenvectors().transpose();
    linearized_residual_ = sigma_inv_sqrt.matrix().asDiagonal() * (es.eigenvectors().transpose() * gradient_);

    kept_.clear();
    for (const Param& p : params_)
      if (!p.drop) kept_.push_back(&p - params_.data());
    done_ = true;
  }

  bool marginalized() const { return done_; }
  /// Tangent dimensions of the dropped (m) and kept (n) states.
  int dropped_dim() const { return m_; }
  int kept_dim() const { return n_; }
  /// Number of kept parameter blocks.
  int kept_block_count() const { return static_cast<int>(kept_.size()); }
  /// The kept parameter blocks (addresses given to add_residual_block), in the prior's order.
  std::vector<double*> kept_blocks() const {
    std::vector<double*> out;
    for (std::ptrdiff_t i : kept_) out.push_back(params_[static_cast<std::size_t>(i)].data);
    return out;
  }
  /// The kept blocks mapped through `shift` (old address → new address after the window slid; addresses
  /// not in the map stay), VINS-Mono's getParameterBlocks(addr_shift).
  std::vector<double*> kept_blocks(const std::unordered_map<const double*, double*>& shift) const {
    std::vector<double*> out = kept_blocks();
    for (double*& p : out) {
      const auto it = shift.find(p);
      if (it != shift.end()) p = it->second;
    }
    return out;
  }
  /// Ambient sizes, kinds, tangent offsets (0-based within the kept n) and linearization values of the
  /// kept blocks.
  std::vector<int> kept_block_sizes() const { return collect<int>([](const Param& p) { return p.size; }); }
  std::vector<BlockKind> kept_block_kinds() const {
    return collect<BlockKind>([](const Param& p) { return p.kind; });
  }
  std::vector<int> kept_block_offsets() const {
    return collect<int>([this](const Param& p) { return p.offset - m_; });
  }
  std::vector<Eigen::VectorXd> linearization_point() const {
    return collect<Eigen::VectorXd>([](const Param& p) { return p.x0; });
  }
  /// The tangent offset of a block (dropped: 0..m-1, kept: m..m+n-1) in full_information().
  int offset_of(const double* block) const {
    const auto it = index_.find(block);
    require(it != index_.end(), "MarginalizationInfo::offset_of: unknown parameter block");
    return params_[static_cast<std::size_t>(it->second)].offset;
  }

  /// H* and b* (n x n, n): the prior's information and gradient at the linearization point.
  const Eigen::MatrixXd& information() const { return information_; }
  const Eigen::VectorXd& gradient() const { return gradient_; }
  /// Eigenvalues of H* before the clamp (ascending), and how many exceed eps.
  const Eigen::VectorXd& information_eigenvalues() const { return eigenvalues_; }
  int rank() const { return rank_; }
  double eps() const { return eps_; }
  /// J_p, r_p of the prior residual r_p + J_p dx.
  const Eigen::MatrixXd& linearized_jacobian() const { return linearized_jacobian_; }
  const Eigen::VectorXd& linearized_residual() const { return linearized_residual_; }
  /// The full system H, b before the Schur complement ((m + n) x (m + n), dropped first), and the cost
  /// ½ Σ ρ(|r|²) of the collected blocks at the linearization point.
  const Eigen::MatrixXd& full_information() const { return H_full_; }
  const Eigen::VectorXd& full_gradient() const { return b_full_; }
  double cost() const { return cost_; }

 private:
  struct Param {
    double* data = nullptr;
    int size = 0;
    BlockKind kind = BlockKind::Euclidean;
    bool drop = false;
    int offset = 0;
    Eigen::VectorXd x0;
  };
  struct Residual {
    std::shared_ptr<const ceres::CostFunction> cost;
    std::shared_ptr<const ceres::LossFunction> loss;
    std::vector<double*> blocks;
  };

  static int tangent_size(const Param& p) { return p.kind == BlockKind::Pose ? 6 : p.size; }
  static Eigen::Quaterniond quaternion_of(const Eigen::VectorXd& x) {
    return Eigen::Quaterniond(x[6], x[3], x[4], x[5]);
  }
  template <class T, class F>
  std::vector<T> collect(F f) const {
    std::vector<T> out;
    for (std::ptrdiff_t i : kept_) out.push_back(f(params_[static_cast<std::size_t>(i)]));
    return out;
  }

  std::vector<Param> params_;
  std::unordered_map<const double*, int> index_;
  std::vector<Residual> residuals_;
  std::vector<std::ptrdiff_t> kept_;
  int m_ = 0, n_ = 0, rank_ = 0;
  double eps_ = 1e-8, cost_ = 0;
  bool done_ = false;
  Eigen::MatrixXd H_full_, information_, linearized_jacobian_;
  Eigen::VectorXd b_full_, gradient_, eigenvalues_, linearized_residual_;
};

/// The prior r_p + J_p (x ⊟ x0) over the kept blocks of a MarginalizationInfo (copied: the info may go).
/// Its parameter blocks are the kept blocks, in MarginalizationInfo::kept_blocks() order.
class MarginalizationFactor : public ceres::CostFunction {
 public:
  explicit MarginalizationFactor(const MarginalizationInfo& info)
      : sizes_(info.kept_block_sizes()), kinds_(info.kept_block_kinds()), offsets_(info.kept_block_offsets()),
        x0_(info.linearization_point()), J_(info.linearized_jacobian()), r0_(info.linearized_residual()) {
    require(info.marginalized(), "MarginalizationFactor: marginalize() has not run");
    require(info.kept_dim() > 0, "MarginalizationFactor: nothing is kept");
    for (int s : sizes_) mutable_parameter_block_sizes()->push_back(s);
    set_num_residuals(info.kept_dim());
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Index n = r0_.size();
    Eigen::VectorXd dx(n);
    std::vector<Eigen::Matrix<double, 3, 4>> dlog(sizes_.size());
    std::vector<Eigen::Quaterniond> q0_inv(sizes_.size());
    for (std::size_t i = 0; i < sizes_.size(); ++i) {
      const Eigen::Map<const Eigen::VectorXd> x(parameters[i], sizes_[i]);
      if (kinds_[i] == BlockKind::Euclidean) {
        dx.segment(offsets_[i], sizes_[i]) = x - x0_[i];
      } else {
        dx.segment<3>(offsets_[i]) = x.head<3>() - x0_[i].head<3>();
        q0_inv[i] = Eigen::Quaterniond(x0_[i][6], x0_[i][3], x0_[i][4], x0_[i][5]).conjugate();
        const Eigen::Quaterniond q(x[6], x[3], x[4], x[5]);
        dx.segment<3>(offsets_[i] + 3) = so3::log_with_jacobian((q0_inv[i] * q).coeffs(), &dlog[i]);
      }
    }
    Eigen::Map<Eigen::VectorXd>(residuals, n) = r0_ + J_ * dx;
    if (!jacobians) return true;
    for (std::size_t i = 0; i < sizes_.size(); ++i) {
      if (!jacobians[i]) continue;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Ji(jacobians[i], n, sizes_[i]);
      if (kinds_[i] == BlockKind::Euclidean) {
        Ji = J_.middleCols(offsets_[i], sizes_[i]);
      } else {
        Ji.leftCols<3>() = J_.middleCols<3>(offsets_[i]);
        Ji.rightCols<4>() =
            J_.middleCols<3>(offsets_[i] + 3) * dlog[i] * so3::left_matrix(q0_inv[i]);
      }
    }
    return true;
  }

 private:
  std::vector<int> sizes_;
  std::vector<BlockKind> kinds_;
  std::vector<int> offsets_;
  std::vector<Eigen::VectorXd> x0_;
  Eigen::MatrixXd J_;
  Eigen::VectorXd r0_;
};

}  // namespace roft::estimator
