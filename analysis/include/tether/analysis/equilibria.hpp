#pragma once
// Equilibria of any tether::System: Newton root finding of f(x, t) = 0 from a set of
// seeds, de-duplication, linearisation and the stability type from the eigenvalues.
//
// Newton's method, optionally with backtracking (Dennis & Schnabel, Numerical Methods for
// Unconstrained Optimization and Nonlinear Equations, §6.3):
//     J(x_k) Δ = −f(x_k),   x_{k+1} = x_k + α Δ,   α = 1 (or ½, ¼, ... until ‖f‖₂ decreases).
// J comes from `analysis::jacobian` (the system's analytic one, or the shared central
// finite difference). The iteration stops when every component of the step is below
// step_tolerance · max(|x_i|, scale), i.e. the root is pinned to round-off, and the
// root is accepted (status ok) when ‖f‖∞ ≤ residual_tolerance.
//
// Linearisation about an equilibrium x*: δẋ = J δx. The eigen-decomposition J V = V D
// (Eigen::EigenSolver) gives the modes; a conjugate pair λ = σ ± iω is a mode of linear
// period 2π/ω [s] growing (σ > 0) or decaying (σ < 0) at the rate σ [1/s].
//
// Stability type (`classify`), with |Re λ| ≤ tol counting as neutral:
//   centre            every eigenvalue neutral (Lyapunov-stable for a Hamiltonian system)
//   saddle            some Re λ > tol and some Re λ < −tol
//   stable node/focus every Re λ < −tol; focus when some eigenvalue is complex
//   unstable node/focus  every Re λ > tol; focus when some eigenvalue is complex
//   centre-stable     some Re λ < −tol, the rest neutral (damped modes plus neutral ones)
//   centre-unstable   some Re λ > tol, the rest neutral
// For a two-dimensional system these are the textbook types (Strogatz, Nonlinear Dynamics
// and Chaos, §5.2); the centre-* types name the non-hyperbolic cases of larger systems.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tether/analysis/jacobian.hpp"
#include "tether/analysis/status.hpp"
#include "tether/system.hpp"

