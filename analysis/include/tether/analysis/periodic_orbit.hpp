#pragma once
// Periodic orbits as fixed points of a Poincaré (or stroboscopic) map, by Newton shooting,
// with their Floquet multipliers; and natural-parameter continuation of a branch
// (physics.md §7: on an elliptic orbit the circular-orbit equilibria become fixed points of
// the 2π perigee map).
//
// The map. Section mode: P(x) = φ(t1; x, t0), the first crossing of the section g(x, t) = 0
// (in the chosen direction, later than t0 + min_return_time) of the trajectory from x on the
// section at t0, located as in poincare.hpp. Period mode (stroboscopic): P(x) = φ(t0 + T; x, t0).
// Either way the system must be autonomous or periodic in t with the return time, so that a
// fixed point of P is a periodic orbit.
//
// Linearisation. The variational equations (TangentSystem, Q(t0) = I) give the monodromy
// Φ = ∂φ/∂x(t1). In section mode the return time depends on x, t1'(x) = −∇gᵀΦ/ġ with
// ġ = ∇g·f + ∂g/∂t at the crossing, so the map's Jacobian is the saltation-projected
//     DP = Φ − f(P) ∇g(P)ᵀ Φ / ġ                      (n×n; Parker & Chua 1989, §3.3)
// DP maps onto the section's tangent space. Coordinates on the section: an orthonormal basis B
// (n×m) of ∇g(x, t0)^⊥, m = n − 1; when ∇g has one nonzero component (a phase such as ν, g =
// sin ν) B is the other unit vectors, in order, so that the map acts on the physical state;
// when ∇g = 0 (a pure time section, g = sin(n t) on a circular orbit) B = I, m = n. In period
// mode B = I. The map in these coordinates is M = Bᵀ DP B (m×m), and
//     Floquet multipliers = eigenvalues of M,
// i.e. the eigenvalues of the monodromy restricted to the map: the trivial multiplier of the
// phase direction (ν, or the flow direction of an autonomous system) is left out. A
// multiplier μ corresponds to the Floquet exponent ln(μ)/T [1/time]; for a Hamiltonian
// system det M = 1 and the multipliers come in pairs (μ, 1/μ).
//
// For the reduced model this is consistent across e: circular (n = 4, time section) the map
// acts on all four states; elliptic (n = 5, g = sin ν with ν a state) ∇g ∝ e_ν, so B spans
// (x, ẋ, y, ẏ) again and ν is held at its section value 0. The return time is then the Kepler
// period exactly (ν̇ depends on ν only).
//
// Newton iteration (Dennis & Schnabel §5.1 on r(x) = Bᵀ(P(x) − x) in section coordinates z):
//     (M − I) Δz = −r,   x ← x + B Δz,   then x is projected back onto g(x, t0) = 0 along ∇g.
// M − I is solved by a complete orthogonal decomposition (minimum-norm step), so a unit
// multiplier (a family of periodic orbits, a conserved quantity) does not break the step.
// Accepted (status ok) when ‖r‖∞ ≤ tolerance · L, relative to the size of the orbit
//     L = max(‖x‖∞, ‖f(x, t0)‖∞ T),
// the larger of the state and the distance the flow carries x in one return time T; there is
// no absolute floor, so a tiny residual near x = 0 is not enough. The iteration also stops when
// the step is below step_tolerance · max(‖x‖∞, scale) (round-off or integration error floor)
// and then reports not_converged unless the residual criterion holds.
// Equilibria. On a section that depends on the state (∇_x g ≠ 0) an equilibrium lying on it
// is a spurious fixed point: the trajectory from a point near it leaves and returns along the
// linearised flow (a focus returns after half a turn), and P(x) − x → 0 with x. The result is
// Status::equilibrium, not ok, when the flow at the fixed point vanishes at the acceptance
// resolution: ‖f(x, t0)‖∞ T ≤ tolerance · max(‖x‖∞, scale). On a pure time section (∇_x g = 0)
// and in period mode an equilibrium is a genuine fixed point of the map (the circular-orbit
// equilibria at e = 0, where continuation in e starts) and is accepted. Unstable (saddle) orbits
// need multiple shooting (`segments` > 1, see detail::multiple_shooting): the same Newton
// iteration on the K nodes, with M the product of the segment matrices. The residual cannot go
// below the integration error, about rtol·‖x‖∞: choose tolerance above that.
//
// ∇g and ∂g/∂t are central differences (step ε^(1/3) max(|x_i|, scale), as jacobian.hpp).
//
// Continuation: continue_periodic_orbit() solves along a parameter grid, seeding each point
// with the previous converged fixed point (natural-parameter continuation; Allgower & Georg,
// Introduction to Numerical Continuation Methods, §1), optionally extrapolated linearly from
// the two previous ones (secant predictor). When the state dimension changes along the grid
// (reduced model: 4 at e = 0, 5 at e > 0), `reseed(sys, previous)` adapts the seed; the default
// keeps the common leading components and sets the new ones to 0 (ν = 0 at perigee).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <complex>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "tether/analysis/poincare.hpp"
#include "tether/analysis/status.hpp"
#include "tether/analysis/tangent.hpp"
#include "tether/integrator.hpp"
#include "tether/system.hpp"

