#pragma once
// Fast chaos indicators of any tether::System, from one run of its tangent flow: MEGNO, FLI,
// SALI and the finite-time largest Lyapunov exponent.
//
// The trajectory x is integrated with two tangent vectors δ, δ2 (TangentSystem: the system's
// exact Jacobian product where it has one) and two scalars z, w, with s = t − t_start:
//     z' = s (δ·δ')/(δ·δ),    w' = 2 z / s   (w' = 0 at s = 0, where z = O(s²)).
// Then, following Cincotta & Simó (2000, A&AS 147, 205) and Cincotta, Giordano & Simó (2003,
// Physica D 182, 151):
//     Y(t)   = (2/t) ∫0^t s (δ·δ')/(δ·δ) ds = 2 z / t          MEGNO, instantaneous
//     ⟨Y⟩(t) = (1/t) ∫0^t Y(s) ds            = w / t            MEGNO, running mean
// ⟨Y⟩ tends to 2 on quasi-periodic motion (tangent vectors grow linearly), to 0 on a stable
// periodic orbit or an isochronous one (they stay bounded), and grows as λ1 t/2 on chaotic
// motion (they grow as e^(λ1 t)); on an attracting fixed point (λ1 < 0) it falls as λ1 t/2.
// Because (δ·δ')/(δ·δ) does not depend on |δ|, the tangent vectors can be rescaled at will:
// every `renormalisation_interval` τ both are set to unit length (never orthogonalised), and
// ln|δ| is accumulated, giving
//     FLI(t) = max over block ends t_b ≤ t of ln|δ(t_b)|, |δ(0)| = 1
//              (Froeschlé, Lega & Gonczi 1997, CeMDA 67, 41; the single-vector form of
//              Froeschlé & Lega 2000; sampled at the block ends, not at every step)
//     λ1(t)  = ln|δ(t)| / t                         the finite-time largest exponent [1/time]
//     SALI(t) = min(|δ̂ + δ̂2|, |δ̂ − δ̂2|)            at the block ends
//              (Skokos 2001, J. Phys. A 34, 10029): it fluctuates away from 0 on regular
//              orbits of a Hamiltonian system with two or more degrees of freedom, and on
//              chaotic ones falls as e^(−(λ1 − λ2) t) to round-off (Skokos et al. 2004,
//              J. Phys. A 37, 6269). It is NaN for a one-dimensional system.
// The norm is the Euclidean norm of the state's components. MEGNO's limits, SALI's and λ1
// do not depend on that choice; FLI's value does (by a bounded amount), so compare FLIs only
// between runs of one system. The starting vectors are the first two columns of lyapunov.hpp's
// generic orthonormal matrix, the same for every run.
//
// At the switches of a non-smooth system (the full tether model) δ and δ2 jump by the saltation
// matrix (tangent.hpp), and z by s ln(|δ⁺|/|δ⁻|), so that the indicators are those of the true
// tangent flow.
//
// Cost: one RHS call and one tangent product of two columns per stage, as a two-exponent
// lyapunov_spectrum; step-size control sees x, both vectors and z, w (tangent.hpp says why).
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/status.hpp"
#include "tether/analysis/tangent.hpp"
#include "tether/integrator.hpp"
#include "tether/system.hpp"

namespace tether::analysis {

// Hears (t, x) of the trajectory after each accepted step of the indicator run (steps past
// a block's end are reported at the block's end), e.g. to record observables along the way.
using StepObserver = std::function<void(double t, const State& x)>;

struct ChaosOptions {
  double transient_time = 0.0;            // trajectory only, before the indicators start [time]
  double total_time = 1000.0;             // indicator time T [time]; N = floor(T/τ) blocks
  double renormalisation_interval = 1.0;  // τ: the tangent vectors are rescaled every τ [time]
  long history_stride = 1;                // history row every this many blocks (and the last)
  double fd_scale = 1.0;                  // finite-difference scale (systems without a Jacobian)
  ProgressCallback progress;              // hears the time after each step, transient included
  StepObserver observer;                  // see StepObserver; empty: none
};

struct ChaosResult {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  double megno = nan;          // ⟨Y⟩(T)
  double megno_instant = nan;  // Y(T)
  double fli = nan;            // FLI(T)
  double sali = nan;           // SALI(T); NaN for a one-dimensional system
  double lyapunov = nan;       // λ1(T) = ln|δ(T)|/T [1/time]
  Eigen::VectorXd history_time;  // indicator time at each recorded block [time]
  Matrix history;                // rows = recorded blocks; columns: Y, ⟨Y⟩, FLI, SALI, λ1
  long blocks = 0;               // renormalisation blocks completed
  State final_state;             // trajectory state at final_time
  double final_time = nan;
  Status status = Status::ok;
  std::string message;
  WorkCounters work;  // the transient's integration, then the indicator run's
};

namespace detail {

// y = [x; δ; δ2; z; w]: the tangent system (k = 2, or 1 for n = 1) plus MEGNO's integrals.
template <System S>
class MegnoSystem {
 public:
  MegnoSystem(const S& system, double fd_scale, double t_start)
      : tangent_(system, std::min<Eigen::Index>(2, system.dimension()), fd_scale),
        m_(tangent_.dimension()), t_start_(t_start) {}

  Eigen::Index dimension() const { return m_ + 2; }
  const TangentSystem<S>& tangent() const { return tangent_; }
  // The tangent flow's modes (MEGNO's two integrals add none that bound a step).
  const Eigen::VectorXcd& reference_spectrum() const
    requires HasReferenceSpectrum<S>
  {
    return tangent_.reference_spectrum();
  }