namespace tether::analysis {

enum class StabilityType {
  centre,
  saddle,
  stable_node,
  stable_focus,
  unstable_node,
  unstable_focus,
  centre_stable,
  centre_unstable,
};

inline std::string_view to_string(StabilityType t) {
  switch (t) {
    case StabilityType::centre: return "centre";
    case StabilityType::saddle: return "saddle";
    case StabilityType::stable_node: return "stable node";
    case StabilityType::stable_focus: return "stable focus";
    case StabilityType::unstable_node: return "unstable node";
    case StabilityType::unstable_focus: return "unstable focus";
    case StabilityType::centre_stable: return "centre-stable";
    case StabilityType::centre_unstable: return "centre-unstable";
  }
  return "unknown";
}

// Counts of the spectrum by the sign of the real part (|Re λ| ≤ tol is neutral).
struct SpectrumCounts {
  int unstable = 0;  // Re λ > tol
  int stable = 0;    // Re λ < −tol
  int neutral = 0;   // |Re λ| ≤ tol
  int zero = 0;      // |λ| ≤ tol (a subset of neutral: symmetries, conserved quantities)
};

inline SpectrumCounts count_spectrum(const Eigen::VectorXcd& eigenvalues, double tol) {
  SpectrumCounts c;
  for (const std::complex<double>& l : eigenvalues) {
    if (l.real() > tol) ++c.unstable;
    else if (l.real() < -tol) ++c.stable;
    else ++c.neutral;
    if (std::abs(l) <= tol) ++c.zero;
  }
  return c;
}

// The stability type of an equilibrium from its eigenvalues; tol [1/s] is the size of a
// real part that counts as zero (see the header comment).
inline StabilityType classify(const Eigen::VectorXcd& eigenvalues, double tol) {
  const SpectrumCounts c = count_spectrum(eigenvalues, tol);
  bool complex_unstable = false, complex_stable = false;
  for (const std::complex<double>& l : eigenvalues) {
    if (std::abs(l.imag()) <= tol) continue;
    if (l.real() > tol) complex_unstable = true;
    if (l.real() < -tol) complex_stable = true;
  }
  if (c.unstable > 0 && c.stable > 0) return StabilityType::saddle;
  if (c.unstable > 0) {
    if (c.neutral > 0) return StabilityType::centre_unstable;
    return complex_unstable ? StabilityType::unstable_focus : StabilityType::unstable_node;
  }
  if (c.stable > 0) {
    if (c.neutral > 0) return StabilityType::centre_stable;
    return complex_stable ? StabilityType::stable_focus : StabilityType::stable_node;
  }
  return StabilityType::centre;
}

struct NewtonOptions {
  int max_iterations = 60;
  double step_tolerance = 1e-14;      // relative to max(|x_i|, scale), per component [-]
  double residual_tolerance = 1e-9;   // accept a root when ‖f‖∞ ≤ this [state-derivative units]
  double scale = 1.0;                 // size below which a component counts as near zero [state units]
  double distinct_tolerance = 1e-6;   // roots closer than this · max(‖x‖∞, scale) are one root [-]
  // Full Newton steps by default: a backtracking line search on ‖f‖ stalls in curved
  // valleys (a pitch rotation is a straight step in Cartesian coordinates that stretches a
  // stiff spring), where undamped Newton recovers in the next iteration. A run whose
  // residual grows beyond `divergence` times its start is abandoned.
  bool line_search = false;
  double divergence = 1e8;
  // Largest step, as a fraction of max(‖x‖∞, scale); 0 means unlimited.
  double max_step = 0.0;
};

// One converged Newton run.
struct Root {
  State state;
  double residual = 0.0;  // ‖f(x, t)‖∞ at the root
  int iterations = 0;
  int seed = -1;          // index of the first seed that reached this root
  int seeds = 0;          // how many seeds reached it
  Status status = Status::ok;
  std::string message;
};

// Newton's method from one seed.
template <System S>
Root newton_root(const S& sys, const State& seed, double t, const NewtonOptions& opt = {}) {
  Root r;
  r.state = seed;
  const Eigen::Index n = seed.size();
  State f(n), f_trial(n), trial(n);
  sys(r.state, f, t);
  double norm = f.norm();
  const double initial = norm;
  double best_norm = f.allFinite() ? norm : std::numeric_limits<double>::infinity();
  State best = r.state, best_f = f;
  bool pinned = false;
  for (int k = 0; k < opt.max_iterations && !pinned; ++k) {
    r.iterations = k + 1;
    if (!f.allFinite()) break;
    const Matrix J = jacobian(sys, r.state, t, opt.scale);
    const Eigen::FullPivLU<Matrix> lu(J);
    if (!lu.isInvertible()) {
      r.status = Status::not_converged;
      r.message = "singular Jacobian after " + std::to_string(k) + " Newton iterations";
      return r;
    }
    State step = lu.solve(-f);
    if (opt.max_step > 0.0) {  // trust radius: scale the step down, keeping its direction
      const double size = std::max(r.state.lpNorm<Eigen::Infinity>(), opt.scale);
      const double length = step.lpNorm<Eigen::Infinity>();
      if (length > opt.max_step * size) step *= opt.max_step * size / length;
    }
    double alpha = 1.0;
    trial = r.state + step;
    sys(trial, f_trial, t);
    if (opt.line_search) {
      for (int halving = 0; halving < 40 && !(f_trial.allFinite() && f_trial.norm() <= (1.0 - 1e-4 * alpha) * norm);
           ++halving) {
        alpha *= 0.5;
        trial = r.state + alpha * step;
        sys(trial, f_trial, t);
      }
      if (!(f_trial.allFinite() && f_trial.norm() <= norm)) {
        // No decrease along the Newton direction: either the round-off floor is reached
        // or the seed is outside the basin. The residual test below decides.
        pinned = true;
        break;
      }
    } else if (!f_trial.allFinite() || f_trial.norm() > opt.divergence * std::max(initial, opt.residual_tolerance)) {
      r.iterations = k + 1;
      break;  // diverging; the residual test below rejects the seed
    }
    pinned = true;
    for (Eigen::Index i = 0; i < n; ++i)
      if (std::abs(alpha * step[i]) > opt.step_tolerance * std::max(std::abs(r.state[i]), opt.scale)) pinned = false;
    r.state = trial;
    f = f_trial;
    norm = f.norm();
    if (norm < best_norm) {  // undamped steps jitter at the round-off floor: keep the best
      best_norm = norm;
      best = r.state;
      best_f = f;
    }
  }
  if (best_norm < norm) {
    r.state = best;
    f = best_f;
  }
  r.residual = f.allFinite() ? f.lpNorm<Eigen::Infinity>() : std::numeric_limits<double>::infinity();
  if (!(r.residual <= opt.residual_tolerance)) {
    r.status = Status::not_converged;
    r.message = detail::describe("residual ‖f‖∞", r.residual, "the residual tolerance") + " after " +
                std::to_string(r.iterations) + " Newton iterations";
  } else if (!pinned) {
    r.status = Status::ok;
    r.message = "residual below tolerance; the step did not reach round-off in " + std::to_string(r.iterations) +
                " iterations";
  }
  return r;
}

struct RootsResult {
  std::vector<Root> roots;  // distinct converged roots, in the order first found
  int seeds = 0;            // seeds tried
  int failed = 0;           // seeds whose Newton run did not converge
  Status status = Status::ok;
  std::string message;
};

// Equilibria f(x, t) = 0 of `sys` reached by Newton from each seed, de-duplicated.
template <System S>
RootsResult find_equilibria(const S& sys, const std::vector<State>& seeds, double t, const NewtonOptions& opt = {}) {
  RootsResult out;
  out.seeds = static_cast<int>(seeds.size());
  for (std::size_t s = 0; s < seeds.size(); ++s) {
    if (seeds[s].size() != sys.dimension()) {
      out.status = Status::invalid_argument;
      out.message = "seed " + std::to_string(s) + " has dimension " + std::to_string(seeds[s].size()) +
                    ", the system " + std::to_string(sys.dimension());
      return out;
    }
    Root r = newton_root(sys, seeds[s], t, opt);
    if (r.status != Status::ok) {
      ++out.failed;
      continue;
    }
    bool known = false;
    for (Root& k : out.roots) {
      const double size = std::max({k.state.lpNorm<Eigen::Infinity>(), r.state.lpNorm<Eigen::Infinity>(), opt.scale});
      if ((k.state - r.state).lpNorm<Eigen::Infinity>() <= opt.distinct_tolerance * size) {
        ++k.seeds;
        if (r.residual < k.residual) {  // keep the better-polished copy
          k.state = r.state;
          k.residual = r.residual;
        }
        known = true;
        break;
      }
    }
    if (!known) {
      r.seed = static_cast<int>(s);
      r.seeds = 1;
      out.roots.push_back(std::move(r));
    }
  }
  if (out.roots.empty()) {
    out.status = Status::not_converged;
    out.message = "no seed converged to an equilibrium";
  }
  return out;
}

struct LinearisationOptions {
  // Real parts with |Re λ| ≤ neutral_tolerance · max|λ| count as zero. The default 1e-6
  // sits far above the round-off of the eigenvalues (≈ ε‖J‖, or sqrt(ε)·max|λ| ≈ 1e-8
  // for a defective eigenvalue such as the zero pair of an orbit's along-track drift)
  // and far below physical growth rates and damping.
  double neutral_tolerance = 1e-6;
  double jacobian_scale = 1.0;  // `scale` of the finite-difference Jacobian [state units]
};

// Linear stability of an equilibrium.
struct Linearisation {
  Matrix jacobian;
  Eigen::VectorXcd eigenvalues;   // real ones first (Re descending), then by |Im λ|; +Im first in a pair
  Eigen::MatrixXcd eigenvectors;  // column k belongs to eigenvalues[k]; J V = V D
  StabilityType type = StabilityType::centre;
  SpectrumCounts counts;
  double tolerance = 0.0;         // the absolute neutral tolerance used [1/s]
  Status status = Status::ok;
  std::string message;