namespace tether::analysis {

struct PeriodicOrbitOptions {
  int max_iterations = 20;
  double tolerance = 1e-9;        // accept when ‖r‖∞ ≤ tolerance · max(‖x‖∞, ‖f‖∞ T) [-]
  double step_tolerance = 1e-13;  // stop when ‖Δx‖∞ ≤ step_tolerance · max(‖x‖∞, scale) [-]
  double scale = 1.0;             // size below which a component counts as near zero (steps, equilibria) [state units]
  double max_step = 0.0;          // largest Newton step as a fraction of max(‖x‖∞, scale); 0 = unlimited
  Direction direction = Direction::upward;  // section mode: which crossings count
  double min_return_time = 0.0;   // section mode: crossings before t0 + this are ignored [time]
  double max_return_time = std::numeric_limits<double>::infinity();  // section mode: give up after [time]
  double fd_scale = 1.0;          // finite-difference scale of the tangent system and ∇g [state units]
  int segments = 1;               // K shooting segments (1 = single shooting)
  double return_time_estimate = 0.0;  // section mode with K > 1: nominal return time, sets the node times [time]
  // Guesses of the K − 1 interior nodes at t0 + k·τ (k = 1..K−1). Empty: integrate the seed.
  // Near an unstable equilibrium pass the equilibrium itself (phases advanced), since the seed's
  // own trajectory leaves it at the rate λ.
  std::vector<State> nodes;
  // State components held at the seed's values: neither unknowns nor residuals, and left out of
  // the map, its multipliers and the acceptance scale (single shooting only). For a body much
  // heavier than the rest that moves on its own near-Keplerian orbit, the full tether model's
  // M (FullModel::mother_components()): every Kepler orbit closes after its own period, so the
  // orbit's elements are near-neutral directions of the map, and Newton's minimum-norm step
  // would otherwise re-shape the orbit (190 m/s at e = 0.05) instead of finding the tether's
  // response to it. The result is then the periodic motion of the free components given the
  // held ones' initial values; its multipliers are those of the free block of the map.
  std::vector<Eigen::Index> held;
};

struct PeriodicOrbitResult {
  State state;                    // fixed point x* (on the section at t0)
  double initial_time = 0.0;      // t0
  double return_time = std::numeric_limits<double>::quiet_NaN();  // T = t1 − t0 [time]
  Matrix monodromy;               // Φ(t0 + T, t0), n×n
  Matrix section_basis;           // B, n×m, orthonormal
  Matrix map_jacobian;            // M = Bᵀ DP B, m×m
  Eigen::VectorXcd multipliers;   // eigenvalues of M, by modulus, largest first
  std::vector<State> nodes;       // the K shooting nodes (nodes[0] = state)
  double residual = std::numeric_limits<double>::quiet_NaN();  // ‖Bᵀ(P(x*) − x*)‖∞ [state units]
  int iterations = 0;             // Newton steps taken
  Status status = Status::ok;
  std::string message;
  WorkCounters work;              // of every segment integrated (trajectory with its variational matrix)