  void operator()(const State& y, State& dydt, double t) const {
    dydt.resize(m_ + 2);
    tangent_.evaluate(y.head(m_), dydt.head(m_), t);
    const typename TangentSystem<S>::ConstVectorView delta = tangent_.vector(y.data(), 0);
    const double s = t - t_start_;
    dydt[m_] = s * delta.dot(tangent_.vector(dydt.data(), 0)) / delta.squaredNorm();
    dydt[m_ + 1] = s > 0.0 ? 2.0 * y[m_] / s : 0.0;
  }

  // The tangent flow's saltation at a switch (tangent.hpp); δ's jump adds s ln(|δ⁺|/|δ⁻|) to
  // z, the integral of s d(ln|δ|)/ds.
  std::vector<bool> switch_sides(const State& y) const
    requires HasSwitches<S>
  {
    return tangent_.switch_sides(y);
  }
  void jump(const State& before, double t_before, const State& after, double t_after, Eigen::Ref<State> y) const
    requires HasSwitches<S>
  {
    const double length = tangent_.vector(y.data(), 0).norm();
    tangent_.jump(before, t_before, after, t_after, y);
    y[m_] += (t_after - t_start_) * std::log(tangent_.vector(y.data(), 0).norm() / length);
  }

 private:
  TangentSystem<S> tangent_;
  Eigen::Index m_;
  double t_start_;
};

}  // namespace detail

// MEGNO, FLI, SALI and the finite-time λ1 from (x0, t0) (see the header comment).
template <System S>
ChaosResult chaos_indicators(const S& sys, const State& x0, double t0, const IntegratorSettings& settings,
                             const ChaosOptions& options = {}) {
  ChaosResult result;
  const Eigen::Index n = sys.dimension();
  if (std::string m = detail::check_run(x0, n, options); !m.empty()) return detail::rejected(result, std::move(m));
  const double tau = options.renormalisation_interval;
  const long blocks = detail::block_count(options.total_time, tau);

  State x = x0;
  double t = t0;
  if (!detail::run_transient(sys, x, t, options.transient_time, settings, result, options.progress)) return result;

  const detail::MegnoSystem<S> megno(sys, options.fd_scale, t);
  const TangentSystem<S>& tangent = megno.tangent();
  const Eigen::Index k = tangent.tangent_count();
  const Eigen::Index m = tangent.dimension();
  DenseIntegrator<detail::MegnoSystem<S>> integrator(megno, tangent_settings(settings, tangent));
  State y = State::Zero(m + 2);
  y.head(m) = tangent.pack(x, detail::generic_orthonormal(n, k));

  const double t_start = t;
  double log_growth = 0.0;  // ln|δ| accumulated over the blocks
  double fli = -std::numeric_limits<double>::infinity();
  std::vector<double> history_time;
  std::vector<Eigen::Matrix<double, 1, 5>> history;
  State observed(n);
  try {
    for (long b = 0; b < blocks; ++b) {
      const double t_begin = t_start + static_cast<double>(b) * tau;
      const double t_end = t_start + static_cast<double>(b + 1) * tau;
      integrator.restart(y, t_begin);
      while (integrator.current_time() < t_end) {
        integrator.step();
        if (options.progress) options.progress(integrator.current_time());
        if (options.observer) {
          if (integrator.current_time() <= t_end) {
            observed = integrator.current_state().head(n);
            options.observer(integrator.current_time(), observed);
          } else {
            integrator.state_at(t_end, y);
            observed = y.head(n);
            options.observer(t_end, observed);
          }
        }
      }
      integrator.state_at(t_end, y);
      using View = typename TangentSystem<S>::VectorView;
      const View first = tangent.vector(y.data(), 0), last = tangent.vector(y.data(), k - 1);
      const double norm = first.norm();
      if (!(norm > 0.0) || !std::isfinite(norm) || !(last.norm() > 0.0) || !std::isfinite(last.norm())) {
        result.status = Status::not_converged;
        result.message = "a tangent vector's length became " + detail::number(norm) + " at t = " +
                         detail::number(t_end) + "; shorten renormalisation_interval";
        break;
      }
      log_growth += std::log(norm);
      for (Eigen::Index c = 0; c < k; ++c) tangent.vector(y.data(), c).normalize();
      fli = std::max(fli, log_growth);
      const double elapsed = t_end - t_start;
      result.megno_instant = 2.0 * y[m] / elapsed;
      result.megno = y[m + 1] / elapsed;
      result.fli = fli;
      result.lyapunov = log_growth / elapsed;
      if (k == 2) result.sali = std::min((first + last).norm(), (first - last).norm());
      result.blocks = b + 1;
      t = t_end;
      if (result.blocks % options.history_stride == 0 || result.blocks == blocks) {
        history_time.push_back(elapsed);
        history.emplace_back(result.megno_instant, result.megno, result.fli, result.sali, result.lyapunov);
      }
    }
  } catch (const IntegrationError& e) {
    detail::mark_integration_failed(result, e.what());
  }
  result.work += integrator.counters();
  result.final_state = y.head(n);
  result.final_time = t;
  result.history_time = Eigen::Map<const Eigen::VectorXd>(history_time.data(), static_cast<Eigen::Index>(history_time.size()));
  result.history.resize(static_cast<Eigen::Index>(history.size()), 5);
  for (std::size_t i = 0; i < history.size(); ++i) result.history.row(static_cast<Eigen::Index>(i)) = history[i];
  if (result.status == Status::ok) {
    result.message = std::to_string(result.blocks) + " blocks of " + detail::number(tau) + " time units";
  }
  return result;
}

}  // namespace tether::analysis
