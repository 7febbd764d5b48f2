#pragma once
// The one interface every dynamical system in tether satisfies (architecture.md).
//
// A system is a small const value type, callable the Odeint way:
//     void operator()(const State& x, State& dxdt, double t) const;
// with `dimension()` giving the state size. Analysis algorithms (analysis/) take any
// type satisfying `System`; they use `jacobian(x, t)` when the type provides one
// (`HasJacobian`) and a finite-difference tangent otherwise, and `section(x, t)` when
// the type has a natural Poincaré section (`HasSection`, perigee passage for the
// tether models): a smooth scalar whose upward zero crossings are the section events.
//
// The contract, for anyone writing a system:
//
// - Sizes. `x` has dimension() components and `dxdt` arrives already sized dimension():
//   write every component, and never resize it (the call must not allocate; it is the hot
//   path). Its previous contents are unspecified, not zero. dimension() is fixed for the
//   object's lifetime.
// - A pure function of (x, t). Integrators, the tangent wrappers and the finite
//   differences call the system at trial states and times, out of order, several times per
//   step (Dormand-Prince: 6; a finite-difference Jacobian: 2n more), and rejected steps are
//   thrown away. The result must depend on (x, t) and the object's parameters only.
// - Copied by value. Every integrator, TangentSystem and two-trajectory pair holds its own
//   copy (`S system_`), made when the algorithm starts, so S must be copyable and cheap
//   enough to copy once per run. State kept inside the object does not survive: a counter
//   in a `mutable` member counts one copy's calls and never adds up in the caller's object.
//   To observe calls, hold a pointer or reference to something outside (an atomic for
//   threads); parameters changed after the call has started are not seen.
// - Concurrency. An algorithm calls only const members. Algorithms running on different
//   threads may share one system object (each copies it, and some also call the original
//   directly, e.g. Newton's residual), so const members must be safe to call concurrently:
//   no unsynchronised `mutable` scratch. tether's models keep none; a system that needs
//   scratch should give each thread its own object, as the sweep driver does (one model
//   copy per grid point). One integrator, and one result, belongs to one thread.
// - Failure. Throwing std::domain_error from the call stops the integration like a failed
//   step: the integrator turns it into IntegrationError at the current time, and analysis
//   results report Status::integration_failed with its message. Prefer check_state for a
//   state outside the model's validity (below): it is checked on accepted steps only.
//
// What each optional part changes:
// - jacobian(x, t) -> Matrix (HasJacobian): n×n, ∂f/∂x at (x, t). Used by the tangent flow
//   (Lyapunov spectra, periodic-orbit monodromies) and by equilibria's Newton and
//   linearisation instead of central differences of step ε^(1/3) max(|x_i|, scale)
//   (analysis/jacobian.hpp): exact rather than O(h²) and cheaper for large n. It must agree
//   with the operator (the tests check each model's against finite differences).
// - jacobian_product(x, t, V, JV) (HasJacobianProduct): JV = ∂f/∂x V for an n×k block V
//   without forming J; JV arrives sized n×k. The tangent flow prefers it to jacobian, so a
//   large sparse system (the full model: O(n k)) pays only for the directions it carries.
// - transposed_jacobian_product(x, t, Vᵀ, (JV)ᵀ) (HasTransposedJacobianProduct): the same on
//   k×n blocks, each state component's k values contiguous. The tangent flow then keeps Qᵀ in
//   its state (analysis/tangent.hpp), so a system whose product works across the directions
//   (the full model's block products) needs no transposes per call. Input and output do not
//   overlap.
// - section(x, t) -> double (HasSection): the overloads that take no section argument
//   (poincare_section, orbit_diagram, periodic_orbit, continue_periodic_orbit) use its
//   upward zero crossings, refined by Brent's method on the dense output. It must be smooth
//   along trajectories; its sign change is the event. Without it those overloads do not
//   compile, and a hyperplane or callable must be passed where the algorithm accepts one.
// - section_step_limit() -> double, > 0, in the system's time unit (HasSectionStepLimit): a
//   step no longer than this cannot hold two zeros of section(x, t), so the sign test sees
//   every crossing. Wherever the system's own section is scanned (the overloads above, or
//   system_section passed explicitly) IntegratorSettings::max_step is bounded by it (the
//   tether models' perigee passage: without it an L-stable method at rest stepped over whole
//   orbits).
// - reference_spectrum() -> const Eigen::VectorXcd& (HasReferenceSpectrum): the eigenvalues
//   of ∂f/∂x at the system's reference state (the full model: the taut tether hanging along
//   the local vertical). Its stiff damped modes bound an explicit method's step by stability,
//   and DenseIntegrator caps max_step there (stability_step_limit, integrator.hpp) unless
//   IntegratorSettings::stability_limit is off: the step the error control would otherwise
//   find by trial (one rejection per four accepted steps on the full model). Computed once per
//   object (and its copies), and safe to call from several threads.
// - check_state(x, t) -> std::string (HasStateCheck): called after every accepted step,
//   not at trial stages; a non-empty message stops the integration with IntegrationError
//   (the tether models: a node below 100 km, the floor of the atmosphere model). Without
//   it only a non-finite state stops a run.
// - switches(x) (HasSwitches): the switching functions of a non-smooth RHS. With them the
//   tangent flow (TangentSystem) has state jumps (HasStateJumps): DenseIntegrator ends a step
//   where a switch changes side and applies the saltation matrix there.
#include <Eigen/Core>
#include <concepts>
#include <string>
#include <vector>