  // Largest |μ|; the orbit is linearly stable (for a conservative system: elliptic) when it is ≤ 1 + tol.
  double spectral_radius() const { return multipliers.size() ? multipliers.cwiseAbs().maxCoeff() : 0.0; }
  // Floquet exponents ln(μ)/T [1/time]: real part = growth rate, imaginary part = angle/T.
  Eigen::VectorXcd floquet_exponents() const {
    Eigen::VectorXcd e(multipliers.size());
    for (Eigen::Index i = 0; i < multipliers.size(); ++i) e[i] = std::log(multipliers[i]) / return_time;
    return e;
  }
};

namespace detail {

// max |v_i| over the components that are not held.
inline double free_max(const State& v, const std::vector<Eigen::Index>& held) {
  State w = v.cwiseAbs();
  for (Eigen::Index i : held) w[i] = 0.0;
  return w.size() ? w.maxCoeff() : 0.0;
}

// Orthonormal basis of grad^⊥ (see the header comment); identity when grad = 0.
inline Matrix section_basis(const State& grad) {
  const Eigen::Index n = grad.size();
  Eigen::Index nonzero = 0, index = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (grad[i] != 0.0) {
      ++nonzero;
      index = i;
    }
  }
  if (nonzero == 0) return Matrix::Identity(n, n);
  Matrix b = Matrix::Zero(n, n - 1);
  if (nonzero == 1) {
    for (Eigen::Index i = 0, c = 0; i < n; ++i)
      if (i != index) b(i, c++) = 1.0;
    return b;
  }
  const Matrix column = grad;
  const Eigen::HouseholderQR<Matrix> qr(column);
  const Matrix q = qr.householderQ();
  return q.rightCols(n - 1);
}

// The same within the free components: an orthonormal basis of {v : v_held = 0, ∇g·v = 0},
// embedded in R^n (zero rows at the held components).
inline Matrix section_basis(const State& grad, const std::vector<Eigen::Index>& held) {
  if (held.empty()) return section_basis(grad);
  const Eigen::Index n = grad.size();
  std::vector<bool> is_held(static_cast<std::size_t>(n), false);
  for (Eigen::Index i : held) is_held[static_cast<std::size_t>(i)] = true;
  std::vector<Eigen::Index> free;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!is_held[static_cast<std::size_t>(i)]) free.push_back(i);
  State free_grad(static_cast<Eigen::Index>(free.size()));
  for (std::size_t i = 0; i < free.size(); ++i) free_grad[static_cast<Eigen::Index>(i)] = grad[free[i]];
  const Matrix b = section_basis(free_grad);
  Matrix embedded = Matrix::Zero(n, b.cols());
  for (std::size_t i = 0; i < free.size(); ++i) embedded.row(free[i]) = b.row(static_cast<Eigen::Index>(i));
  return embedded;
}

// Moves x onto g(x, t) = 0 along ∇g (a few Newton steps; no-op when ∇g = 0).
template <class G>
void project_onto_section(const G& g, State& x, double t, const State& grad) {
  const double g2 = grad.squaredNorm();
  if (g2 == 0.0) return;
  for (int i = 0; i < 8; ++i) {
    const double value = g(static_cast<const State&>(x), t);
    if (value == 0.0) return;
    x -= (value / g2) * grad;
  }
}

// One trajectory segment with its variational matrix: end = φ(t_end; x, t_begin), phi = ∂end/∂x.
// For the last segment in section mode, `dp` is the saltation-projected DP (header comment);
// otherwise dp = phi.
struct Segment {
  State end;
  double end_time = 0.0;
  Matrix phi;
  Matrix dp;
  Status status = Status::ok;
  std::string message;
  WorkCounters work;  // of the segment's integration
};

template <System S>
Segment flow_segment(const S& sys, const State& x, double t_begin, double t_end, const IntegratorSettings& settings,
                     const PeriodicOrbitOptions& opt) {
  Segment seg;
  const Eigen::Index n = sys.dimension();
  const TangentSystem<S> tangent(sys, n, opt.fd_scale);
  DenseIntegrator<TangentSystem<S>> integrator(tangent, tangent_settings(settings, tangent));
  try {
    integrator.initialize(tangent.pack(x, Matrix::Identity(n, n)), t_begin);
    State y;
    while (integrator.current_time() < t_end) integrator.step();
    integrator.state_at(t_end, y);
    seg.end = y.head(n);
    seg.end_time = t_end;
    seg.phi = tangent.tangent_part(y);
    seg.dp = seg.phi;
  } catch (const IntegrationError& e) {
    seg.status = Status::integration_failed;
    seg.message = e.what();
  }
  seg.work = integrator.counters();
  return seg;
}

