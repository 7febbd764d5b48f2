// `tether bench`: the performance figures of results/BENCHMARKS.md, measured on this machine.
//   - ns per RHS evaluation of the full model (n from the case), ideal and with every
//     perturbation on, and of the reduced model;
//   - wall time and RHS count of the Fig. 4 two-orbit run at the case's tolerance;
//   - the same run with each stepper (dopri5, dop853, lsrk134, rkf78), side by side in this process:
//     CPU time (median of five alternated runs) and RHS calls;
//   - the tangent dynamics of the full model (exact J·V): ns per call with k = 2 and k = n
//     tangent vectors, and their RHS calls over the Fig. 4 run against the flow's (the tangent
//     columns are under the step-size control too, tangent.hpp).
// Each RHS figure is the minimum over many short repetitions, which filters out time
// stolen by other processes (the usual estimator for a deterministic kernel); the wall time
// of the integration is the median of five runs.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <stdexcept>
#include <vector>

#include "commands.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/tangent.hpp"
#include "tether/integrator.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::commands {

namespace {

using Clock = std::chrono::steady_clock;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Best of 40 repetitions of `calls` calls of f, in ns per call.
template <class F>
double best_ns_per_call(F&& f, int calls) {
  double best = INFINITY;
  for (int rep = 0; rep < 40; ++rep) {
    const auto start = Clock::now();
    for (int k = 0; k < calls; ++k) f();
    best = std::min(best, std::chrono::duration<double, std::nano>(Clock::now() - start).count() / calls);
  }
  return best;
}

template <class Model>
double ns_per_rhs(const Model& model, const State& x0, int calls = 20000) {
  State x = x0, dx(x0.size());
  volatile double sink = 0.0;
  return best_ns_per_call([&] {
    x[3] += 1e-12;  // keep the compiler from hoisting the call
    model(x, dx, 0.0);
    sink = sink + dx[4];
  }, calls);
}

// RHS calls of an accepted step with no rejection: Dormand-Prince 5(4), DOP853 (its dense-output
// stages aside) and LSRK(13,4) reuse f at the step's end as the next step's first stage; RKF78
// evaluates all 13 of its stages; RODAS 6 stages and ∂f/∂t.
int rhs_calls_per_step(StepperKind kind) {
  switch (kind) {
    case StepperKind::dopri5: return 6;
    case StepperKind::dop853: return 12;
    case StepperKind::lsrk134: return 13;
    case StepperKind::rkf78: return 13;
    case StepperKind::rodas: return 7;
  }
  return 0;
}

template <class Model>
struct Counted {
  const Model* model;
  long* calls;
  Eigen::Index dimension() const { return model->dimension(); }
  void operator()(const State& x, State& dx, double t) const {
    ++*calls;
    (*model)(x, dx, t);
  }
  const Eigen::VectorXcd& reference_spectrum() const  // so that bench steps as simulate does
    requires HasReferenceSpectrum<Model>
  {
    return model->reference_spectrum();
  }
};

}  // namespace

