// MarginalizationInfo / MarginalizationFactor: on a linear-Gaussian chain the prior equals the analytic
// marginal H_kk - H_kd H_dd⁻¹ H_dk (and b likewise), its information is positive semi-definite, marginalizing
// in two steps equals one step, and the reduced problem (prior + remaining factors) has the full batch
// solution's kept states. On nonlinear problems (a pose chain on the manifold; a bundle adjustment with
// ProjectionFactor, inverse depths and a Cauchy loss, marginalized as VINS-Mono's "marginalize oldest") the
// prior equals the Schur complement of Ceres' own Jacobian at the linearization point, one Gauss-Newton step
// of the reduced problem equals the full one's, and the reduced optimum is the full batch optimum. The
// factor's Jacobian against central differences through the manifold, away from the linearization point.
#include <doctest/doctest.h>

#include <ceres/autodiff_cost_function.h>
#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "../numerical_jacobian.hpp"
#include "roft/estimator/marginalization.hpp"
#include "roft/estimator/pose_manifold.hpp"
#include "roft/estimator/projection_factor.hpp"

using namespace roft;
using estimator::MarginalizationFactor;
using estimator::MarginalizationInfo;

namespace {

using Vec7 = Eigen::Matrix<double, 7, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// The estimator's pose manifold, written here independently of the library: p <- p + δp,
// q <- q ⊗ Exp(δθ); Minus is its inverse (p - p0, Log(q0⁻¹ q)).
class TestPoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    Eigen::Map<const Vec7> a(x);
    Eigen::Map<const Vec6> d(delta);
    Eigen::Map<Vec7> out(x_plus_delta);
    const double th = d.tail<3>().norm();
    Eigen::Quaterniond dq = Eigen::Quaterniond::Identity();
    if (th > 0) dq = Eigen::Quaterniond(Eigen::AngleAxisd(th, d.tail<3>() / th));
    out.head<3>() = a.head<3>() + d.head<3>();
    out.tail<4>() = (Eigen::Quaterniond(a[6], a[3], a[4], a[5]) * dq).normalized().coeffs();
    return true;
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
    const Eigen::Vector3d v(x[3], x[4], x[5]);
    const double w = x[6];
    Eigen::Matrix3d V;
    V << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    J.setZero();
    J.topLeftCorner<3, 3>().setIdentity();
    J.block<3, 3>(3, 3) = 0.5 * (w * Eigen::Matrix3d::Identity() + V);
    J.block<1, 3>(6, 3) = -0.5 * v.transpose();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const Eigen::Quaterniond qx(x[6], x[3], x[4], x[5]), qy(y[6], y[3], y[4], y[5]);
    Eigen::AngleAxisd aa(qx.conjugate() * qy);
    Eigen::Map<Vec6> d(y_minus_x);
    for (int i = 0; i < 3; ++i) d[i] = y[i] - x[i];
    double angle = aa.angle();
    if (angle > M_PI) angle -= 2 * M_PI;
    d.tail<3>() = angle * aa.axis();
    return true;
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
    const Eigen::Vector3d v(x[3], x[4], x[5]);
    const double w = x[6];
    Eigen::Matrix3d V;
    V << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    J.setZero();
    J.topLeftCorner<3, 3>().setIdentity();
    J.block<3, 3>(3, 3) = 2.0 * (w * Eigen::Matrix3d::Identity() - V);
    J.block<3, 1>(3, 6) = -2.0 * v;
    return true;
  }
};

TestPoseManifold& pose_manifold() {
  static TestPoseManifold m;
  return m;
}

Vec7 plus(const Vec7& x, const Vec6& d) {
  Vec7 y;
  pose_manifold().Plus(x.data(), d.data(), y.data());
  return y;
}

Eigen::Quaterniond random_rotation(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Vector3d w(u(rng), u(rng), u(rng));
  return Eigen::Quaterniond(Eigen::AngleAxisd(max_angle * u(rng), w.normalized()));
}

Vec7 make_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Vec7 x;
  x << p, q.normalized().coeffs();
  return x;
}

Vec6 random_tangent(std::mt19937& rng, double sp, double sq) {
  std::normal_distribution<double> n(0, 1);
  Vec6 d;
  d << sp * n(rng), sp * n(rng), sp * n(rng), sq * n(rng), sq * n(rng), sq * n(rng);
  return d;
}

// r = Σ_k A_k x_k - c over Euclidean blocks: a linear-Gaussian factor.
class LinearFactor final : public ceres::CostFunction {
 public:
  LinearFactor(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd c) : A_(std::move(A)), c_(std::move(c)) {
    set_num_residuals(static_cast<int>(c_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, c_.size());
    r = -c_;
    for (std::size_t k = 0; k < A_.size(); ++k) {
      r += A_[k] * Eigen::Map<const Eigen::VectorXd>(x[k], A_[k].cols());
      if (jacobians && jacobians[k])
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[k], A_[k].rows(),
                                                                                          A_[k].cols()) = A_[k];
    }
    return true;
  }
  const std::vector<Eigen::MatrixXd>& A() const { return A_; }
  const Eigen::VectorXd& c() const { return c_; }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd c_;
};