// From (x, t_begin) to the first crossing of g at or after t_earliest, before t_latest.
template <System S, class G>
Segment flow_to_section(const S& sys, const State& x, double t_begin, double t_earliest, double t_latest, const G& g,
                        const IntegratorSettings& settings, const PeriodicOrbitOptions& opt) {
  Segment seg;
  const Eigen::Index n = sys.dimension();
  const TangentSystem<S> tangent(sys, n, opt.fd_scale);
  const auto g_tangent = [&g, n](const State& y, double t) {
    const State head = y.head(n);
    return static_cast<double>(g(head, t));
  };
  using GT = std::decay_t<decltype(g_tangent)>;
  DenseIntegrator<TangentSystem<S>> integrator(tangent, tangent_settings(settings, tangent));
  try {
    integrator.initialize(tangent.pack(x, Matrix::Identity(n, n)), t_begin);
    SectionScanner<TangentSystem<S>, GT> scanner(integrator, g_tangent, opt.direction);
    double tc = t_begin;
    State y;
    bool found = false;
    while (scanner.next(t_latest, true, tc, y)) {
      if (tc >= t_earliest) {
        found = true;
        break;
      }
    }
    seg.work = integrator.counters();
    if (!found) {
      seg.status = Status::not_converged;
      seg.message = "no section crossing within max_return_time = " + number(opt.max_return_time);
      return seg;
    }
    seg.end = y.head(n);
    seg.end_time = tc;
    seg.phi = tangent.tangent_part(y);
  } catch (const IntegrationError& e) {
    seg.status = Status::integration_failed;
    seg.message = e.what();
    seg.work = integrator.counters();
    return seg;
  }
  State grad, f(n);
  double dgdt = 0.0;
  gradient(g, seg.end, seg.end_time, opt.fd_scale, grad, dgdt);
  sys(seg.end, f, seg.end_time);
  const double gdot = grad.dot(f) + dgdt;
  if (!(std::abs(gdot) > 0.0) || !std::isfinite(gdot)) {
    seg.status = Status::not_converged;
    seg.message = "the trajectory meets the section tangentially (dg/dt = " + number(gdot) + ")";
    return seg;
  }
  seg.dp = seg.phi - f * (grad.transpose() * seg.phi) / gdot;
  return seg;
}

inline Eigen::VectorXcd sorted_eigenvalues(const Matrix& m) {
  Eigen::VectorXcd v = Eigen::EigenSolver<Matrix>(m, false).eigenvalues();
  std::vector<std::complex<double>> w(v.data(), v.data() + v.size());
  std::stable_sort(w.begin(), w.end(), [](const std::complex<double>& a, const std::complex<double>& b) {
    if (std::abs(a) != std::abs(b)) return std::abs(a) > std::abs(b);
    return a.imag() > b.imag();
  });
  for (std::size_t i = 0; i < w.size(); ++i) v[static_cast<Eigen::Index>(i)] = w[i];
  return v;
}

inline PeriodicOrbitResult invalid_orbit(std::string message) {
  PeriodicOrbitResult r;
  r.status = Status::invalid_argument;
  r.message = std::move(message);
  return r;
}

