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
#include <Eigen/Core>
#include <concepts>
#include <string>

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

// A large sparse system may also give J·V for a block of k directions without forming J
// (the full tether model: O(n k) instead of O(n² k)); the tangent dynamics then use it.
template <class S>
concept HasJacobianProduct = System<S> && requires(const S& s, const State& x, double t, const Matrix& v,
                                                   Eigen::Map<Matrix> jv) {
  s.jacobian_product(x, t, v, jv);
};

template <class S>
concept HasSection = System<S> && requires(const S& s, const State& x, double t) {
  { s.section(x, t) } -> std::convertible_to<double>;
};

// A system may declare states outside its domain of validity (for example an altitude
// below the atmosphere model's range). The integrator calls this after every accepted
// step and stops with the returned message; an empty string means the state is valid.
template <class S>
concept HasStateCheck = System<S> && requires(const S& s, const State& x, double t) {
  { s.check_state(x, t) } -> std::convertible_to<std::string>;
};

}  // namespace tether