// Relative pose measurement between poses a and b: (R_aᵀ (p_b - p_a) - dp, 2 vec(dq⁻¹ q_a⁻¹ q_b)), weighted.
struct RelativePose {
  Eigen::Vector3d dp;
  Eigen::Quaterniond dq;
  double wp = 10, wq = 20;
  template <class T>
  bool operator()(const T* a, const T* b, T* r) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V3> pa(a), pb(b);
    const Eigen::Map<const Eigen::Quaternion<T>> qa(a + 3), qb(b + 3);
    const V3 ep = qa.conjugate() * (pb - pa) - dp.cast<T>();
    const Eigen::Quaternion<T> e = dq.cast<T>().conjugate() * qa.conjugate() * qb;
    for (int i = 0; i < 3; ++i) {
      r[i] = T(wp) * ep[i];
      r[3 + i] = T(wq) * T(2) * e.vec()[i];
    }
    return true;
  }
};

struct PosePrior {
  Vec7 x0;
  double wp = 10, wq = 20;
  template <class T>
  bool operator()(const T* a, T* r) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V3> p(a);
    const Eigen::Map<const Eigen::Quaternion<T>> q(a + 3);
    const Eigen::Quaternion<T> q0{T(x0[6]), T(x0[3]), T(x0[4]), T(x0[5])};
    const Eigen::Quaternion<T> e = q0.conjugate() * q;
    for (int i = 0; i < 3; ++i) {
      r[i] = T(wp) * (p[i] - T(x0[i]));
      r[3 + i] = T(wq) * T(2) * e.vec()[i];
    }
    return true;
  }
};

struct PositionPrior {
  Eigen::Vector3d p0;
  double w = 10;
  template <class T>
  bool operator()(const T* a, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = T(w) * (a[i] - T(p0[i]));
    return true;
  }
};

// A factor of a test problem: how to make its cost (and loss), its blocks, which of them to drop.
struct Factor {
  std::function<ceres::CostFunction*()> make;
  std::function<ceres::LossFunction*()> loss;  // empty: none
  std::vector<double*> blocks;
  std::vector<int> drop;  // empty: not marginalized
};

ceres::Problem::Options problem_options() {
  ceres::Problem::Options o;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

void add_factor(ceres::Problem& problem, const Factor& f) {
  problem.AddResidualBlock(f.make(), f.loss ? f.loss() : nullptr, f.blocks);
  for (double* b : f.blocks)
    if (problem.ParameterBlockSize(b) == 7) problem.SetManifold(b, &pose_manifold());
}

void solve(ceres::Problem& problem) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = 200;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary s;
  ceres::Solve(o, &problem, &s);
  REQUIRE_MESSAGE(s.IsSolutionUsable(), s.BriefReport());
}

MarginalizationInfo marginalize(const std::vector<Factor>& factors) {
  MarginalizationInfo info;
  for (const Factor& f : factors) {
    if (f.drop.empty()) continue;
    info.add_residual_block(std::shared_ptr<const ceres::CostFunction>(f.make()),
                            std::shared_ptr<const ceres::LossFunction>(f.loss ? f.loss() : nullptr), f.blocks,
                            f.drop);
  }
  info.marginalize();
  return info;
}

// H = Jᵀ J and g = Jᵀ r of a problem from Ceres' own evaluation, tangent columns in `order`.
struct System {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
};

System evaluate_system(ceres::Problem& problem, const std::vector<double*>& order) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  double cost = 0;
  std::vector<double> r, g;
  ceres::CRSMatrix crs;
  REQUIRE(problem.Evaluate(eo, &cost, &r, &g, &crs));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int i = 0; i < crs.num_rows; ++i)
    for (int k = crs.rows[static_cast<std::size_t>(i)]; k < crs.rows[static_cast<std::size_t>(i) + 1]; ++k)
      J(i, crs.cols[static_cast<std::size_t>(k)]) = crs.values[static_cast<std::size_t>(k)];
  const Eigen::VectorXd rv = Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
  System s{J.transpose() * J, J.transpose() * rv};
  CHECK((s.g - Eigen::Map<const Eigen::VectorXd>(g.data(), static_cast<Eigen::Index>(g.size()))).cwiseAbs().maxCoeff() <=
        1e-9 * std::max(1.0, s.g.cwiseAbs().maxCoeff()));
  return s;
}

// Schur complement onto the last n coordinates, with an exact (LDLT) inverse.
System schur(const System& s, Eigen::Index n) {
  const Eigen::Index m = s.H.rows() - n;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(s.H.topLeftCorner(m, m));
  return {s.H.bottomRightCorner(n, n) - s.H.bottomLeftCorner(n, m) * ldlt.solve(s.H.topRightCorner(m, n)),
          s.g.tail(n) - s.H.bottomLeftCorner(n, m) * ldlt.solve(s.g.head(m))};
}

// The blocks the factors drop, in the info's tangent order.
std::vector<double*> dropped_blocks(const MarginalizationInfo& info, const std::vector<Factor>& factors) {
  std::vector<std::pair<int, double*>> d;
  for (const Factor& f : factors)
    for (int k : f.drop) {
      double* b = f.blocks[static_cast<std::size_t>(k)];
      if (std::find_if(d.begin(), d.end(), [b](const auto& e) { return e.second == b; }) == d.end())
        d.emplace_back(info.offset_of(b), b);
    }
  std::sort(d.begin(), d.end());
  std::vector<double*> out;
  for (const auto& e : d) out.push_back(e.second);
  return out;
}

// `first`, then the other blocks of the remaining (not marginalized) factors in order of appearance.
std::vector<double*> with_remaining_blocks(std::vector<double*> first, const std::vector<Factor>& factors) {
  for (const Factor& f : factors)
    if (f.drop.empty())
      for (double* b : f.blocks)
        if (std::find(first.begin(), first.end(), b) == first.end()) first.push_back(b);
  return first;
}

