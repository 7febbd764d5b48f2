#pragma once
// Lyapunov exponents of any tether::System.
//
// Spectrum (Benettin, Galgani, Giorgilli & Strelcyn 1980; Shimada & Nagashima 1979): the
// variational equations Q' = J(x) Q (TangentSystem) are integrated with the trajectory
// for blocks of length τ (`renormalisation_interval`); after each block Q = Q̃R by
// Householder QR with the signs fixed so that diag R > 0, Q̃ replaces Q, and
//     λ_j ≈ (1/(Nτ)) Σ_b ln R_jj^(b)                                     [1/time unit]
// Choose τ so that the tangent vectors neither overflow nor lose their independence within
// a block: exp((λ1 − λk) τ) ≪ 1/ε.
//
// Largest exponent, two trajectories (Benettin, Galgani & Strelcyn 1976): a companion
// trajectory starts at distance d0; after each block its separation d is measured,
//     λ1 ≈ (1/(Nτ)) Σ_b ln(d_b/d0),
// and the companion is pulled back to distance d0 along the current separation. Both
// trajectories are integrated as one stacked system so that they share the step sequence
// and their truncation errors largely cancel in the difference. d0 must be small enough
// that the separation stays linear (d0 e^(λ1 τ) ≪ attractor size) and large enough that
// integration error (≈ rtol·|x|) is small compared to it.
//
// Non-smooth systems (a slack/taut tether: the tension_only reduced spring, the full model's
// P = 0 when η ≤ 1 or P < 0): the Jacobian jumps at the switches, and the full model's RHS
// jumps too where a stretching segment becomes taut (the damping term) and at the shadow's
// edge. The tangent flow uses the Jacobian of the branch active at x, and for a system that
// declares its switches (HasSwitches: the full model) the saltation matrix at every switch
// (tangent.hpp), located on the dense output. Without it the full model's λ1 at e = 0.3625,
// where segments snap taut 780-910 times an orbit, moved tenfold with the tolerance (1.0e-3 1/s
// at 1e-8); with it, 5.5-7.0e-3 at 1e-8 to 1e-10, as two trajectories give (README,
// "Switches: saltation"). The reduced spring's RHS is continuous, so its saltation is the
// identity. The two-trajectory method sees the true non-smooth flow and is the cross-check;
// its d0 must be small enough for the snaps to stay linear (1e-6 for the full model).
//
// Units: exponents are per unit of the system's time (1/s for the tether models). For
// "per orbit", multiply exponents, errors and history by the orbital period.
//
// Error estimate (batch means): the N blocks are grouped into 40 consecutive batches (or N
// batches of one block if N < 40). The batch means of the local exponents ln R_jj/τ over the
// last quarter of the batches give a standard deviation s_j; the reported error is
// s_j/sqrt(number of batches). Why: the estimate is the mean of the batch means; if the
// batches are long compared with the correlation time of the local exponents, they are
// roughly independent and the standard error of their mean is s/sqrt(M). The variance is
// taken from the last quarter only because early batches still carry the transient in
// which Q aligns with the Lyapunov vectors and would inflate s. Caveat: for a zero
// exponent, or on a regular orbit, the local exponents telescope and the true error decays
// like 1/T, so this estimate (∝ 1/sqrt(T)) is then conservative. Fewer than 8 batches
// give NaN errors.
#include <Eigen/Core>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "tether/analysis/status.hpp"
#include "tether/analysis/tangent.hpp"
#include "tether/integrator.hpp"
#include "tether/system.hpp"