  // Linear periods 2π/|Im λ| [s] of the oscillatory modes, one per conjugate pair
  // (Im λ > tol), longest first.
  std::vector<double> periods() const {
    std::vector<double> p;
    for (const std::complex<double>& l : eigenvalues)
      if (l.imag() > tolerance) p.push_back(2.0 * 3.14159265358979323846 / l.imag());
    std::sort(p.begin(), p.end(), std::greater<>());
    return p;
  }
};

// Sorts an eigen-decomposition: real eigenvalues (|Im λ| ≤ tol) first by Re λ descending,
// then the complex ones by |Im λ| ascending and Re λ descending, +Im before −Im.
inline void sort_spectrum(Eigen::VectorXcd& values, Eigen::MatrixXcd& vectors, double tol) {
  std::vector<Eigen::Index> order(static_cast<std::size_t>(values.size()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  auto im = [&](std::complex<double> l) { return std::abs(l.imag()) <= tol ? 0.0 : std::abs(l.imag()); };
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
    const std::complex<double> la = values[a], lb = values[b];
    if (im(la) != im(lb)) return im(la) < im(lb);
    if (la.real() != lb.real()) return la.real() > lb.real();
    return la.imag() > lb.imag();
  });
  Eigen::VectorXcd v(values.size());
  Eigen::MatrixXcd m(vectors.rows(), vectors.cols());
  for (Eigen::Index k = 0; k < values.size(); ++k) {
    v[k] = values[order[static_cast<std::size_t>(k)]];
    m.col(k) = vectors.col(order[static_cast<std::size_t>(k)]);
  }
  values = v;
  vectors = m;
}

template <System S>
Linearisation linearise(const S& sys, const State& x, double t, const LinearisationOptions& opt = {}) {
  Linearisation out;
  out.jacobian = jacobian(sys, x, t, opt.jacobian_scale);
  if (!out.jacobian.allFinite()) {
    out.status = Status::invalid_argument;
    out.message = "the Jacobian at the equilibrium is not finite";
    return out;
  }
  const Eigen::EigenSolver<Matrix> solver(out.jacobian, true);
  if (solver.info() != Eigen::Success) {
    out.status = Status::not_converged;
    out.message = "the eigenvalue iteration did not converge";
    return out;
  }
  out.eigenvalues = solver.eigenvalues();
  out.eigenvectors = solver.eigenvectors();
  const double largest = out.eigenvalues.size() ? out.eigenvalues.cwiseAbs().maxCoeff() : 0.0;
  out.tolerance = opt.neutral_tolerance * largest;
  sort_spectrum(out.eigenvalues, out.eigenvectors, out.tolerance);
  out.type = classify(out.eigenvalues, out.tolerance);
  out.counts = count_spectrum(out.eigenvalues, out.tolerance);
  return out;
}

// ---------------------------------------------------------------------------------------
// Relative equilibria: equilibria of a system that are best found as roots of a smaller
// static problem (e.g. a configuration at rest in a rotating frame, with the frame rate
// an unknown). A RelativeEquilibriumProblem is a System whose RHS is the static residual,
// and which maps a root u to the system in which it is an equilibrium, and its state there.
template <class P>
concept RelativeEquilibriumProblem = System<P> && requires(const P& p, const State& u) {
  { p.system_at(u) } -> System;
  { p.state_at(u) } -> std::convertible_to<State>;
};

template <RelativeEquilibriumProblem P>
struct RelativeEquilibrium {
  Root root;                                                   // root of the static problem
  decltype(std::declval<const P&>().system_at(State{})) system;  // the system it is an equilibrium of
  State state;                                                  // its state in that system
  Linearisation linearisation;
};

template <RelativeEquilibriumProblem P>
struct RelativeEquilibriaResult {
  std::vector<RelativeEquilibrium<P>> equilibria;
  int seeds = 0;
  int failed = 0;
  Status status = Status::ok;
  std::string message;
};

template <RelativeEquilibriumProblem P>
RelativeEquilibriaResult<P> find_relative_equilibria(const P& problem, const std::vector<State>& seeds,
                                                     const NewtonOptions& newton = {},
                                                     const LinearisationOptions& linear = {}) {
  RelativeEquilibriaResult<P> out;
  const RootsResult roots = find_equilibria(problem, seeds, 0.0, newton);
  out.seeds = roots.seeds;
  out.failed = roots.failed;
  out.status = roots.status;
  out.message = roots.message;
  for (const Root& r : roots.roots) {
    auto sys = problem.system_at(r.state);
    State x = problem.state_at(r.state);
    Linearisation lin = linearise(sys, x, 0.0, linear);
    if (lin.status != Status::ok && out.status == Status::ok) {
      out.status = lin.status;
      out.message = lin.message;
    }
    out.equilibria.push_back(RelativeEquilibrium<P>{r, std::move(sys), std::move(x), std::move(lin)});
  }
  return out;
}

}  // namespace tether::analysis