std::vector<double*> concat(std::vector<double*> a, const std::vector<double*>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// The linear chain: 6 states of 2, a prior on x0, consecutive and skip factors.
struct LinearChain {
  std::vector<Eigen::Vector2d> x;
  std::vector<Factor> factors;
  explicit LinearChain(std::mt19937& rng, bool with_prior = true) : x(6) {
    std::normal_distribution<double> n(0, 1);
    for (auto& v : x) v = Eigen::Vector2d(n(rng), n(rng));
    auto mat = [&] {
      Eigen::Matrix2d A;
      A << 2 + n(rng) * 0.3, n(rng) * 0.3, n(rng) * 0.3, 2 + n(rng) * 0.3;
      return Eigen::MatrixXd(A);
    };
    auto add = [&](std::vector<int> idx) {
      std::vector<Eigen::MatrixXd> A;
      std::vector<double*> blocks;
      for (std::size_t k = 0; k < idx.size(); ++k) {
        Eigen::MatrixXd a = mat();
        if (k == 0 && idx.size() == 2) a = -a;  // relative: A (x_j - x_i) roughly
        A.push_back(a);
        blocks.push_back(x[static_cast<std::size_t>(idx[k])].data());
      }
      const Eigen::VectorXd c = Eigen::Vector2d(n(rng), n(rng));
      Factor f;
      f.make = [A, c] { return new LinearFactor(A, c); };
      f.blocks = blocks;
      factors.push_back(f);
    };
    if (with_prior) add({0});
    for (int i = 0; i + 1 < 6; ++i) add({i, i + 1});
    add({0, 2});
    add({1, 3});
  }
  std::vector<double*> blocks() {
    std::vector<double*> b;
    for (auto& v : x) b.push_back(v.data());
    return b;
  }
  // Marks the factors touching the given states as marginalized, dropping those states.
  std::vector<Factor> marked(const std::vector<int>& dropped) const {
    std::vector<Factor> out = factors;
    for (Factor& f : out) {
      for (std::size_t k = 0; k < f.blocks.size(); ++k)
        for (int d : dropped)
          if (f.blocks[k] == x[static_cast<std::size_t>(d)].data()) f.drop.push_back(static_cast<int>(k));
    }
    return out;
  }
};

// Analytic H and b of the linear chain at its current values, natural order x0..x5.
System linear_system(const LinearChain& c, const std::vector<Factor>& factors) {
  Eigen::MatrixXd J(0, 12);
  Eigen::VectorXd r(0);
  for (const Factor& f : factors) {
    std::unique_ptr<ceres::CostFunction> cf(f.make());
    const auto& lf = dynamic_cast<const LinearFactor&>(*cf);
    Eigen::MatrixXd Jf = Eigen::MatrixXd::Zero(lf.c().size(), 12);
    Eigen::VectorXd rf = -lf.c();
    for (std::size_t k = 0; k < f.blocks.size(); ++k) {
      const auto idx = static_cast<Eigen::Index>(std::find_if(c.x.begin(), c.x.end(), [&](const Eigen::Vector2d& v) {
                                                   return v.data() == f.blocks[k];
                                                 }) - c.x.begin());
      Jf.middleCols(2 * idx, 2) = lf.A()[k];
      rf += lf.A()[k] * c.x[static_cast<std::size_t>(idx)];
    }
    J.conservativeResize(J.rows() + Jf.rows(), 12);
    J.bottomRows(Jf.rows()) = Jf;
    r.conservativeResize(r.size() + rf.size());
    r.tail(rf.size()) = rf;
  }
  return {J.transpose() * J, J.transpose() * r};
}

// The rows/columns of `s` (natural order of 2-dim states) for the states at `blocks`.
System select(const System& s, const LinearChain& c, const std::vector<double*>& blocks) {
  std::vector<Eigen::Index> idx;
  for (double* b : blocks)
    for (std::size_t i = 0; i < c.x.size(); ++i)
      if (c.x[i].data() == b) idx.push_back(static_cast<Eigen::Index>(i));
  const auto n = static_cast<Eigen::Index>(2 * idx.size());
  System out{Eigen::MatrixXd(n, n), Eigen::VectorXd(n)};
  for (std::size_t a = 0; a < idx.size(); ++a) {
    out.g.segment(2 * static_cast<Eigen::Index>(a), 2) = s.g.segment(2 * idx[a], 2);
    for (std::size_t b = 0; b < idx.size(); ++b)
      out.H.block(2 * static_cast<Eigen::Index>(a), 2 * static_cast<Eigen::Index>(b), 2, 2) = s.H.block(2 * idx[a], 2 * idx[b], 2, 2);
  }
  return out;
}

}  // namespace