namespace tether::analysis {

struct LyapunovOptions {
  Eigen::Index count = 0;                // number of exponents k; 0 means the full spectrum (k = n)
  double transient_time = 0.0;           // trajectory-only integration before averaging starts [time]
  double total_time = 1000.0;            // averaging time [time]; N = floor(total/interval) blocks
  double renormalisation_interval = 1.0; // τ [time]
  long history_stride = 1;               // record the running estimate every this many blocks (and the last)
  double tolerance = std::numeric_limits<double>::infinity();  // not_converged if an error estimate exceeds it
  double fd_scale = 1.0;                 // finite-difference scale of jacobian.hpp (systems without jacobian)
  ProgressCallback progress;             // hears the time after each step, transient included
};

struct TwoTrajectoryOptions {
  double transient_time = 0.0;
  double total_time = 1000.0;
  double renormalisation_interval = 1.0;
  long history_stride = 1;
  double tolerance = std::numeric_limits<double>::infinity();
  double relative_separation = 1e-8;  // d0 = relative_separation·‖x‖ (‖x‖ after the transient; 1 if x = 0)
  double absolute_separation = 0.0;   // if > 0, d0 = absolute_separation instead [state units]
  ProgressCallback progress;          // hears the time after each step, transient included
};

struct LyapunovResult {
  Eigen::VectorXd exponents;     // λ_1 >= ... >= λ_k [1/time]
  Eigen::VectorXd errors;        // batch-means standard error per exponent [1/time]
  Eigen::VectorXd history_time;  // averaging time at each recorded block [time]
  Matrix history;                // running estimates, rows = recorded blocks, columns = exponents
  long blocks = 0;               // renormalisation blocks completed
  State final_state;             // trajectory state at final_time
  double final_time = std::numeric_limits<double>::quiet_NaN();
  Status status = Status::ok;
  std::string message;
  // Of every integration: the trajectory's over the transient, then the augmented system's
  // (trajectory with tangent vectors, or the pair of trajectories), whose RHS calls each
  // cost one call of the system and, for the spectrum, a tangent product.
  WorkCounters work;
};

namespace detail {

// n×k matrix with orthonormal columns in general position: QR of a fixed pseudo-random
// matrix. Unit vectors e_j would be a bad start, because they can span invariant subspaces
// (for a triangular A, e_1 is an eigenvector and would never see the largest exponent).
// The raw 64-bit Mersenne twister output is specified by the standard, so the start, and
// every result, is the same on every platform and thread count.
inline Matrix generic_orthonormal(Eigen::Index n, Eigen::Index k) {
  std::mt19937_64 engine(20240611u);
  Matrix m(n, k);
  for (Eigen::Index c = 0; c < k; ++c) {
    for (Eigen::Index r = 0; r < n; ++r) {
      m(r, c) = 2.0 * static_cast<double>(engine() >> 11) * 0x1.0p-53 - 1.0;
    }
  }
  const Eigen::HouseholderQR<Matrix> qr(m);
  Matrix q = qr.householderQ() * Matrix::Identity(n, k);
  return q;
}

// Integrates to t_end and leaves the interpolated state there in `out`; `progress`, if set,
// hears the time after every step.
template <System S>
void advance_to(DenseIntegrator<S>& integrator, double t_end, State& out, const ProgressCallback& progress = {}) {
  while (integrator.current_time() < t_end) {
    integrator.step();
    if (progress) progress(integrator.current_time());
  }
  integrator.state_at(t_end, out);
}

// Accumulates the log growth factors of each block: running sums, history, batch means.
class BlockRecorder {
 public:
  static constexpr long batch_target = 40;

  BlockRecorder(long blocks, Eigen::Index k, double tau, long stride)
      : blocks_(blocks), tau_(tau), stride_(stride),
        batch_length_(std::max(1L, blocks / batch_target)),
        batch_count_(blocks / batch_length_),
        sum_(Eigen::VectorXd::Zero(k)),
        batch_sums_(Matrix::Zero(batch_count_, k)) {}

  void add(const Eigen::VectorXd& log_growth) {
    sum_ += log_growth;
    const long batch = done_ / batch_length_;
    if (batch < batch_count_) batch_sums_.row(batch) += log_growth.transpose();
    ++done_;
    if (done_ % stride_ == 0 || done_ == blocks_) {
      history_time_.push_back(static_cast<double>(done_) * tau_);
      history_.push_back(sum_ / (static_cast<double>(done_) * tau_));
    }
  }

