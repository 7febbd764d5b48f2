#pragma once
// Variational (tangent) equations of a system, packaged as a system itself
// ("wrappers are systems too", as DynamicalSystems.jl's TangentDynamicalSystem):
//
//     y = [x; vec(Q)],   x ∈ R^n,  Q ∈ R^(n×k) (column-major),
//     x' = f(x, t),      Q' = J(x, t) Q,
//
// with J Q from, in this order: the system's own product on transposed blocks
// (HasTransposedJacobianProduct: the full tether model's exact sparse J applied in O(n k),
// across the directions), then y = [x; vec(Qᵀ)] instead, each component's k values
// contiguous; its own product (HasJacobianProduct); its analytic jacobian (HasJacobian, a
// dense product); or, column by column, the central directional difference of jacobian.hpp
// (2k RHS calls per evaluation), only for systems with neither. pack, tangent_part and
// vector hide the layout. If the system has a section, the wrapper forwards it on x, so that
// Poincaré machinery can run on the tangent flow too.
//
// Step-size control sees every component of y, the tangent columns included: by default the
// integrator keeps each column of Q, relative to its norm, as accurate as x, per component
// atol ‖Q_j‖₂ + rtol (|Q_ij| + h |Q'_ij|), and with integrator.tangent_tolerance
// (tangent_settings below) at that tolerance instead. atol is scaled by the column's norm
// because Q' = J Q is linear: a column's scale is arbitrary (unit after each
// renormalisation, e^(λt) between), and the test should not change with it. Against a fixed
// atol, a column grown to 1e9 (e = 0.3625, rtol = atol = 1e-10) had its components near 0 ask
// for steps below the spacing of doubles at t where J jumps, and the run stalled; right after
// a renormalisation the two measures agree. For the full tether model at rtol = atol = 1e-10
// the default costs 1.75× the flow's RHS calls for k = 2 renormalised every T/20 and about
// 20× for k = n every 5 s (results/BENCHMARKS.md): each renormalisation excites in Q the
// damped axial modes, which the trajectory leaves at rest and so steps over at its stability
// limit, and they must be resolved there. A tangent tolerance of 1e-8 takes 2.47× fewer RHS
// calls and moves the 132 exponents by at most 1.7e-5 of themselves (BENCHMARKS.md). Error control on x alone
// was measured and rejected: it keeps the flow's steps, but it put the fastest exponents at
// −4.25 instead of −4.00 1/s, and at a fixed point (x' = 0) it lets the step grow without
// bound while Q still evolves. With an exact J the tangent equations are as smooth as the
// flow's own variational equations; the finite-difference tangent, whose O(ε^(2/3)) noise the
// embedded error estimate differences, made the step collapse 10⁴-fold, which is why the full
// model always uses its exact product.
//
// Switches (HasSwitches: the full tether model's slack, clamp and shadow). Across a switching
// surface g(x) = 0 where the vector field jumps from f⁻ to f⁺, the derivative of the flow map
// is not the solution of Q' = J Q alone: it jumps by the saltation matrix (Aizerman &
// Gantmacher 1958; Leine & Nijmeijer, Dynamics and Bifurcations of Non-smooth Mechanical
// Systems, 2004; Kong, Payne, Zhu & Johnson 2023, arXiv:2306.06862, with the identity as
// reset map),
//     Q⁺ = S Q⁻,   S = I + (f⁺ − f⁻) ∇gᵀ / (∇g · f⁻),
// from where the perturbed trajectory meets the surface, δt = −∇g·δx / ∇g·f⁻. For such a
// system the wrapper has state jumps (HasStateJumps): DenseIntegrator brackets the switch
// between adjacent doubles lo < hi, and jump() applies S with f⁻ = f(x(lo)), f⁺ = f(x(hi))
// and ∇g by the central differences of jacobian.hpp (per component, step ε^(1/3)
// max(|x_j|, fd_scale)). S is the identity where f is continuous (a kink, the clamp); for the
// full model it is not where a stretching segment passes η = 1 (the damping's snap,
// EA α_d ℓ̇/ℓ_e) or a node crosses the shadow's edge. Switches that change side within one
// bracket (one spacing of doubles at t: 4.5e-13 s at t = 3400 s, 1.5e-11 s at 1e5 s) count as
// one event, on the surface of the first of them in the list; at a grazing crossing
// (∇g · f⁻ = 0) no jump is applied. The full model's clamp switch also changes side in a
// slack segment, where no branch changes: S is then the identity, at the cost of a cut step.
// jump()'s two RHS calls and 2n + 2 switch evaluations are not in the integrator's work
// counters (at e = 0.3625, n = 5: about 3 100 switch events an orbit, 780-910 of them snaps,
// against 7e5 counted RHS calls).
//
// The evaluation reuses scratch vectors held in `mutable` members so that it does not
// allocate per call. Concurrent calls on ONE instance are therefore not allowed; this is
// safe in tether because each integrator holds its own copy of the system, and a sweep
// thread holds its own integrator.
#include <Eigen/Core>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "tether/analysis/jacobian.hpp"
#include "tether/integrator.hpp"
#include "tether/system.hpp"