// Multiple shooting (Stoer & Bulirsch, Introduction to Numerical Analysis, §7.3.5): nodes
// x_0 (on the section, moved only along B) and x_1..x_{K−1} at the fixed times
// t_k = t0 + k·τ; segment k < K−1 is flow_segment to t_{k+1}, the last one is `last(x, t)`.
// Unknowns w = (z, x_1, ..., x_{K−1}); residuals
//     R = ( Bᵀ(P(x_{K−1}) − x_0),  φ_0(x_0) − x_1,  ...,  φ_{K−2}(x_{K−2}) − x_{K−1} ),
// whose Jacobian is block-bidiagonal in Φ_k. K = 1 is single shooting. Splitting the orbit
// keeps the growth e^{λτ} per segment small, which single shooting of a saddle orbit (growth
// e^{λT} ≈ 5e4 per perigee map of the along-orbit equilibrium) cannot afford.
// `reject_equilibria`: a fixed point where the flow vanishes is reported as Status::equilibrium
// (state-dependent sections; header comment).
template <System S, class Last, class Project>
PeriodicOrbitResult multiple_shooting(const S& sys, State x0, double t0, double tau, int segments, const Matrix& basis,
                                      Last&& last, Project&& project, const IntegratorSettings& settings,
                                      const PeriodicOrbitOptions& opt, bool reject_equilibria) {
  PeriodicOrbitResult r;
  r.initial_time = t0;
  r.section_basis = basis;
  const Eigen::Index n = x0.size(), m = basis.cols();
  const int K = segments;
  const Eigen::Index unknowns = m + static_cast<Eigen::Index>(K - 1) * n;
  std::vector<State> nodes(static_cast<std::size_t>(K));
  nodes[0] = x0;
  if (!opt.nodes.empty()) {
    if (static_cast<int>(opt.nodes.size()) != K - 1) {
      return invalid_orbit("nodes holds " + std::to_string(opt.nodes.size()) + " guesses; segments = " +
                           std::to_string(K) + " needs " + std::to_string(K - 1));
    }
    for (int k = 1; k < K; ++k) {
      if (opt.nodes[static_cast<std::size_t>(k - 1)].size() != n) return invalid_orbit("a node guess has the wrong size");
      nodes[static_cast<std::size_t>(k)] = opt.nodes[static_cast<std::size_t>(k - 1)];
    }
  }
  // Interior nodes from the seed trajectory.
  for (int k = 1; k < K && opt.nodes.empty(); ++k) {
    const Segment seg = flow_segment(sys, nodes[static_cast<std::size_t>(k - 1)], t0 + (k - 1) * tau, t0 + k * tau, settings, opt);
    r.work += seg.work;
    if (seg.status != Status::ok) {
      r.status = seg.status;
      r.message = "seeding the shooting nodes: " + seg.message;
      r.state = x0;
      return r;
    }
    nodes[static_cast<std::size_t>(k)] = seg.end;
  }
  const auto size = [&](const State& v) { return std::max(free_max(v, opt.held), opt.scale); };
  double first_residual = -1.0;
  bool final_evaluation = false;
  State flow(n);
  for (int it = 0;; ++it) {
    sys(nodes[0], flow, t0);
    const double speed = free_max(flow, opt.held);
    if (reject_equilibria && speed == 0.0) {  // its trajectory would never return to the section
      r.status = Status::equilibrium;
      r.message = "the flow vanishes at x (Newton iteration " + std::to_string(it) +
                  "): an equilibrium, not a periodic orbit";
      r.state = nodes[0];
      r.iterations = it;
      return r;
    }
    std::vector<Segment> segs(static_cast<std::size_t>(K));
    for (int k = 0; k < K; ++k) {
      const State& x = nodes[static_cast<std::size_t>(k)];
      segs[static_cast<std::size_t>(k)] =
          k + 1 < K ? flow_segment(sys, x, t0 + k * tau, t0 + (k + 1) * tau, settings, opt) : last(x, t0 + k * tau);
      r.work += segs[static_cast<std::size_t>(k)].work;
      if (segs[static_cast<std::size_t>(k)].status != Status::ok) {
        r.status = segs[static_cast<std::size_t>(k)].status;
        r.message = "Newton iteration " + std::to_string(it) + ": " + segs[static_cast<std::size_t>(k)].message;
        r.state = nodes[0];
        r.iterations = it;
        return r;
      }
    }
    const Segment& end = segs.back();
    State R(unknowns);
    R.head(m) = basis.transpose() * (end.end - nodes[0]);
    for (int k = 0; k + 1 < K; ++k) {
      R.segment(m + k * n, n) = segs[static_cast<std::size_t>(k)].end - nodes[static_cast<std::size_t>(k + 1)];
    }
    // Monodromy and map of the whole orbit.
    Matrix chain = Matrix::Identity(n, n);
    for (int k = 0; k + 1 < K; ++k) chain = segs[static_cast<std::size_t>(k)].phi * chain;
    r.state = nodes[0];
    r.nodes = nodes;
    r.iterations = it;
    r.residual = R.cwiseAbs().maxCoeff();
    r.return_time = end.end_time - t0;
    r.monodromy = end.phi * chain;
    r.map_jacobian = basis.transpose() * end.dp * chain * basis;
    if (first_residual < 0.0) first_residual = r.residual;
    const double travel = speed * std::abs(r.return_time);  // ‖f(x, t0)‖∞ T
    const double resolution = opt.tolerance * size(nodes[0]);
    if (reject_equilibria && travel <= resolution) {
      r.status = Status::equilibrium;
      r.message = "the fixed point is an equilibrium, not a periodic orbit: the flow there, |f| = " + number(speed) +
                  ", moves it " + number(travel) + " in the return time " + number(r.return_time) +
                  ", within tolerance * max(|x|, scale) = " + number(resolution) + " (Newton iteration " +
                  std::to_string(it) + ", residual " + number(r.residual) + ")";
      break;
    }
    const double accept = opt.tolerance * std::max(free_max(nodes[0], opt.held), travel);
    if (final_evaluation || r.residual <= accept) {
      r.status = r.residual <= accept ? Status::ok : Status::not_converged;
      r.message = (final_evaluation ? "Newton step below step_tolerance after " : "converged in ") +
                  std::to_string(it) + " Newton steps, residual " + number(r.residual);
      break;
    }
    if (it >= opt.max_iterations) {
      r.status = Status::not_converged;
      r.message = "no convergence in max_iterations = " + std::to_string(opt.max_iterations) + " (residual " +
                  number(r.residual) + ")";
      break;
    }
    if (!std::isfinite(r.residual) || r.residual > 1e8 * std::max(first_residual, accept)) {
      r.status = Status::not_converged;
      r.message = "Newton iteration diverged (residual " + number(r.residual) + ")";
      break;
    }
    // Jacobian of R with respect to w.
    Matrix A = Matrix::Zero(unknowns, unknowns);
    const Eigen::Index last_col = K == 1 ? 0 : m + static_cast<Eigen::Index>(K - 2) * n;  // column of x_{K−1}
    if (K == 1) {
      A.topLeftCorner(m, m) = basis.transpose() * end.dp * basis - Matrix::Identity(m, m);
    } else {
      A.block(0, last_col, m, n) = basis.transpose() * end.dp;
      A.topLeftCorner(m, m) -= Matrix::Identity(m, m);
      A.block(m, 0, n, m) = segs[0].phi * basis;
      for (int k = 0; k + 1 < K; ++k) {
        const Eigen::Index row = m + k * n;
        if (k > 0) A.block(row, m + (k - 1) * n, n, n) = segs[static_cast<std::size_t>(k)].phi;
        A.block(row, m + k * n, n, n) -= Matrix::Identity(n, n);
      }
    }
    const State dw = Eigen::CompleteOrthogonalDecomposition<Matrix>(A).solve(-R);
    std::vector<State> dx(static_cast<std::size_t>(K));
    dx[0] = basis * dw.head(m);
    for (int k = 1; k < K; ++k) dx[static_cast<std::size_t>(k)] = dw.segment(m + (k - 1) * n, n);
    double step = 0.0, scale_all = 0.0;
    for (int k = 0; k < K; ++k) {
      step = std::max(step, dx[static_cast<std::size_t>(k)].cwiseAbs().maxCoeff());
      scale_all = std::max(scale_all, size(nodes[static_cast<std::size_t>(k)]));
    }
    const double factor = opt.max_step > 0.0 && step > opt.max_step * scale_all ? opt.max_step * scale_all / step : 1.0;
    for (int k = 0; k < K; ++k) nodes[static_cast<std::size_t>(k)] += factor * dx[static_cast<std::size_t>(k)];
    project(nodes[0]);
    if (step <= opt.step_tolerance * scale_all) final_evaluation = true;  // at the error floor: evaluate once more
  }
  r.multipliers = sorted_eigenvalues(r.map_jacobian);
  return r;
}