  long done() const { return done_; }

  void finish(LyapunovResult& r, double tolerance) const {
    const Eigen::Index k = sum_.size();
    r.blocks = done_;
    r.exponents = done_ > 0 ? Eigen::VectorXd(sum_ / (static_cast<double>(done_) * tau_))
                            : Eigen::VectorXd::Constant(k, std::numeric_limits<double>::quiet_NaN());
    r.errors = Eigen::VectorXd::Constant(k, std::numeric_limits<double>::quiet_NaN());
    const long complete = std::min(batch_count_, done_ / batch_length_);
    if (complete >= 8) {
      const long quarter = (complete + 3) / 4;
      const Matrix means = batch_sums_.middleRows(complete - quarter, quarter) / (static_cast<double>(batch_length_) * tau_);
      const Eigen::RowVectorXd mean = means.colwise().mean();
      const Matrix centred = means.rowwise() - mean;
      const Eigen::RowVectorXd variance = centred.colwise().squaredNorm() / static_cast<double>(quarter - 1);
      r.errors = (variance.array().sqrt() / std::sqrt(static_cast<double>(complete))).transpose();
    }
    r.history_time.resize(static_cast<Eigen::Index>(history_time_.size()));
    r.history.resize(static_cast<Eigen::Index>(history_.size()), k);
    for (std::size_t i = 0; i < history_.size(); ++i) {
      r.history_time[static_cast<Eigen::Index>(i)] = history_time_[i];
      r.history.row(static_cast<Eigen::Index>(i)) = history_[i].transpose();
    }
    if (r.status == Status::ok) {
      r.message = std::to_string(done_) + " blocks of " + number(tau_) + " time units";
      if (std::isfinite(tolerance) && !(r.errors.array() <= tolerance).all()) {
        r.status = Status::not_converged;
        r.message += "; an error estimate exceeds tolerance = " + number(tolerance) +
                     (complete < 8 ? " (fewer than 8 batches: no estimate)" : "");
      }
    }
  }

 private:
  long blocks_;
  double tau_;
  long stride_;
  long batch_length_;
  long batch_count_;
  long done_ = 0;
  Eigen::VectorXd sum_;
  Matrix batch_sums_;
  std::vector<double> history_time_;
  std::vector<Eigen::VectorXd> history_;
};

// The checks every renormalised run makes first: the initial state's size and the timing
// options (Lyapunov, two-trajectory and chaos-indicator options alike). Empty when valid.
template <class Options>
std::string check_run(const State& x0, Eigen::Index n, const Options& o) {
  if (std::string m = size_mismatch("initial state", x0.size(), n); !m.empty()) return m;
  const double interval = o.renormalisation_interval;
  if (!(interval > 0.0) || !std::isfinite(interval)) return describe("renormalisation_interval", interval, "(0, inf)");
  if (!(o.total_time >= interval) || !std::isfinite(o.total_time)) {
    return describe("total_time", o.total_time, "[renormalisation_interval, inf)");
  }
  if (!(o.transient_time >= 0.0) || !std::isfinite(o.transient_time)) {
    return describe("transient_time", o.transient_time, "[0, inf)");
  }
  if (o.history_stride < 1) return describe("history_stride", o.history_stride, "[1, inf)");
  return {};
}

inline long block_count(double total_time, double interval) {
  return static_cast<long>(std::floor(total_time / interval * (1.0 + 1e-12)));
}

// Two copies of a system stacked, y = [x; x'], sharing one step sequence.
template <System S>
class PairSystem {
 public:
  explicit PairSystem(const S& system) : system_(system), n_(system.dimension()), x_(n_), f_(n_) {}
  Eigen::Index dimension() const { return 2 * n_; }
  void operator()(const State& y, State& dydt, double t) const {
    dydt.resize(2 * n_);
    for (Eigen::Index half = 0; half < 2; ++half) {
      x_ = y.segment(half * n_, n_);
      system_(x_, f_, t);
      dydt.segment(half * n_, n_) = f_;
    }
  }
  // The two copies' modes are the system's, so is the step's stability bound (integrator.hpp).
  const Eigen::VectorXcd& reference_spectrum() const
    requires HasReferenceSpectrum<S>
  {
    return system_.reference_spectrum();
  }