namespace tether {

using State = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;

template <class S>
concept System = requires(const S& s, const State& x, State& dxdt, double t) {
  { s.dimension() } -> std::convertible_to<Eigen::Index>;
  s(x, dxdt, t);
};

template <class S>
concept HasJacobian = System<S> && requires(const S& s, const State& x, double t) {
  { s.jacobian(x, t) } -> std::convertible_to<Matrix>;
};

// A system may solve (a I − J(x)) y = b itself, in its Jacobian's own structure, for the
// Rosenbrock method's W = I/(γh) − J (rosenbrock.hpp): S::ShiftedSolver linearises once per
// step, factorises once per trial shift a, and solves in place. linearise returns false where
// the structure does not apply (then the method factorises jacobian(x, t) itself), and so does
// factorise where it would not be accurate (a nearly singular pivot).
template <class S>
concept HasShiftedSolver = HasJacobian<S> && requires(typename S::ShiftedSolver solver, const S& s, const State& x,
                                                      double t, double a, State& b) {
  { solver.linearise(s, x, t) } -> std::same_as<bool>;
  { solver.factorise(a) } -> std::same_as<bool>;
  solver.solve(b);
};

// The solver of a wrapper that points to its model M as `model` (the sweeps' Interruptible):
// M's own, linearised on *wrapper.model. Empty where M has none, and then the wrapper has none
// either (HasShiftedSolver is false for it).
template <class Wrapper, class M>
struct ForwardedShiftedSolver {};
template <class Wrapper, HasShiftedSolver M>
struct ForwardedShiftedSolver<Wrapper, M> : M::ShiftedSolver {
  bool linearise(const Wrapper& w, const State& x, double t) { return M::ShiftedSolver::linearise(*w.model, x, t); }
};

// A large sparse system may also give J·V for a block of k directions without forming J
// (the full tether model: O(n k) instead of O(n² k)); the tangent dynamics then use it.
template <class S>
concept HasJacobianProduct = System<S> && requires(const S& s, const State& x, double t, const Matrix& v,
                                                   Eigen::Map<Matrix> jv) {
  s.jacobian_product(x, t, v, jv);
};

template <class S>
concept HasTransposedJacobianProduct = System<S> && requires(const S& s, const State& x, double t,
                                                             Eigen::Map<const Matrix> vt, Eigen::Map<Matrix> jvt) {
  s.transposed_jacobian_product(x, t, vt, jvt);
};

template <class S>
concept HasSection = System<S> && requires(const S& s, const State& x, double t) {
  { s.section(x, t) } -> std::convertible_to<double>;
};

template <class S>
concept HasSectionStepLimit = HasSection<S> && requires(const S& s) {
  { s.section_step_limit() } -> std::convertible_to<double>;
};

template <class S>
concept HasReferenceSpectrum = System<S> && requires(const S& s) {
  { s.reference_spectrum() } -> std::convertible_to<const Eigen::VectorXcd&>;
};

// A system may declare states outside its domain of validity (for example an altitude
// below the atmosphere model's range). The integrator calls this after every accepted
// step and stops with the returned message; an empty string means the state is valid.
template <class S>
concept HasStateCheck = System<S> && requires(const S& s, const State& x, double t) {
  { s.check_state(x, t) } -> std::convertible_to<std::string>;
};

// A non-smooth system may list its switching functions at x: elements with a double `value`
// whose sign changes where the RHS changes branch (a kink or a jump), so that event-aware
// code can locate the switches as roots (the full tether model: forces::Switch). The list has
// the same length and order at every x, and each value's sign must be the RHS's own branch
// test, computed the same way (a value x − a − w against a test x > a + w can disagree by
// rounding at the switch, and the jump there is then lost).
template <class S>
concept HasSwitches = System<S> && requires(const S& s, const State& x) {
  { s.switches(x).front().value } -> std::convertible_to<double>;
};

// A system whose state jumps where a switch changes side (the tangent flow of a system with
// switches: its saltation matrix, analysis/tangent.hpp). switch_sides(y) gives each switch's
// side, value > 0; jump(before, t_before, after, t_after, y) applies the jump to y, a state at
// the switch, from the states just before and just after it. DenseIntegrator ends a step at
// the first change of side and continues from the jumped state.
template <class S>
concept HasStateJumps = System<S> && requires(const S& s, const State& y, Eigen::Ref<State> out, double t) {
  { s.switch_sides(y) } -> std::convertible_to<std::vector<bool>>;
  s.jump(y, t, y, t, out);
};

}  // namespace tether
