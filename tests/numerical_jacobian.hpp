// tests/numerical_jacobian.hpp — central-difference Jacobians for checking analytic ones.
//
//   J(:, i) = (f(x + h_i e_i) - f(x - h_i e_i)) / (2 h_i),   h_i = step * max(1, |x_i|)
//
// Truncation error O(h² |f'''|), rounding error O(ε |f| / h): in double, step 1e-5 on
// quantities of order one gives about 1e-9 relative, step 1e-6 about 1e-10 for smooth f.
// The step is relative for large |x_i| so that parameters in pixels (fx ≈ 500) and
// dimensionless ones (k1 ≈ 0.1) are both perturbed meaningfully.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace roft::test {

/// Jacobian of f at x by central differences. `f` maps an Eigen::VectorXd of x.size() to any
/// Eigen vector expression of fixed output size (converted to VectorXd). Returns rows = |f(x)|,
/// cols = |x|.
template <class F>
Eigen::MatrixXd numerical_jacobian(F&& f, const Eigen::VectorXd& x, double step = 1e-6) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double h = step * std::max(1.0, std::abs(x[i]));
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const Eigen::VectorXd fp = f(xp), fm = f(xm);
    J.col(i) = (fp - fm) / (xp[i] - xm[i]);  // the steps actually taken, after rounding
  }
  return J;
}

/// max |A - B| / max(max |B|, floor): the matrix-relative difference the Jacobian tests bound.
inline double relative_difference(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double floor = 1e-12) {
  const double scale = std::max(B.cwiseAbs().maxCoeff(), floor);
  return (A - B).cwiseAbs().maxCoeff() / scale;
}

}  // namespace roft::test