inline std::string check_options(const PeriodicOrbitOptions& opt, Eigen::Index n) {
  if (opt.segments < 1) return describe("segments", opt.segments, "[1, inf)");
  if (!opt.held.empty() && opt.segments != 1) return describe("segments", opt.segments, "1 when components are held");
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  for (Eigen::Index i : opt.held) {
    const std::string range = "[0, " + std::to_string(n - 1) + "]";
    if (i < 0 || i >= n) return describe("held component", i, range.c_str());
    if (seen[static_cast<std::size_t>(i)]) return describe("held component", i, "the indices not yet listed");
    seen[static_cast<std::size_t>(i)] = true;
  }
  if (static_cast<Eigen::Index>(opt.held.size()) >= n) return "every component is held: nothing to solve for";
  const int segments = opt.segments;
  const double estimate = opt.return_time_estimate;
  if (segments > 1 && !(estimate > 0.0 && std::isfinite(estimate))) {
    return describe("return_time_estimate", estimate, "(0, inf) when segments > 1");
  }
  return {};
}

}  // namespace detail

// Fixed point of the first-return map of `section` near `seed` (section mode). The seed is
// first projected onto the section at t0. With opt.segments = K > 1, interior shooting nodes
// sit at t0 + k·return_time_estimate/K.
template <System S, SectionFunction G>
PeriodicOrbitResult periodic_orbit(const S& sys, const State& seed, double t0, const G& section,
                                   const IntegratorSettings& settings, const PeriodicOrbitOptions& opt = {}) {
  if (seed.size() != sys.dimension()) {
    return detail::invalid_orbit("seed size " + std::to_string(seed.size()) + " differs from the system dimension " +
                                 std::to_string(sys.dimension()));
  }
  if (!(opt.min_return_time >= 0.0)) return detail::invalid_orbit(detail::describe("min_return_time", opt.min_return_time, "[0, inf)"));
  if (!(opt.max_return_time > opt.min_return_time)) {
    return detail::invalid_orbit(detail::describe("max_return_time", opt.max_return_time, "(min_return_time, inf]"));
  }
  if (std::string m = detail::check_options(opt, sys.dimension()); !m.empty()) {
    return detail::invalid_orbit(std::move(m));
  }
  State grad;
  double dgdt = 0.0;
  gradient(section, seed, t0, opt.fd_scale, grad, dgdt);
  const Matrix basis = detail::section_basis(grad, opt.held);
  State free_grad = grad;  // the projection onto the section moves the free components only
  for (Eigen::Index i : opt.held) free_grad[i] = 0.0;
  const auto project = [&](State& x) { detail::project_onto_section(section, x, t0, free_grad); };
  State x = seed;
  project(x);
  const double tau = opt.segments > 1 ? opt.return_time_estimate / opt.segments : 0.0;
  const auto last = [&](const State& v, double t_begin) {
    return detail::flow_to_section(sys, v, t_begin, std::max(t_begin, t0 + opt.min_return_time),
                                   t0 + opt.max_return_time, section, settings, opt);
  };
  const bool state_section = grad.cwiseAbs().maxCoeff() > 0.0;
  return detail::multiple_shooting(sys, x, t0, tau, opt.segments, basis, last, project, settings, opt, state_section);
}