namespace tether::analysis {

template <System S>
class TangentSystem {
 public:
  // k = number of tangent vectors, 1 <= k <= n. `fd_scale` is the finite-difference scale
  // of jacobian.hpp (used only without an analytic jacobian).
  TangentSystem(const S& system, Eigen::Index k, double fd_scale = 1.0)
      : system_(system), n_(system.dimension()), k_(k), fd_scale_(fd_scale) {
    if (k < 1 || k > n_) {
      throw std::invalid_argument("tangent vector count k = " + std::to_string(k) + " is outside [1, " +
                                  std::to_string(n_) + "]");
    }
    x_.resize(n_);
    f_.resize(n_);
    column_.resize(n_);
    jv_.resize(n_);
  }

  Eigen::Index dimension() const { return n_ * (k_ + 1); }
  Eigen::Index base_dimension() const { return n_; }
  Eigen::Index tangent_count() const { return k_; }
  const S& base() const { return system_; }

  void operator()(const State& y, State& dydt, double t) const {
    dydt.resize(dimension());
    evaluate(y, dydt, t);
  }

  // The same on the leading dimension() components of longer vectors, without copying them
  // (chaos_indicators.hpp appends MEGNO's integrals to y).
  void evaluate(Eigen::Ref<const State> y, Eigen::Ref<State> dydt, double t) const {
    x_ = y.head(n_);
    system_(x_, f_, t);
    dydt.head(n_) = f_;
    // Q (n × k), or Qᵀ (k × n) in the transposed layout
    const Eigen::Map<const Matrix> q(y.data() + n_, transposed ? k_ : n_, transposed ? n_ : k_);
    Eigen::Map<Matrix> dq(dydt.data() + n_, q.rows(), q.cols());
    if constexpr (transposed) {
      system_.transposed_jacobian_product(x_, t, q, dq);
    } else if constexpr (HasJacobianProduct<S>) {
      system_.jacobian_product(x_, t, q, dq);
    } else if constexpr (HasJacobian<S>) {
      j_ = system_.jacobian(x_, t);
      dq.noalias() = j_ * q;
    } else {
      for (Eigen::Index c = 0; c < k_; ++c) {
        column_ = q.col(c);
        directional_derivative(system_, x_, column_, t, jv_, work_, fd_scale_);
        dq.col(c) = jv_;
      }
    }
  }