int bench(int argc, const char* const* argv) {
  cli::CommandLine cl = cli::parse(argc, argv);
  if (cl.help) {
    std::cout << "tether bench [CASE.ini] [--key=value ...]\n"
                 "  Prints ns per RHS evaluation (full model ideal and with all perturbations, reduced model)\n"
                 "  and the wall time of the Fig. 4 two-orbit run (initial.pitch_rate = 5e-5 unless set), and\n"
                 "  that run's CPU time and RHS calls with each stepper, dopri5, dop853, lsrk134 and rkf78, side by side.\n";
    return 0;
  }
  Case c = cl.config;
  if (c.initial.pitch_rate == 0.0) c.initial.pitch_rate = 5e-5;
  Case all = c;
  all.environment = {true, true, true, true};
  Case reduced = c;
  reduced.model.type = ModelType::reduced;

  const FullModel ideal_model = FullModel::from_case(c), all_model = FullModel::from_case(all);
  const ReducedModel reduced_model = ReducedModel::from_case(reduced);
  const double t_ideal = ns_per_rhs(ideal_model, ideal_model.initial_state(0.0, c.initial.pitch_rate));
  const double t_all = ns_per_rhs(all_model, all_model.initial_state(0.0, c.initial.pitch_rate));
  const double t_reduced = ns_per_rhs(reduced_model, reduced_model.initial_state(0.0, c.initial.pitch_rate));

  struct Single {
    const char* name;
    bool Case::Environment::*flag;
  };
  std::vector<std::pair<const char*, double>> singles;
  for (const Single s : {Single{"j2", &Case::Environment::j2}, Single{"drag", &Case::Environment::drag},
                         Single{"solar_pressure", &Case::Environment::solar_pressure},
                         Single{"heating", &Case::Environment::heating}}) {
    Case one = c;
    one.environment.*s.flag = true;
    const FullModel m = FullModel::from_case(one);
    singles.emplace_back(s.name, ns_per_rhs(m, m.initial_state(0.0, c.initial.pitch_rate)));
  }

  std::vector<double> walls;
  long calls = 0;
  for (int rep = 0; rep < 5; ++rep) {
    calls = 0;
    const Counted<FullModel> counted{&ideal_model, &calls};
    const auto start = Clock::now();
    integrate_observed(counted, ideal_model.initial_state(0.0, c.initial.pitch_rate), 0.0, c.output.duration,
                       c.output.interval, integrator_settings(c), [](double, const State&) { return true; });
    walls.push_back(std::chrono::duration<double>(Clock::now() - start).count());
  }
  // The Fig. 4 run with each stepper, alternated so that a slow phase of the machine hits all.
  struct StepperFigures {
    StepperKind kind;
    std::vector<double> cpu;
    long calls = 0;
  };
  std::vector<StepperFigures> steppers = {
      {StepperKind::dopri5, {}}, {StepperKind::dop853, {}}, {StepperKind::lsrk134, {}}, {StepperKind::rkf78, {}}};
  for (int rep = 0; rep < 5; ++rep) {
    for (StepperFigures& f : steppers) {
      IntegratorSettings settings = integrator_settings(c);
      settings.stepper = f.kind;
      settings.handover = false;  // each stepper alone
      f.calls = 0;
      const Counted<FullModel> counted{&ideal_model, &f.calls};
      const double start = cpu_seconds();
      integrate_observed(counted, ideal_model.initial_state(0.0, c.initial.pitch_rate), 0.0, c.output.duration,
                         c.output.interval, settings, [](double, const State&) { return true; });
      f.cpu.push_back(cpu_seconds() - start);
    }
  }
  // Tangent dynamics: k = 2 (the Lyapunov command's common case) and k = n (the spectrum).
  const State x_fig4 = ideal_model.initial_state(0.0, c.initial.pitch_rate);
  const Eigen::Index n = ideal_model.dimension();
  struct TangentFigures {
    Eigen::Index k;
    double ns;
    long calls;
    double duration;
  };
  std::vector<TangentFigures> tangents;
  for (const Eigen::Index k : {Eigen::Index{2}, n}) {
    const analysis::TangentSystem<FullModel> tangent(ideal_model, k);
    const State y0 = tangent.pack(x_fig4, analysis::detail::generic_orthonormal(n, k));
    // The full spectrum costs ~n times more per call: its run is shortened to 1/20 of the case's.
    const double duration = k == n ? c.output.duration / 20.0 : c.output.duration;
    long tangent_calls = 0;
    const Counted<analysis::TangentSystem<FullModel>> counted{&tangent, &tangent_calls};
    const IntegratorSettings settings = analysis::tangent_settings(integrator_settings(c), tangent);
    integrate_observed(counted, y0, 0.0, duration, duration, settings, [](double, const State&) { return true; });
    tangents.push_back({k, ns_per_rhs(tangent, y0, k == n ? 200 : 20000), tangent_calls, duration});
  }
  long flow_short = 0;
  const Counted<FullModel> counted_flow{&ideal_model, &flow_short};
  integrate_observed(counted_flow, x_fig4, 0.0, c.output.duration / 20.0, c.output.duration / 20.0,
                     integrator_settings(c), [](double, const State&) { return true; });

  // The parts of a RODAS step on the full model (rosenbrock.hpp): J, W's factorisation, a solve.
  FullModel::SparseMatrix jacobian = ideal_model.jacobian(x_fig4, 0.0);
  detail::RosenbrockSolver<FullModel::SparseMatrix> solver;
  State rhs = State::Ones(x_fig4.size());
  const double ns_jacobian = best_ns_per_call([&] { jacobian = ideal_model.jacobian(x_fig4, 0.0); }, 200);
  const double shift = 1.0 / (0.25 * 4.0);  // 1/(γh), RODAS's γ = 0.25 and a 4 s step
  const double ns_factorise = best_ns_per_call([&] { solver.factorise(jacobian, shift); }, 200);
  const double ns_solve = best_ns_per_call([&] {
    rhs.setOnes();  // a fresh right-hand side each time, so that repeated solves cannot underflow
    solver.solve(rhs);
  }, 2000);
  // The same in the model's own structure (FullModel::ShiftedSolver), the path RODAS takes.
  FullModel::ShiftedSolver structured;
  if (!structured.linearise(ideal_model, x_fig4, 0.0) || !structured.factorise(shift))
    throw std::logic_error("tether bench: the ideal model's structured solver declined");
  const double ns_linearise = best_ns_per_call([&] { structured.linearise(ideal_model, x_fig4, 0.0); }, 200);
  const double ns_structured_factorise = best_ns_per_call([&] { structured.factorise(shift); }, 200);
  const double ns_structured_solve = best_ns_per_call([&] {
    rhs.setOnes();
    structured.solve(rhs);
  }, 2000);

  std::printf("tether bench (n = %d, rtol = %g, atol = %g, stepper %s)\n", c.model.nodes, c.integrator.rtol,
              c.integrator.atol, c.integrator.stepper.c_str());
  std::printf("  full model RHS, ideal:              %8.1f ns/call\n", t_ideal);
  std::printf("  full model RHS, all perturbations:  %8.1f ns/call  (%.2fx ideal)\n", t_all, t_all / t_ideal);
  for (const auto& [name, t] : singles)
    std::printf("    %-16s alone:                %8.1f ns/call  (%.2fx ideal)\n", name, t, t / t_ideal);
  std::printf("  reduced model RHS:                  %8.1f ns/call\n", t_reduced);
  // The explicit steppers' stability bounds on the full model's stiff axial modes, and the
  // simulated time per RHS call at the bound: what a stability-held run costs.
  std::printf("  stability bound on the full model's reference spectrum (s; s per RHS call at the bound):\n   ");
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134, StepperKind::rkf78}) {
    const double bound = stability_step_limit(kind, ideal_model.reference_spectrum());
    std::printf(" %s %.3f (%.4f)", to_string(kind), bound, bound / rhs_calls_per_step(kind));
  }
  std::printf("\n");
  std::printf("  Fig. 4 run, %.0f s simulated:       %8.3f s wall, %ld RHS calls (%.1f ns/call incl. stepper)\n",
              c.output.duration, median(walls), calls, median(walls) / static_cast<double>(calls) * 1e9);
  const double dopri5_cpu = median(steppers.front().cpu);
  std::printf("    each stepper alone (integrator.handover off):\n");
  for (const StepperFigures& f : steppers) {
    std::printf("    with %-7s                  %8.3f CPU-s (%.2fx dopri5), %ld RHS calls (%.2fx dopri5)\n",
                to_string(f.kind), median(f.cpu), median(f.cpu) / dopri5_cpu, f.calls,
                static_cast<double>(f.calls) / static_cast<double>(steppers.front().calls));
  }
  for (const TangentFigures& f : tangents) {
    const long flow_calls = f.duration == c.output.duration ? calls : flow_short;
    std::printf("  tangent RHS, k = %3ld (exact J·V):   %8.1f ns/call  (%.1fx the ideal RHS); over %.0f s %ld calls, "
                "%.2fx the flow's %ld\n",
                static_cast<long>(f.k), f.ns, f.ns / t_ideal, f.duration, f.calls,
                static_cast<double>(f.calls) / static_cast<double>(flow_calls), flow_calls);
  }
  std::printf("  RODAS step parts, full model (a step: 1 J, 1 factorisation of I/(γh) − J, 6 solves, 7 RHS calls):\n"
              "    in the model's structure:        J's blocks %.1f us, factorisation %.1f us, one solve %.2f us\n"
              "    sparse J and KLU:                J %.1f us, factorisation %.1f us, one solve %.2f us\n",
              ns_linearise / 1e3, ns_structured_factorise / 1e3, ns_structured_solve / 1e3, ns_jacobian / 1e3,
              ns_factorise / 1e3, ns_solve / 1e3);
  return 0;
}

}  // namespace tether::commands