// The same with the system's own section (perigee passage for the tether models).
template <System S>
  requires HasSection<S>
PeriodicOrbitResult periodic_orbit(const S& sys, const State& seed, double t0, SystemSection,
                                   const IntegratorSettings& settings, const PeriodicOrbitOptions& opt = {}) {
  return periodic_orbit(sys, seed, t0, section_function(sys, system_section),
                        section_settings(sys, system_section, settings), opt);
}
template <System S>
  requires HasSection<S>
PeriodicOrbitResult periodic_orbit(const S& sys, const State& seed, double t0, const IntegratorSettings& settings,
                                   const PeriodicOrbitOptions& opt = {}) {
  return periodic_orbit(sys, seed, t0, system_section, settings, opt);
}

// Fixed point of the stroboscopic map x ↦ φ(t0 + period; x, t0) (period mode; B = I).
template <System S>
PeriodicOrbitResult periodic_orbit_stroboscopic(const S& sys, const State& seed, double t0, double period,
                                                const IntegratorSettings& settings,
                                                const PeriodicOrbitOptions& opt = {}) {
  if (seed.size() != sys.dimension()) {
    return detail::invalid_orbit("seed size " + std::to_string(seed.size()) + " differs from the system dimension " +
                                 std::to_string(sys.dimension()));
  }
  if (!(period > 0.0) || !std::isfinite(period)) return detail::invalid_orbit(detail::describe("period", period, "(0, inf)"));
  const Eigen::Index n = sys.dimension();
  if (std::string m = detail::check_options(opt, n); !m.empty()) return detail::invalid_orbit(std::move(m));
  const double tau = period / opt.segments;
  const auto last = [&](const State& v, double t_begin) {
    return detail::flow_segment(sys, v, t_begin, t0 + period, settings, opt);
  };
  return detail::multiple_shooting(sys, seed, t0, tau, opt.segments, detail::section_basis(State::Zero(n), opt.held),
                                   last, [](State&) {},
                                   settings, opt, false);
}

struct ContinuationOptions {
  PeriodicOrbitOptions shooting;
  bool secant_predictor = true;  // extrapolate from the last two solutions (same dimension) when available
  // Section-mode return window, as fractions of a per-point time scale given by the caller's
  // `return_scale(sys)` (e.g. the orbital period): [min_fraction, max_fraction] · scale.
  double min_return_fraction = 0.5;
  double max_return_fraction = 1.5;
};

struct ContinuationPoint {
  double parameter = std::numeric_limits<double>::quiet_NaN();
  PeriodicOrbitResult orbit;
};

struct ContinuationResult {
  std::vector<ContinuationPoint> points;  // in grid order
  long failed = 0;
  Status status = Status::ok;  // ok if every point converged; else the first failure's status
  std::string message;
};