  // The switches' sides at y, and the saltation jump (see the header comment).
  std::vector<bool> switch_sides(const State& y) const
    requires HasSwitches<S>
  {
    x_ = y.head(n_);
    const auto list = system_.switches(x_);
    std::vector<bool> sides(list.size());
    for (std::size_t i = 0; i < list.size(); ++i) sides[i] = list[i].value > 0.0;
    return sides;
  }
  void jump(const State& before, double t_before, const State& after, double t_after, Eigen::Ref<State> y) const
    requires HasSwitches<S>
  {
    const std::vector<bool> old_sides = switch_sides(before), new_sides = switch_sides(after);
    const std::size_t changed =
        static_cast<std::size_t>(std::mismatch(old_sides.begin(), old_sides.end(), new_sides.begin()).first -
                                 old_sides.begin());
    if (changed == old_sides.size()) return;
    const auto g = [&](const State& x, double) { return static_cast<double>(system_.switches(x)[changed].value); };
    x_ = after.head(n_);
    State grad;
    double dgdt = 0.0;  // 0: the switches do not depend on t
    gradient(g, x_, t_after, fd_scale_, grad, dgdt);
    const State x_before = before.head(n_);
    State f_before(n_);
    system_(x_before, f_before, t_before);
    system_(x_, f_, t_after);
    const double rate = grad.dot(f_before);
    if (!(std::abs(rate) > 0.0) || !std::isfinite(rate)) return;
    f_ -= f_before;  // f⁺ − f⁻
    for (Eigen::Index c = 0; c < k_; ++c) {
      VectorView q = vector(y.data(), c);
      q += f_ * (grad.dot(q) / rate);
    }
  }

  double section(const State& y, double t) const
    requires HasSection<S>
  {
    x_ = y.head(n_);
    return system_.section(x_, t);
  }
  double section_step_limit() const
    requires HasSectionStepLimit<S>
  {
    return system_.section_step_limit();
  }
  // Q' = J Q has J's modes in every column, so the step's stability bound is the system's.
  const Eigen::VectorXcd& reference_spectrum() const
    requires HasReferenceSpectrum<S>
  {
    return system_.reference_spectrum();
  }

  // y from x and Q (n × k), and back; Q is stored transposed for HasTransposedJacobianProduct.
  static constexpr bool transposed = HasTransposedJacobianProduct<S>;
  State pack(const State& x, const Matrix& q) const {
    State y(dimension());
    y.head(n_) = x;
    set_tangent_part(y, q);
    return y;
  }
  void set_tangent_part(State& y, const Matrix& q) const {
    if constexpr (transposed) Eigen::Map<Matrix>(y.data() + n_, k_, n_) = q.transpose();
    else Eigen::Map<Matrix>(y.data() + n_, n_, k_) = q;
  }
  State state_part(const State& y) const { return y.head(n_); }
  Matrix tangent_part(const State& y) const {
    if constexpr (transposed) return Eigen::Map<const Matrix>(y.data() + n_, k_, n_).transpose();
    else return Eigen::Map<const Matrix>(y.data() + n_, n_, k_);
  }
  // Tangent vector c of y, or of dy/dt, in place: contiguous, or strided by k in the
  // transposed layout (a Map of compile-time stride 1 in the first case, so that the
  // untransposed arithmetic vectorises as before).
  using VectorView = std::conditional_t<transposed, Eigen::Map<State, 0, Eigen::InnerStride<>>, Eigen::Map<State>>;
  using ConstVectorView =
      std::conditional_t<transposed, Eigen::Map<const State, 0, Eigen::InnerStride<>>, Eigen::Map<const State>>;
  VectorView vector(double* y, Eigen::Index c) const { return view<VectorView>(y, c); }
  ConstVectorView vector(const double* y, Eigen::Index c) const { return view<ConstVectorView>(y, c); }

 private:
  template <class View, class Pointer>
  View view(Pointer y, Eigen::Index c) const {
    if constexpr (transposed) return View(y + n_ + c, n_, Eigen::InnerStride<>(k_));
    else return View(y + n_ + c * n_, n_);
  }

  S system_;
  Eigen::Index n_;
  Eigen::Index k_;
  double fd_scale_;
  mutable State x_;
  mutable State f_;
  mutable State column_;
  mutable State jv_;
  mutable Matrix j_;
  mutable DirectionalWorkspace work_;
};

// The settings that integrate a TangentSystem: its tangent block's place and layout, for the
// column-relative error measure (IntegratorSettings::tangent_offset) and
// settings.tangent_tolerance.
template <System S>
IntegratorSettings tangent_settings(IntegratorSettings settings, const TangentSystem<S>& tangent) {
  settings.tangent_offset = tangent.base_dimension();
  settings.tangent_count = tangent.tangent_count();
  settings.tangent_transposed = TangentSystem<S>::transposed;
  return settings;
}

}  // namespace tether::analysis
