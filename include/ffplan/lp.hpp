// ffplan: a small dense linear program solver (revised simplex on the dual), fixed capacity, no heap.
// Solves  max c^T y  subject to  G y <= r  (y free, r > 0 so that y = 0 is strictly feasible)
// through its dual  min r^T lambda, G^T lambda = c, lambda >= 0, whose simplex multipliers are y.
// Used by the reachability computations for u(w) of degree > 4 (several free coefficients).
#pragma once

#include "ffplan/work.hpp"
#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>

namespace ffplan {

/// Outcome of an LP solve.
enum class LpStatus : int { Optimal = 0, Unbounded, IterationLimit, Singular };

/// A dense LP with D variables and at most MaxRows inequality rows, stored inline.
template <class Scalar, int D, int MaxRows>
struct DenseLp {
  Eigen::Matrix<Scalar, MaxRows, D> G;  ///< row i: the coefficients of inequality i, G.row(i) y <= r(i)
  Eigen::Matrix<Scalar, MaxRows, 1> r;  ///< right-hand sides (r > 0)
  int rows = 0;                         ///< rows in use

  /// Appends the row g^T y <= rhs; returns false (and adds nothing) when MaxRows rows are in use.
  bool add_row(const Eigen::Matrix<Scalar, D, 1>& g, Scalar rhs) {
    if (rows >= MaxRows) return false;
    G.row(rows) = g.transpose();
    r(rows) = rhs;
    ++rows;
    return true;
  }
};

/// Solves max c^T y s.t. G y <= r (r > 0). On Optimal, y holds the solution and lambda (first `rows`
/// entries) the row multipliers (lambda > 0 marks an active row).
template <class Scalar, int D, int MaxRows>
LpStatus solve_lp(const DenseLp<Scalar, D, MaxRows>& lp, const Eigen::Matrix<Scalar, D, 1>& c,
                  Eigen::Matrix<Scalar, D, 1>& y, Eigen::Matrix<Scalar, MaxRows, 1>& lambda) {
  using std::fabs;
  using Vec = Eigen::Matrix<Scalar, D, 1>;
  using Mat = Eigen::Matrix<Scalar, D, D>;
  const int M = lp.rows;
  const Scalar tol = Scalar(1e3) * std::numeric_limits<Scalar>::epsilon();
  // Dual equality rows, sign-flipped so that the right-hand side is >= 0.
  Vec sgn, b;
  for (int i = 0; i < D; ++i) {
    sgn(i) = c(i) < Scalar(0) ? Scalar(-1) : Scalar(1);
    b(i) = sgn(i) * c(i);
  }
  auto column = [&](int j) -> Vec {  // column j of A = S G^T; j >= M: artificial unit columns
    if (j >= M) return Vec::Unit(j - M);
    return sgn.cwiseProduct(lp.G.row(j).transpose());
  };
  int basis[D];
  for (int i = 0; i < D; ++i) basis[i] = M + i;
  Mat Binv = Mat::Identity();
  Vec xB = b;
  for (int phase = 1; phase <= 2; ++phase) {
    auto cost = [&](int j) -> Scalar {
      if (phase == 1) return j >= M ? Scalar(1) : Scalar(0);
      return j >= M ? Scalar(0) : lp.r(j);
    };
    for (int iter = 0;; ++iter) {
      FFPLAN_WORK_HOOK();
      if (iter > 50 * (M + D) + 100) return LpStatus::IterationLimit;
      Vec cB;
      for (int i = 0; i < D; ++i) cB(i) = cost(basis[i]);
      const Vec pi = Binv.transpose() * cB;
      // Entering column: most negative reduced cost (Bland's smallest index after many iterations).
      const bool bland = iter > 5 * (M + D);
      int enter = -1;
      Scalar best = -tol;
      for (int j = 0; j < M; ++j) {
        bool basic = false;
        for (int i = 0; i < D; ++i) basic = basic || basis[i] == j;
        if (basic) continue;
        const Scalar dj = cost(j) - pi.dot(column(j));
        if (dj < best) {
          best = dj;
          enter = j;
          if (bland) break;
        }
      }
      if (enter < 0) break;
      const Vec u = Binv * column(enter);
      int leave = -1;
      Scalar ratio = std::numeric_limits<Scalar>::infinity();
      for (int i = 0; i < D; ++i) {
        if (u(i) > tol) {
          const Scalar q = xB(i) / u(i);
          if (q < ratio - tol || (leave >= 0 && fabs(q - ratio) <= tol && basis[i] < basis[leave])) {
            ratio = q;
            leave = i;
          }
        }
      }
      if (leave < 0) return LpStatus::Unbounded;  // dual unbounded: primal infeasible
      // Pivot (product-form update of B^-1).
      const Scalar piv = u(leave);
      xB -= ratio * u;
      xB(leave) = ratio;
      const Eigen::Matrix<Scalar, 1, D> prow = Binv.row(leave) / piv;
      for (int i = 0; i < D; ++i)
        if (i != leave) Binv.row(i) -= u(i) * prow;
      Binv.row(leave) = prow;
      basis[leave] = enter;
    }
    if (phase == 1) {
      Scalar infeas = 0;
      for (int i = 0; i < D; ++i)
        if (basis[i] >= M) infeas += xB(i);
      if (infeas > Scalar(1e-9) * (Scalar(1) + b.cwiseAbs().sum())) return LpStatus::Unbounded;  // primal unbounded
    }
  }
  // Simplex multipliers of the dual are the primal solution (undo the row sign flips).
  Vec cB;
  for (int i = 0; i < D; ++i) cB(i) = basis[i] >= M ? Scalar(0) : lp.r(basis[i]);
  const Vec pi = Binv.transpose() * cB;
  y = sgn.cwiseProduct(pi);
  lambda.setZero();
  for (int i = 0; i < D; ++i)
    if (basis[i] < M) lambda(basis[i]) = xB(i);
  for (int i = 0; i < D; ++i)
    if (!std::isfinite(y(i))) return LpStatus::Singular;
  return LpStatus::Optimal;
}

}  // namespace ffplan