TEST_SUITE("estimator") {
  TEST_CASE("marginalization, linear chain: the prior is the analytic marginal; PSD; reduced solve = batch") {
    std::mt19937 rng(23);
    LinearChain chain(rng);
    const std::vector<Factor> factors = chain.marked({0, 1});
    const System full = linear_system(chain, chain.factors);  // at the current (non-optimal) values
    MarginalizationInfo info = marginalize(factors);
    CHECK(info.dropped_dim() == 4);
    CHECK(info.kept_dim() == 4);  // x2, x3 (the factors touching x0, x1 reach up to x3)
    // Only the marginalized factors enter the prior: rebuild the system from those alone.
    std::vector<Factor> only;
    for (const Factor& f : factors)
      if (!f.drop.empty()) only.push_back(f);
    const System marg_full = linear_system(chain, only);
    std::vector<double*> order = {chain.x[0].data(), chain.x[1].data()};
    for (double* k : info.kept_blocks()) order.push_back(k);
    const System analytic = schur(select(marg_full, chain, order), 4);
    const double dH = max_abs(info.information() - analytic.H) / max_abs(analytic.H);
    const double db = max_abs(info.gradient() - analytic.g) / max_abs(analytic.g);
    const Eigen::MatrixXd& Jp = info.linearized_jacobian();
    const double dJ = max_abs(Jp.transpose() * Jp - analytic.H) / max_abs(analytic.H);
    const double dr = max_abs(Jp.transpose() * info.linearized_residual() - analytic.g) / max_abs(analytic.g);
    std::printf("  linear chain, prior vs analytic marginal: H %.3g, b %.3g; J_p^T J_p %.3g, J_p^T r_p %.3g; "
                "eigenvalues %.3g .. %.3g\n",
                dH, db, dJ, dr, info.information_eigenvalues().minCoeff(), info.information_eigenvalues().maxCoeff());
    CHECK(dH <= 1e-9);
    CHECK(db <= 1e-9);
    CHECK(dJ <= 1e-9);
    CHECK(dr <= 1e-9);
    CHECK(info.rank() == 4);
    CHECK(info.information_eigenvalues().minCoeff() > 0);

    // The full batch solution (linear: one solve) against the reduced problem solved by Ceres.
    const Eigen::VectorXd step = -full.H.ldlt().solve(full.g);
    std::vector<Eigen::Vector2d> batch(6);
    for (std::size_t i = 0; i < 6; ++i) batch[i] = chain.x[i] + step.segment<2>(2 * static_cast<Eigen::Index>(i));
    ceres::Problem reduced(problem_options());
    reduced.AddResidualBlock(new MarginalizationFactor(info), nullptr, info.kept_blocks());
    for (const Factor& f : factors)
      if (f.drop.empty()) add_factor(reduced, f);
    solve(reduced);
    double worst = 0;
    for (std::size_t i = 2; i < 6; ++i) worst = std::max(worst, (chain.x[i] - batch[i]).cwiseAbs().maxCoeff());
    std::printf("  linear chain, reduced solve vs full batch: max |x - x_batch| %.3g over x2..x5\n", worst);
    CHECK(worst <= 1e-6);
  }

  TEST_CASE("marginalization, linear chain: two steps equal one; a gauge freedom stays PSD") {
    std::mt19937 rng(29);
    LinearChain chain(rng);
    const MarginalizationInfo joint = marginalize(chain.marked({0, 1}));
    // Step 1: x0 alone. Step 2: x1 from the first prior plus the factors touching x1 not yet used.
    const std::vector<Factor> step1 = chain.marked({0});
    const MarginalizationInfo first = marginalize(step1);
    MarginalizationInfo second;
    const auto kept1 = first.kept_blocks();
    std::vector<int> drop_x1;
    for (std::size_t k = 0; k < kept1.size(); ++k)
      if (kept1[k] == chain.x[1].data()) drop_x1.push_back(static_cast<int>(k));
    second.add_residual_block(std::make_shared<MarginalizationFactor>(first), nullptr, kept1, drop_x1);
    for (const Factor& f : chain.marked({1}))
      if (!f.drop.empty() && std::find(f.blocks.begin(), f.blocks.end(), chain.x[0].data()) == f.blocks.end())
        second.add_residual_block(std::shared_ptr<const ceres::CostFunction>(f.make()), nullptr, f.blocks, f.drop);
    second.marginalize();
    // Compare in the joint's kept order.
    REQUIRE(second.kept_dim() == joint.kept_dim());
    const auto kj = joint.kept_blocks(), ks = second.kept_blocks();
    Eigen::MatrixXd Hs(joint.kept_dim(), joint.kept_dim());
    Eigen::VectorXd bs(joint.kept_dim());
    for (std::size_t a = 0; a < kj.size(); ++a) {
      const auto ia = static_cast<Eigen::Index>(std::find(ks.begin(), ks.end(), kj[a]) - ks.begin());
      bs.segment(2 * static_cast<Eigen::Index>(a), 2) = second.gradient().segment(2 * ia, 2);
      for (std::size_t b = 0; b < kj.size(); ++b) {
        const auto ib = static_cast<Eigen::Index>(std::find(ks.begin(), ks.end(), kj[b]) - ks.begin());
        Hs.block(2 * static_cast<Eigen::Index>(a), 2 * static_cast<Eigen::Index>(b), 2, 2) = second.information().block(2 * ia, 2 * ib, 2, 2);
      }
    }
    const double dH = max_abs(Hs - joint.information()) / max_abs(joint.information());
    const double db = max_abs(bs - joint.gradient()) / max_abs(joint.gradient());
    std::printf("  linear chain, sequential vs joint marginalization: H %.3g, b %.3g\n", dH, db);
    CHECK(dH <= 1e-9);
    CHECK(db <= 1e-9);

    // Without the prior on x0, relative factors leave a translation gauge: H* has a 2-dim null space,
    // clamped to zero, and stays positive semi-definite.
    LinearChain free(rng, false);
    for (Factor& f : free.factors)  // make the factors purely relative: A (x_j - x_i)
      if (f.blocks.size() == 2) {
        std::unique_ptr<ceres::CostFunction> cf(f.make());
        const auto& lf = dynamic_cast<const LinearFactor&>(*cf);
        const std::vector<Eigen::MatrixXd> A = {-lf.A()[1], lf.A()[1]};
        const Eigen::VectorXd c = lf.c();
        f.make = [A, c] { return new LinearFactor(A, c); };
      }
    const MarginalizationInfo g = marginalize(free.marked({0, 1}));
    const Eigen::VectorXd ev = g.information_eigenvalues();
    std::printf("  gauge-free chain: prior eigenvalues %.3g, %.3g, %.3g, %.3g; rank %d\n", ev[0], ev[1], ev[2], ev[3], g.rank());
    CHECK(g.rank() == 2);
    CHECK(ev.minCoeff() >= -1e-9 * ev.maxCoeff());
    const Eigen::MatrixXd& Jp = g.linearized_jacobian();
    CHECK(max_abs(Jp.transpose() * Jp - g.information()) <= 1e-9 * max_abs(g.information()));
  }

  TEST_CASE("marginalization, pose chain on the manifold: Schur of Ceres' Jacobian, GN step, reduced optimum") {
    std::mt19937 rng(31);
    const int N = 5;
    std::vector<Vec7> truth(N), x(N);
    for (int i = 0; i < N; ++i) truth[static_cast<std::size_t>(i)] = make_pose(Eigen::Vector3d(0.5 * i, 0.1 * i * i, 0.05 * i), random_rotation(rng, 1.0));
    std::vector<Factor> factors;
    {
      PosePrior pr{truth[0]};
      Factor f;
      f.make = [pr] { return new ceres::AutoDiffCostFunction<PosePrior, 6, 7>(new PosePrior(pr)); };
      f.blocks = {x[0].data()};
      f.drop = {0};
      factors.push_back(f);
    }
    for (int i = 0; i < N; ++i)
      for (int j = i + 1; j <= std::min(i + 2, N - 1); ++j) {
        const auto& a = truth[static_cast<std::size_t>(i)];
        const auto& b = truth[static_cast<std::size_t>(j)];
        const Eigen::Quaterniond qa(a[6], a[3], a[4], a[5]), qb(b[6], b[3], b[4], b[5]);
        RelativePose rp;
        // Noisy measurements: the optimum is not the truth, and no factor is zero there.
        rp.dp = qa.conjugate() * (b.head<3>() - a.head<3>()) + 0.02 * random_tangent(rng, 1, 0).head<3>();
        rp.dq = (qa.conjugate() * qb * random_rotation(rng, 0.03)).normalized();
        Factor f;
        f.make = [rp] { return new ceres::AutoDiffCostFunction<RelativePose, 6, 7, 7>(new RelativePose(rp)); };
        // A loss with ρ'' > 0 on the skip factors: the full Triggs correction (Cauchy has ρ'' < 0).
        if (j == i + 2) f.loss = [] { return new ceres::TolerantLoss(0.5, 0.5); };
        f.blocks = {x[static_cast<std::size_t>(i)].data(), x[static_cast<std::size_t>(j)].data()};
        for (std::size_t k = 0; k < 2; ++k)
          if (f.blocks[k] == x[0].data() || f.blocks[k] == x[1].data()) f.drop.push_back(static_cast<int>(k));
        factors.push_back(f);
      }

    // (1) At a perturbed state: the prior equals the Schur complement of Ceres' own H, and one Gauss-Newton
    // step of the reduced problem equals the full step's kept part.
    for (int i = 0; i < N; ++i) x[static_cast<std::size_t>(i)] = plus(truth[static_cast<std::size_t>(i)], random_tangent(rng, 0.1, 0.1));
    {
      const MarginalizationInfo info = marginalize(factors);
      const std::vector<double*> dropped = dropped_blocks(info, factors);
      // The analytic marginal: Ceres' H of the marginalized factors alone, Schur-complemented.
      ceres::Problem marg(problem_options());
      for (const Factor& f : factors)
        if (!f.drop.empty()) add_factor(marg, f);
      const System S = schur(evaluate_system(marg, concat(dropped, info.kept_blocks())), info.kept_dim());
      const double dH = max_abs(info.information() - S.H) / max_abs(S.H);
      const double db = max_abs(info.gradient() - S.g) / max_abs(S.g);
      // The reduced problem (prior + remaining factors) against the full one at the same point.
      ceres::Problem full(problem_options()), reduced(problem_options());
      for (const Factor& f : factors) add_factor(full, f);
      reduced.AddResidualBlock(new MarginalizationFactor(info), nullptr, info.kept_blocks());
      for (const Factor& f : factors)
        if (f.drop.empty()) add_factor(reduced, f);
      for (double* b : info.kept_blocks()) reduced.SetManifold(b, &pose_manifold());
      const std::vector<double*> red_order = with_remaining_blocks(info.kept_blocks(), factors);
      const System R = evaluate_system(reduced, red_order);
      const System F = evaluate_system(full, concat(dropped, red_order));
      const Eigen::VectorXd step_full = -F.H.ldlt().solve(F.g);
      const Eigen::VectorXd step_red = -R.H.ldlt().solve(R.g);
      const double dstep = max_abs(step_full.tail(step_red.size()) - step_red) / max_abs(step_red);
      std::printf("  pose chain, prior vs Schur of Ceres' H: H %.3g, b %.3g; GN step reduced vs full %.3g\n", dH, db,
                  dstep);
      CHECK(dH <= 1e-9);
      CHECK(db <= 1e-9);
      CHECK(dstep <= 1e-9);
      CHECK(info.information_eigenvalues().minCoeff() >= -1e-9 * info.information_eigenvalues().maxCoeff());
    }

    // (2) Linearized at the full batch optimum, the reduced problem's optimum is the batch optimum.
    {
      ceres::Problem full(problem_options());
      for (const Factor& f : factors) add_factor(full, f);
      solve(full);
      const std::vector<Vec7> batch = x;
      const MarginalizationInfo info = marginalize(factors);
      for (std::size_t i = 2; i < x.size(); ++i) x[i] = plus(x[i], random_tangent(rng, 0.05, 0.05));
      ceres::Problem reduced(problem_options());
      reduced.AddResidualBlock(new MarginalizationFactor(info), nullptr, info.kept_blocks());
      for (const Factor& f : factors)
        if (f.drop.empty()) add_factor(reduced, f);
      for (double* b : info.kept_blocks()) reduced.SetManifold(b, &pose_manifold());
      solve(reduced);
      double worst = 0;
      for (std::size_t i = 2; i < x.size(); ++i) {
        Vec6 d;
        pose_manifold().Minus(x[i].data(), batch[i].data(), d.data());
        worst = std::max(worst, d.cwiseAbs().maxCoeff());
      }
      std::printf("  pose chain, reduced optimum vs full batch optimum: max |x ⊟ x_batch| %.3g\n", worst);
      CHECK(worst <= 1e-6);
    }
  }

  TEST_CASE("marginalization, bundle adjustment with ProjectionFactor (VINS-Mono marginalize-oldest)") {
    std::mt19937 rng(37);
    std::normal_distribution<double> n(0, 1);
    std::uniform_real_distribution<double> u(-1, 1);
    const int N = 4, F = 40;
    std::vector<Vec7> truth(N), pose(N);
    for (int i = 0; i < N; ++i)
      truth[static_cast<std::size_t>(i)] = make_pose(Eigen::Vector3d(0.15 * i, 0.03 * i, 0.02 * i * i), random_rotation(rng, 0.1));
    Eigen::Matrix3d Rbc;
    Rbc << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247, 0.025715529948,
        -0.0257744366974, 0.00375618835797, 0.999660727178;
    const Vec7 ex_truth = make_pose(Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949), Eigen::Quaterniond(Rbc));
    Vec7 ex = ex_truth;
    const Eigen::Quaterniond q_bc(ex_truth[6], ex_truth[3], ex_truth[4], ex_truth[5]);
    auto cam_point = [&](int k, const Eigen::Vector3d& X) {
      const Vec7& T = truth[static_cast<std::size_t>(k)];
      const Eigen::Quaterniond q(T[6], T[3], T[4], T[5]);
      return Eigen::Vector3d(q_bc.conjugate() * (q.conjugate() * (X - T.head<3>()) - ex_truth.head<3>()));
    };
    auto world_point = [&](int k, const Eigen::Vector3d& Xc) {
      const Vec7& T = truth[static_cast<std::size_t>(k)];
      const Eigen::Quaterniond q(T[6], T[3], T[4], T[5]);
      return Eigen::Vector3d(q * (q_bc * Xc + ex_truth.head<3>()) + T.head<3>());
    };
    std::vector<double> inv_depth(F);
    std::vector<Factor> factors;
    const double sigma = 1.0 / 460.0;
    for (int f = 0; f < F; ++f) {
      const int anchor = f < F / 2 ? 0 : 1;  // half anchored in the oldest frame
      const double z = 3 + 5 * (u(rng) + 1) / 2;
      const Eigen::Vector3d Xw = world_point(anchor, Eigen::Vector3d(0.5 * u(rng) * z, 0.4 * u(rng) * z, z));
      inv_depth[static_cast<std::size_t>(f)] = 1.0 / z * (1 + 0.05 * n(rng));
      const Eigen::Vector3d pa = cam_point(anchor, Xw) / cam_point(anchor, Xw).z();
      const Eigen::Vector3d pi(pa.x() + sigma * n(rng), pa.y() + sigma * n(rng), 1.0);
      for (int j = anchor + 1; j < N; ++j) {
        const Eigen::Vector3d pc = cam_point(j, Xw);
        Eigen::Vector3d pj(pc.x() / pc.z() + sigma * n(rng), pc.y() / pc.z() + sigma * n(rng), 1.0);
        if (f == 1 && j == 1) pj.x() += 20 * sigma;  // an outlier (20 px): the Cauchy loss down-weights it
        Factor fac;
        fac.make = [pi, pj] { return new estimator::ProjectionFactor(pi, pj); };
        fac.loss = [] { return new ceres::CauchyLoss(1.0); };  // VINS-Mono's loss
        fac.blocks = {pose[static_cast<std::size_t>(anchor)].data(), pose[static_cast<std::size_t>(j)].data(), ex.data(),
                      &inv_depth[static_cast<std::size_t>(f)]};
        if (anchor == 0) fac.drop = {0, 3};  // the oldest pose and the features anchored in it
        factors.push_back(fac);
      }
    }
    {
      PosePrior pr{truth[0], 100, 100};
      Factor fac;
      fac.make = [pr] { return new ceres::AutoDiffCostFunction<PosePrior, 6, 7>(new PosePrior(pr)); };
      fac.blocks = {pose[0].data()};
      fac.drop = {0};
      factors.push_back(fac);
      PositionPrior sp{truth[1].head<3>(), 100};  // the monocular scale
      Factor s;
      s.make = [sp] { return new ceres::AutoDiffCostFunction<PositionPrior, 3, 7>(new PositionPrior(sp)); };
      s.blocks = {pose[1].data()};
      factors.push_back(s);
      PosePrior pe{ex_truth, 1000, 1000};  // extrinsic known well (refinement with a prior)
      Factor e;
      e.make = [pe] { return new ceres::AutoDiffCostFunction<PosePrior, 6, 7>(new PosePrior(pe)); };
      e.blocks = {ex.data()};
      factors.push_back(e);
    }
    auto build = [&](ceres::Problem& p, bool with_marginalized) {
      for (const Factor& f : factors)
        if (with_marginalized || f.drop.empty()) add_factor(p, f);
    };

    for (int i = 0; i < N; ++i) pose[static_cast<std::size_t>(i)] = plus(truth[static_cast<std::size_t>(i)], random_tangent(rng, 0.02, 0.01));
    // (1) Away from the optimum: prior vs Schur complement of Ceres' H (robustified), GN steps.
    {
      const MarginalizationInfo info = marginalize(factors);
      CHECK(info.dropped_dim() == 6 + F / 2);
      CHECK(info.kept_dim() == 6 * N);  // poses 1..3 and the extrinsic
      const std::vector<double*> dropped = dropped_blocks(info, factors);
      ceres::Problem marg(problem_options());
      for (const Factor& f : factors)
        if (!f.drop.empty()) add_factor(marg, f);
      const System S = schur(evaluate_system(marg, concat(dropped, info.kept_blocks())), info.kept_dim());
      const double dH = max_abs(info.information() - S.H) / max_abs(S.H);
      const double db = max_abs(info.gradient() - S.g) / max_abs(S.g);
      ceres::Problem full(problem_options()), reduced(problem_options());
      build(full, true);
      reduced.AddResidualBlock(new MarginalizationFactor(info), nullptr, info.kept_blocks());
      build(reduced, false);
      for (double* b : info.kept_blocks()) reduced.SetManifold(b, &pose_manifold());
      const std::vector<double*> red_order = with_remaining_blocks(info.kept_blocks(), factors);
      CHECK(red_order.size() == info.kept_blocks().size() + F / 2);
      const System R = evaluate_system(reduced, red_order);
      const System Fs = evaluate_system(full, concat(dropped, red_order));
      const Eigen::VectorXd step_full = -Fs.H.ldlt().solve(Fs.g);
      const Eigen::VectorXd step_red = -R.H.ldlt().solve(R.g);
      const double dstep = max_abs(step_full.tail(step_red.size()) - step_red) / max_abs(step_red);
      std::printf("  bundle adjustment (%d poses, %d features, Cauchy): prior vs Schur of Ceres' H: H %.3g, b %.3g; "
                  "GN step reduced vs full %.3g; rank %d of %d\n",
                  N, F, dH, db, dstep, info.rank(), info.kept_dim());
      CHECK(dH <= 1e-9);
      CHECK(db <= 1e-9);
      CHECK(dstep <= 1e-8);
      CHECK(info.information_eigenvalues().minCoeff() >= -1e-9 * info.information_eigenvalues().maxCoeff());
    }
    // (2) Linearized at the full optimum: the reduced problem returns the same kept states.
    {
      ceres::Problem full(problem_options());
      build(full, true);
      solve(full);
      const std::vector<Vec7> batch_pose = pose;
      const Vec7 batch_ex = ex;
      const std::vector<double> batch_depth = inv_depth;
      const MarginalizationInfo info = marginalize(factors);
      for (std::size_t i = 1; i < pose.size(); ++i) pose[i] = plus(pose[i], random_tangent(rng, 0.01, 0.005));
      for (int f = F / 2; f < F; ++f) inv_depth[static_cast<std::size_t>(f)] *= 1.02;
      ceres::Problem reduced(problem_options());
      reduced.AddResidualBlock(new MarginalizationFactor(info), nullptr, info.kept_blocks());
      build(reduced, false);
      for (double* b : info.kept_blocks()) reduced.SetManifold(b, &pose_manifold());
      solve(reduced);
      double worst = 0, worst_depth = 0;
      for (std::size_t i = 1; i < pose.size(); ++i) {
        Vec6 d;
        pose_manifold().Minus(pose[i].data(), batch_pose[i].data(), d.data());
        worst = std::max(worst, d.cwiseAbs().maxCoeff());
      }
      Vec6 de;
      pose_manifold().Minus(ex.data(), batch_ex.data(), de.data());
      worst = std::max(worst, de.cwiseAbs().maxCoeff());
      for (int f = F / 2; f < F; ++f)
        worst_depth = std::max(worst_depth, std::abs(inv_depth[static_cast<std::size_t>(f)] - batch_depth[static_cast<std::size_t>(f)]) /
                                                batch_depth[static_cast<std::size_t>(f)]);
      std::printf("  bundle adjustment, reduced optimum vs full batch: poses/extrinsic %.3g, inverse depths %.3g "
                  "(relative)\n",
                  worst, worst_depth);
      CHECK(worst <= 1e-6);
      CHECK(worst_depth <= 1e-6);
    }
  }

  TEST_CASE("marginalization factor: Jacobian vs central differences through the manifold; plus/minus") {
    std::mt19937 rng(41);
    // Kept: a pose and a 2-dim Euclidean block; dropped: a pose, with random relative factors.
    Vec7 a = make_pose(Eigen::Vector3d(1, 2, 3), random_rotation(rng, 2.0));
    Vec7 b = make_pose(Eigen::Vector3d(-1, 0.5, 2), random_rotation(rng, 2.0));
    Eigen::Vector2d e(0.3, -0.7);
    MarginalizationInfo info;
    RelativePose rp;
    rp.dp = Eigen::Vector3d(0.1, 0.2, -0.3);
    rp.dq = random_rotation(rng, 0.5);
    info.add_residual_block(std::make_shared<ceres::AutoDiffCostFunction<RelativePose, 6, 7, 7>>(new RelativePose(rp)),
                            nullptr, {b.data(), a.data()}, {0});
    PosePrior pr{plus(b, random_tangent(rng, 0.1, 0.1))};
    info.add_residual_block(std::make_shared<ceres::AutoDiffCostFunction<PosePrior, 6, 7>>(new PosePrior(pr)), nullptr,
                            {b.data()}, {0});
    std::normal_distribution<double> n(0, 1);
    std::vector<Eigen::MatrixXd> A = {Eigen::MatrixXd::Random(3, 2), Eigen::MatrixXd::Random(3, 7)};
    Eigen::VectorXd c3(3);  // element-wise: GCC 12 sees AVX-512 loads past small fixed vectors otherwise
    c3 << n(rng), n(rng), n(rng);
    info.add_residual_block(std::make_shared<LinearFactor>(A, c3), nullptr,
                            {e.data(), a.data()}, {});
    info.set_block_kind(e.data(), estimator::BlockKind::Euclidean);
    info.marginalize();
    REQUIRE(info.kept_block_count() == 2);
    const MarginalizationFactor factor(info);
    CHECK(factor.num_residuals() == info.kept_dim());
    const std::vector<double*> kept = info.kept_blocks();
    const bool pose_first = kept[0] == a.data();
    CHECK(pose_first);

    // At the linearization point: r = r_p; at Plus(x0, δ): r = r_p + J_p δ (Minus inverts Plus).
    auto eval = [&](const Vec7& pa, const Eigen::Vector2d& pe, double** jac) {
      const double* params[2] = {pa.data(), pe.data()};
      Eigen::VectorXd r(factor.num_residuals());
      REQUIRE(factor.Evaluate(params, r.data(), jac));
      return r;
    };
    CHECK(max_abs(eval(a, e, nullptr) - info.linearized_residual()) == 0.0);
    const Vec6 d6 = random_tangent(rng, 0.3, 0.4);
    const Eigen::Vector2d d2(0.2, -0.1);
    Eigen::VectorXd dx(8);
    for (int i = 0; i < 6; ++i) dx[i] = d6[i];
    dx[6] = d2[0];
    dx[7] = d2[1];
    const Eigen::VectorXd expected = info.linearized_residual() + info.linearized_jacobian() * dx;
    const double dplus = max_abs(eval(plus(a, d6), e + d2, nullptr) - expected) / max_abs(expected);
    CHECK(dplus <= 1e-12);

    // The residual uses the library's PoseManifold::Minus: r = r_p + J_p (x ⊟ x0) at far points too.
    double dminus = 0;
    const estimator::PoseManifold pm;
    for (int trial = 0; trial < 20; ++trial) {
      const Vec7 pa = plus(a, random_tangent(rng, 1.0, 1.2));
      Eigen::VectorXd dxm(8);
      pm.Minus(pa.data(), a.data(), dxm.data());
      dxm[6] = d2[0];
      dxm[7] = d2[1];
      const Eigen::VectorXd want = info.linearized_residual() + info.linearized_jacobian() * dxm;
      dminus = std::max(dminus, max_abs(eval(pa, e + d2, nullptr) - want) / max_abs(want));
    }
    CHECK(dminus <= 1e-12);

    // Jacobians at a point away from x0, including rotations beyond 90 degrees from q0.
    double worst = 0;
    for (int trial = 0; trial < 20; ++trial) {
      const Vec7 pa = plus(a, random_tangent(rng, 0.5, trial < 10 ? 0.3 : 1.0));
      const Eigen::Vector2d pe = e + Eigen::Vector2d(n(rng), n(rng));
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Ja(factor.num_residuals(), 7),
          Je(factor.num_residuals(), 2);
      double* jac[2] = {Ja.data(), Je.data()};
      eval(pa, pe, jac);
      Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
      pose_manifold().PlusJacobian(pa.data(), P.data());
      const Eigen::MatrixXd Na = test::numerical_jacobian(
          [&](const Eigen::VectorXd& d) { return eval(plus(pa, Vec6(d)), pe, nullptr); }, Eigen::VectorXd::Zero(6), 1e-6);
      Eigen::VectorXd pe_x(2);
      pe_x << pe[0], pe[1];
      const Eigen::MatrixXd Ne = test::numerical_jacobian(
          [&](const Eigen::VectorXd& x) { return eval(pa, Eigen::Vector2d(x[0], x[1]), nullptr); }, pe_x, 1e-6);
      worst = std::max({worst, test::relative_difference(Ja * P, Na), test::relative_difference(Je, Ne)});
    }
    std::printf("  marginalization factor vs central differences (rotations up to ~1.7 rad from x0): %.3g\n", worst);
    CHECK(worst <= 1e-6);

    // Bad input.
    MarginalizationInfo bad;
    CHECK_THROWS_AS(bad.add_residual_block(std::make_shared<ceres::AutoDiffCostFunction<PosePrior, 6, 7>>(new PosePrior(pr)),
                                           nullptr, {a.data(), b.data()}, {}),
                    Error);
    CHECK_THROWS_AS(bad.add_residual_block(std::make_shared<ceres::AutoDiffCostFunction<PosePrior, 6, 7>>(new PosePrior(pr)),
                                           nullptr, {a.data()}, {1}),
                    Error);
    CHECK_THROWS_AS(MarginalizationFactor{bad}, Error);
    bad.add_residual_block(std::make_shared<ceres::AutoDiffCostFunction<PosePrior, 6, 7>>(new PosePrior(pr)), nullptr,
                           {a.data()}, {});
    CHECK_THROWS_AS(bad.add_residual_block(std::make_shared<LinearFactor>(std::vector<Eigen::MatrixXd>{Eigen::MatrixXd::Ones(1, 2)},
                                                                          Eigen::VectorXd::Zero(1)),
                                           nullptr, {a.data()}, {}),
                    Error);
    CHECK_THROWS_AS(bad.set_block_kind(e.data(), estimator::BlockKind::Pose), Error);
  }
}
