#pragma once
// Jacobian J = ∂f/∂x of any tether::System, analytic when the system provides one
// (HasJacobian) and by central finite differences otherwise. This is the one shared
// finite-difference helper of the project (style.md, practice 3).
//
// Central difference, column j:
//     J e_j ≈ [f(x + h_j e_j) − f(x − h_j e_j)] / (2 h_j),   h_j = ε^(1/3) · max(|x_j|, scale)
// ε = machine epsilon. The truncation error is h²|f'''|/6 and the rounding error ≈ ε|f|/h;
// h ∝ ε^(1/3) balances them, so the relative accuracy is O(ε^(2/3)) ≈ 4e-11 for a well
// scaled problem (exact to rounding for polynomials of degree ≤ 2, e.g. Lorenz and Rössler).
// `scale` (state units) is the size below which a component counts as "near zero"; the
// default 1 suits states in O(1) units. [Nocedal & Wright, Numerical Optimization, §8.1.]
//
// Gradient of a scalar function g(x, t) (a section, a switching function): the same central
// difference per component, ∂g/∂x_j ≈ [g(x + h_j e_j) − g(x − h_j e_j)] / (2 h_j), and ∂g/∂t
// with h_t = ε^(1/3) · max(|t|, 1).
//
// Directional derivative for large systems (2 RHS calls instead of 2n):
//     J(x) v ≈ [f(x + δ v) − f(x − δ v)] / (2 δ),   δ = ε^(1/3) / max_i(|v_i| / max(|x_i|, scale))
// i.e. the perturbation δv is no larger, in any component, than the step h_i the full
// jacobian would use, and equals h_j exactly for v = e_j.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tether/system.hpp"

namespace tether::analysis {

inline double finite_difference_factor() { return std::cbrt(std::numeric_limits<double>::epsilon()); }

template <System S>
Matrix finite_difference_jacobian(const S& sys, const State& x, double t, double scale = 1.0) {
  const Eigen::Index n = x.size();
  Matrix j(n, n);
  State xp = x;
  State xm = x;
  State fp(n);
  State fm(n);
  const double c = finite_difference_factor();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double h = c * std::max(std::abs(x[k]), scale);
    xp[k] = x[k] + h;
    xm[k] = x[k] - h;
    const double two_h = xp[k] - xm[k];  // the step actually representable in floating point
    sys(xp, fp, t);
    sys(xm, fm, t);
    j.col(k) = (fp - fm) / two_h;
    xp[k] = x[k];
    xm[k] = x[k];
  }
  return j;
}

// J(x, t): the system's own jacobian when it has one, else central finite differences.
template <System S>
Matrix jacobian(const S& sys, const State& x, double t, double scale = 1.0) {
  if constexpr (HasJacobian<S>) {
    return sys.jacobian(x, t);
  } else {
    return finite_difference_jacobian(sys, x, t, scale);
  }
}

// Scratch vectors for directional_derivative, so that repeated calls do not allocate.
struct DirectionalWorkspace {
  State shifted;
  State f_plus;
  State f_minus;
};

// jv = J(x) v by a central difference along v (see the header comment for δ).
template <System S>
void directional_derivative(const S& sys, const State& x, const State& v, double t, State& jv,
                            DirectionalWorkspace& work, double scale = 1.0) {
  const Eigen::Index n = x.size();
  jv.resize(n);
  double ratio = 0.0;  // max_i |v_i| / max(|x_i|, scale)
  for (Eigen::Index i = 0; i < n; ++i) ratio = std::max(ratio, std::abs(v[i]) / std::max(std::abs(x[i]), scale));
  if (ratio == 0.0) {
    jv.setZero();
    return;
  }
  const double delta = finite_difference_factor() / ratio;
  work.f_plus.resize(n);
  work.f_minus.resize(n);
  work.shifted = x + delta * v;
  sys(work.shifted, work.f_plus, t);
  work.shifted = x - delta * v;
  sys(work.shifted, work.f_minus, t);
  jv = (work.f_plus - work.f_minus) / (2.0 * delta);
}

template <class G>
void gradient(const G& g, const State& x, double t, double scale, State& grad, double& dgdt) {
  const double c = finite_difference_factor();
  const Eigen::Index n = x.size();
  grad.resize(n);
  State xs = x;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double h = c * std::max(std::abs(x[i]), scale);
    xs[i] = x[i] + h;
    const double gp = g(static_cast<const State&>(xs), t);
    xs[i] = x[i] - h;
    const double gm = g(static_cast<const State&>(xs), t);
    grad[i] = (gp - gm) / (2.0 * h);
    xs[i] = x[i];
  }
  const double ht = c * std::max(std::abs(t), 1.0);
  dgdt = (g(x, t + ht) - g(x, t - ht)) / (2.0 * ht);
}

template <System S>
State directional_derivative(const S& sys, const State& x, const State& v, double t, double scale = 1.0) {
  DirectionalWorkspace work;
  State jv;
  directional_derivative(sys, x, v, t, jv, work, scale);
  return jv;
}

}  // namespace tether::analysis