 private:
  S system_;
  Eigen::Index n_;
  mutable State x_;  // scratch: one instance per integrator (see tangent.hpp)
  mutable State f_;
};

// Integrates only the trajectory over the transient; returns false (and fills r: a result with
// status, message, final_time and work) on failure.
template <System S, class Result>
bool run_transient(const S& sys, State& x, double& t, double duration, const IntegratorSettings& settings,
                   Result& r, const ProgressCallback& progress) {
  if (duration <= 0.0) return true;
  DenseIntegrator<S> integrator(sys, settings);
  try {
    integrator.initialize(x, t);
    State out;
    advance_to(integrator, t + duration, out, progress);
    x = out;
    t += duration;
    r.work += integrator.counters();
    return true;
  } catch (const IntegrationError& e) {
    r.status = Status::integration_failed;
    r.message = std::string("during the transient: ") + e.what();
    r.final_time = e.time();
    r.work += integrator.counters();
    return false;
  }
}

// The renormalised run of the spectrum and of the two-trajectory method: `blocks` blocks of
// length tau from (y, t). After each block renormalise(y, t_end, log_growth) rescales y in
// place and gives the block's log growths to the recorder, or sets result's status and
// returns false to stop. Leaves the work, the final state (y's first n entries) and time in
// result; an IntegrationError ends the run as integration_failed.
template <System S, class Result, class Renormalise>
void run_blocks(DenseIntegrator<S>& integrator, State& y, double t, long blocks, double tau, Eigen::Index n,
                Eigen::Index k, BlockRecorder& recorder, const ProgressCallback& progress, Result& result,
                Renormalise&& renormalise) {
  const double t_start = t;
  Eigen::VectorXd log_growth(k);
  try {
    for (long b = 0; b < blocks; ++b) {
      const double t_begin = t_start + static_cast<double>(b) * tau;
      const double t_end = t_start + static_cast<double>(b + 1) * tau;
      integrator.restart(y, t_begin);
      advance_to(integrator, t_end, y, progress);
      if (!renormalise(y, t_end, log_growth)) break;
      recorder.add(log_growth);
      t = t_end;
    }
  } catch (const IntegrationError& e) {
    mark_integration_failed(result, e.what());
  }
  result.work += integrator.counters();
  result.final_state = y.head(n);
  result.final_time = t;
}

}  // namespace detail

// The k largest Lyapunov exponents from (x0, t0) by the variational equations with QR
// re-orthonormalisation (see the header comment).
template <System S>
LyapunovResult lyapunov_spectrum(const S& sys, const State& x0, double t0, const IntegratorSettings& settings,
                                 const LyapunovOptions& options = {}) {
  LyapunovResult result;
  const Eigen::Index n = sys.dimension();
  const auto invalid = [&](std::string message) { return detail::rejected(result, std::move(message)); };
  if (std::string m = detail::check_run(x0, n, options); !m.empty()) return invalid(std::move(m));
  if (options.count < 0 || options.count > n) {
    return invalid(detail::describe("count", options.count, ("[0, " + std::to_string(n) + "]").c_str()));
  }
  const Eigen::Index k = options.count == 0 ? n : options.count;
  const double tau = options.renormalisation_interval;
  const long blocks = detail::block_count(options.total_time, tau);

  State x = x0;
  double t = t0;
  if (!detail::run_transient(sys, x, t, options.transient_time, settings, result, options.progress)) return result;

  const TangentSystem<S> tangent(sys, k, options.fd_scale);
  DenseIntegrator<TangentSystem<S>> integrator(tangent, tangent_settings(settings, tangent));
  State y = tangent.pack(x, detail::generic_orthonormal(n, k));
  detail::BlockRecorder recorder(blocks, k, tau, options.history_stride);
  detail::run_blocks(integrator, y, t, blocks, tau, n, k, recorder, options.progress, result,
                     [&](State& y_end, double t_end, Eigen::VectorXd& log_growth) {
                       const Eigen::HouseholderQR<Matrix> qr(tangent.tangent_part(y_end));
                       Matrix q = qr.householderQ() * Matrix::Identity(n, k);
                       for (Eigen::Index j = 0; j < k; ++j) {
                         const double r = qr.matrixQR()(j, j);
                         if (!(std::abs(r) > 0.0) || !std::isfinite(r)) {
                           result.status = Status::not_converged;
                           result.message = "tangent vectors became degenerate at t = " + detail::number(t_end) +
                                            " (R(" + std::to_string(j) + "," + std::to_string(j) +
                                            ") = " + detail::number(r) + "); shorten renormalisation_interval";
                           return false;
                         }
                         if (r < 0.0) q.col(j) = -q.col(j);  // sign fix: diag R > 0, so Q varies continuously
                         log_growth[j] = std::log(std::abs(r));
                       }
                       tangent.set_tangent_part(y_end, q);
                       return true;
                     });
  recorder.finish(result, options.tolerance);
  return result;
}

// The largest Lyapunov exponent by two-trajectory renormalisation (see the header comment).
template <System S>
LyapunovResult largest_lyapunov_two_trajectory(const S& sys, const State& x0, double t0,
                                               const IntegratorSettings& settings,
                                               const TwoTrajectoryOptions& options = {}) {
  LyapunovResult result;
  const Eigen::Index n = sys.dimension();
  const auto invalid = [&](std::string message) { return detail::rejected(result, std::move(message)); };
  if (std::string m = detail::check_run(x0, n, options); !m.empty()) return invalid(std::move(m));
  if (options.absolute_separation < 0.0 || !std::isfinite(options.absolute_separation)) {
    return invalid(detail::describe("absolute_separation", options.absolute_separation, "[0, inf)"));
  }
  if (options.absolute_separation == 0.0 && !(options.relative_separation > 0.0 && options.relative_separation < 1.0)) {
    return invalid(detail::describe("relative_separation", options.relative_separation, "(0, 1)"));
  }
  const double tau = options.renormalisation_interval;
  const long blocks = detail::block_count(options.total_time, tau);

  State x = x0;
  double t = t0;
  if (!detail::run_transient(sys, x, t, options.transient_time, settings, result, options.progress)) return result;

  const double norm = x.norm();
  const double d0 = options.absolute_separation > 0.0 ? options.absolute_separation
                                                       : options.relative_separation * (norm > 0.0 ? norm : 1.0);
  const detail::PairSystem<S> pair(sys);
  DenseIntegrator<detail::PairSystem<S>> integrator(pair, settings);
  State y(2 * n);
  y.head(n) = x;
  y.tail(n) = x + d0 * State(detail::generic_orthonormal(n, 1).col(0));
  detail::BlockRecorder recorder(blocks, 1, tau, options.history_stride);
  State separation(n);
  detail::run_blocks(integrator, y, t, blocks, tau, n, 1, recorder, options.progress, result,
                     [&](State& y_end, double t_end, Eigen::VectorXd& log_growth) {
                       separation = y_end.tail(n) - y_end.head(n);
                       const double d = separation.norm();
                       if (!(d > 0.0) || !std::isfinite(d)) {
                         result.status = Status::not_converged;
                         result.message = "trajectory separation became " + detail::number(d) + " at t = " +
                                          detail::number(t_end) + "; change the separation or renormalisation_interval";
                         return false;
                       }
                       log_growth[0] = std::log(d / d0);
                       y_end.tail(n) = y_end.head(n) + (d0 / d) * separation;
                       return true;
                     });
  recorder.finish(result, options.tolerance);
  result.message += "; separation d0 = " + detail::number(d0);
  return result;
}

}  // namespace tether::analysis