// Default reseed: keep the common leading components, zero the rest (ν = 0 at perigee).
struct ResizeSeed {
  template <class S>
  State operator()(const S& sys, const State& previous) const {
    State s = State::Zero(sys.dimension());
    const Eigen::Index common = std::min<Eigen::Index>(s.size(), previous.size());
    s.head(common) = previous.head(common);
    return s;
  }
};

// Natural-parameter continuation along `grid`: make_system(p) builds the system,
// return_scale(sys) its nominal return time (the window for crossings, see
// ContinuationOptions), seed the starting guess for grid[0]; `section` is system_section (each
// point's own), a Hyperplane or a callable g(x, t), as in poincare.hpp. After a failed point the
// next one is seeded from the last converged point.
template <class MakeSystem, class ReturnScale, class G, class Reseed = ResizeSeed>
  requires SectionFor<G, std::decay_t<std::invoke_result_t<MakeSystem&, double>>>
ContinuationResult continue_periodic_orbit(const std::vector<double>& grid, MakeSystem&& make_system,
                                           ReturnScale&& return_scale, const State& seed, double t0, const G& section,
                                           const IntegratorSettings& settings, const ContinuationOptions& opt = {},
                                           Reseed&& reseed = {}) {
  using S = std::decay_t<std::invoke_result_t<MakeSystem&, double>>;
  ContinuationResult result;
  std::vector<std::pair<double, State>> solved;  // converged (parameter, fixed point)
  std::vector<std::vector<State>> solved_nodes;  // their interior shooting nodes
  for (const double p : grid) {
    ContinuationPoint point;
    point.parameter = p;
    std::optional<S> sys;
    try {
      sys.emplace(make_system(p));
    } catch (const std::exception& e) {
      point.orbit = detail::invalid_orbit("make_system(" + detail::number(p) + ") failed: " + e.what());
    }
    if (sys) {
      State guess;
      if (solved.empty()) {
        guess = seed.size() == sys->dimension() ? seed : State(reseed(*sys, seed));
      } else {
        const auto& [p1, x1] = solved.back();
        guess = x1.size() == sys->dimension() ? x1 : State(reseed(*sys, x1));
        if (opt.secant_predictor && solved.size() >= 2) {
          const auto& [p0, x0] = solved[solved.size() - 2];
          if (x0.size() == x1.size() && x1.size() == sys->dimension() && p1 != p0) {
            guess = x1 + (p - p1) / (p1 - p0) * (x1 - x0);
          }
        }
      }
      PeriodicOrbitOptions shooting = opt.shooting;
      if (shooting.segments > 1 && !solved_nodes.empty() && solved_nodes.back().size() + 1 == static_cast<std::size_t>(shooting.segments) &&
          solved_nodes.back().front().size() == sys->dimension()) {
        shooting.nodes = solved_nodes.back();
      }
      const double scale = return_scale(*sys);
      shooting.min_return_time = opt.min_return_fraction * scale;
      shooting.max_return_time = opt.max_return_fraction * scale;
      shooting.return_time_estimate = scale;
      point.orbit = periodic_orbit(*sys, guess, t0, section_function(*sys, section),
                                   section_settings(*sys, section, settings), shooting);
      if (point.orbit.status == Status::ok) {
        solved.emplace_back(p, point.orbit.state);
        solved_nodes.emplace_back(point.orbit.nodes.begin() + 1, point.orbit.nodes.end());
      }
    }
    if (point.orbit.status != Status::ok) {
      if (result.failed == 0) {
        result.status = point.orbit.status;
        result.message = "first failure at parameter " + detail::number(p) + ": " + point.orbit.message;
      }
      ++result.failed;
    }
    result.points.push_back(std::move(point));
  }
  if (result.failed == 0) result.message = std::to_string(grid.size()) + " points, all converged";
  else result.message = std::to_string(result.failed) + " of " + std::to_string(grid.size()) + " points failed; " + result.message;
  return result;
}

// The same with each point's own section.
template <class MakeSystem, class ReturnScale, class Reseed = ResizeSeed>
ContinuationResult continue_periodic_orbit(const std::vector<double>& grid, MakeSystem&& make_system,
                                           ReturnScale&& return_scale, const State& seed, double t0,
                                           const IntegratorSettings& settings, const ContinuationOptions& opt = {},
                                           Reseed&& reseed = {}) {
  return continue_periodic_orbit(grid, std::forward<MakeSystem>(make_system), std::forward<ReturnScale>(return_scale),
                                 seed, t0, system_section, settings, opt, std::forward<Reseed>(reseed));
}

}  // namespace tether::analysis
