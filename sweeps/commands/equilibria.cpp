// `tether equilibria`: the equilibria of the case on its circular orbit, their Jacobian
// eigenvalues, stability types and linear periods, optionally over a parameter sweep.
//
// Reduced model: Newton from 2K states (S at rest at pitch (k + ½) 2π/K, at the
// unstretched length and at the vertical static distance); the roots are de-duplicated, so the four
// equilibria are found, not supplied. Full model: the reduced model's equilibria seed the
// static problem of the n-node chain in the rotating frame (full_equilibria.hpp); its
// roots are linearised in 6(n+2) dimensions and every mode is identified.
//
// Sweep: --sweep section.key=FROM:TO:COUNT evaluates COUNT evenly spaced values of any
// real or integer case key (e.g. orbit.perigee_altitude=200e3:1000e3:9, or
// model.nodes=5:40:8 to watch the full model converge). Every row of the output is one
// (sweep point, equilibrium) pair.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "tether/analysis/equilibria.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/constants.hpp"
#include "tether/models/full_equilibria.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"

namespace tether::commands {

namespace {

using analysis::Linearisation;

// One equilibrium, model-independent, as reported.
struct Row {
  double sweep_value = NAN;
  std::string name;
  double pitch = 0, x = 0, y = 0;  // S in o-xyz [rad, m, m]
  double tension = 0;              // at S [N]
  double rate = 0;                 // rotation rate of the frame [rad/s]
  double residual = 0;             // ‖f‖∞ [m/s²]
  Linearisation lin;
  std::vector<ModeShape> modes;    // one per eigenvalue
};

struct Sweep {
  std::string key;
  std::vector<double> values;
};

Sweep parse_sweep(const std::string& text) {
  Sweep s;
  const auto eq = text.find('='), c1 = text.find(':', eq), c2 = text.find(':', c1 + 1);
  if (eq == std::string::npos || c1 == std::string::npos || c2 == std::string::npos)
    throw cli::UsageError("--sweep = " + text + " is not of the form section.key=FROM:TO:COUNT");
  s.key = text.substr(0, eq);
  const KeySpec* k = find_key(s.key);
  if (!k || (k->kind != KeySpec::Kind::real && k->kind != KeySpec::Kind::integer))
    throw CaseError("--sweep key '" + s.key + "' is not a real or integer case key (tether --help lists them)");
  const double from = cli::real_option("--sweep FROM", text.substr(eq + 1, c1 - eq - 1));
  const double to = cli::real_option("--sweep TO", text.substr(c1 + 1, c2 - c1 - 1));
  const long count = static_cast<long>(cli::integer_option("--sweep COUNT", text.substr(c2 + 1), 1, 10000));
  for (long i = 0; i < count; ++i)
    s.values.push_back(count == 1 ? from : from + (to - from) * static_cast<double>(i) / static_cast<double>(count - 1));
  return s;
}

std::string equilibrium_name(double pitch) {
  const double a = std::abs(pitch);
  if (a < constants::pi / 4) return "down";
  if (a > 3 * constants::pi / 4) return "up";
  return pitch > 0 ? "along+" : "along-";
}

int name_rank(const std::string& n) { return n == "down" ? 0 : n == "up" ? 1 : n == "along+" ? 2 : 3; }

// Roots are accepted at 64 times the round-off scale of the residual: the force balances
// close to ε times their largest terms (gravity μ/r² ≈ 9 m/s² against the frame
// acceleration, and the tether stiffness times the position round-off ε l).
analysis::NewtonOptions newton_options(double rounding_scale) {
  analysis::NewtonOptions o;
  o.residual_tolerance = 64.0 * rounding_scale;
  return o;
}

double reduced_rounding_scale(const ReducedModel& m) {
  const ReducedModel::Parameters& p = m.parameters();
  const double r0 = p.orbit.radius(0.0);
  return std::numeric_limits<double>::epsilon() * (p.mu / (r0 * r0) + p.stiffness * p.length);
}

// Mode shapes of the reduced model: the eigenvector's displacement of S along or across the tether.
ModeShape reduced_mode(const State& q, const Eigen::VectorXcd& v) {
  ModeShape m;
  const Eigen::Vector2d e = Eigen::Vector2d(q[0], q[2]).normalized();
  const std::complex<double> a = e.x() * v[0] + e.y() * v[2], b = -e.y() * v[0] + e.x() * v[2];
  const double A = std::norm(a), B = std::norm(b);
  m.axial = A / (A + B);
  m.in_plane = B / (A + B);
  m.sub_fraction = 1.0;
  m.rigidity = 1.0;
  m.kind = A >= B ? ModeKind::longitudinal : ModeKind::pitch;
  return m;
}

std::vector<Row> reduced_rows(const Case& c, int seeds_count, std::string& note) {
  const ReducedModel model = ReducedModel::from_case(c);
  // Two rings of seeds at rest: S at the unstretched length l and at the vertical static
  // distance s0. Each ring alone is near-singular somewhere: at s = l the tension, which
  // supplies the pitch stiffness of the vertical equilibria, vanishes; at s = s0 the
  // tension cancels the along-orbit gravity gradient.
  std::vector<State> seeds;
  for (int k = 0; k < seeds_count; ++k) {
    const double th = (k + 0.5) * 2.0 * constants::pi / seeds_count, l = model.parameters().length;
    State q = State::Zero(model.dimension());
    q[0] = l * std::sin(th);
    q[2] = -l * std::cos(th);
    seeds.push_back(q);
    seeds.push_back(model.initial_state(th, 0.0));
  }
  const analysis::RootsResult roots = analysis::find_equilibria(model, seeds, 0.0, newton_options(reduced_rounding_scale(model)));
  std::ostringstream msg;
  msg << roots.roots.size() << " distinct equilibria from " << roots.seeds << " seeds (" << roots.failed
      << " did not converge)";
  note = msg.str();
  std::vector<Row> rows;
  for (const analysis::Root& r : roots.roots) {
    Row row;
    row.pitch = model.pitch(r.state, 0.0);
    if (row.pitch < -0.75 * constants::pi) row.pitch += 2.0 * constants::pi;  // up: report +π, not −π
    row.name = equilibrium_name(row.pitch);
    row.x = r.state[0];
    row.y = r.state[2];
    row.tension = model.tension(r.state, 0.0) * c.satellites.sub_mass;
    row.rate = model.parameters().orbit.mean_motion();
    row.residual = r.residual;
    row.lin = analysis::linearise(model, r.state, 0.0);
    for (Eigen::Index k = 0; k < row.lin.eigenvalues.size(); ++k)
      row.modes.push_back(reduced_mode(r.state, row.lin.eigenvectors.col(k)));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<Row> full_rows(const Case& c, int seeds_count, std::string& note) {
  if (c.environment.j2 || c.environment.drag || c.environment.solar_pressure || c.environment.heating)
    throw CaseError("environment.* = true: relative equilibria of the full model exist only in the ideal case "
                    "(set environment.j2, drag, solar_pressure and heating to false)");
  Case rc = c;
  rc.model.type = ModelType::reduced;
  rc.model.spring = SpringLaw::two_sided;
  std::string reduced_note;
  const std::vector<Row> seeds_rows = reduced_rows(rc, seeds_count, reduced_note);
  const FullModel model = FullModel::from_case(c);
  const FullStaticProblem problem(model);
  std::vector<State> seeds;
  for (const Row& r : seeds_rows) seeds.push_back(problem.seed(r.pitch, std::hypot(r.x, r.y), model.equilibrium_rate()));
  analysis::NewtonOptions newton = newton_options(problem.rounding_scale());
  analysis::LinearisationOptions linear;
  const auto found = analysis::find_relative_equilibria(problem, seeds, newton, linear);
  std::ostringstream msg;
  msg << found.equilibria.size() << " relative equilibria of the " << model.beads()
      << "-bead chain, seeded from the reduced model's " << seeds_rows.size() << " (" << found.failed
      << " did not converge)";
  note = msg.str();
  std::vector<Row> rows;
  for (const auto& e : found.equilibria) {
    const Eigen::VectorXd P = problem.tensions(e.root.state);
    if (P.minCoeff() < -1e-6) continue;  // a compressed chain is not an equilibrium of the tether
    Row row;
    const State xi = e.system.to_inertial(e.state);
    row.pitch = model.pitch(xi, 0.0);
    if (row.pitch < -0.75 * constants::pi) row.pitch += 2.0 * constants::pi;
    row.name = equilibrium_name(row.pitch);
    const Vec3 rho = model.sub_in_orbital_frame(xi);
    row.x = rho.x();
    row.y = rho.y();
    row.tension = std::max(P[P.size() - 1], 0.0);
    row.rate = e.system.rate();
    // The residual of the true (tension-only) model at the root, through the rotating frame.
    State f(e.state.size());
    e.system(e.state, f, 0.0);
    row.residual = f.lpNorm<Eigen::Infinity>();
    row.lin = e.linearisation;
    for (Eigen::Index k = 0; k < row.lin.eigenvalues.size(); ++k)
      row.modes.push_back(identify_mode(model, e.state, row.lin.eigenvectors.col(k)));
    rows.push_back(std::move(row));
  }
  return rows;
}

// "σ ± ωi" for a conjugate pair, "σ" for a real eigenvalue.
std::string format_eigenvalue(std::complex<double> l, bool pair) {
  char buf[64];
  if (pair) std::snprintf(buf, sizeof buf, "%+.5e ± %.5ei", l.real(), std::abs(l.imag()));
  else std::snprintf(buf, sizeof buf, "%+.5e", l.real());
  return buf;
}

void print_rows(const std::vector<Row>& rows, bool full, bool all_modes, const std::string& sweep_key) {
  for (const Row& r : rows) {
    std::printf("\n");
    if (!sweep_key.empty()) std::printf("%s = %.6g\n", sweep_key.c_str(), r.sweep_value);
    std::printf("%-7s θ = %+.6f rad   x = %+.4f m   y = %+.4f m   tension = %.4f N   %s\n", r.name.c_str(), r.pitch,
                r.x, r.y, r.tension, std::string(analysis::to_string(r.lin.type)).c_str());
    std::printf("        frame rate Ω = %.9e rad/s, residual ‖f‖∞ = %.2e m/s², %d eigenvalues (%d unstable, %d stable, "
                "%d neutral of which %d zero; |Re λ| ≤ %.1e 1/s is neutral)\n",
                r.rate, r.residual, static_cast<int>(r.lin.eigenvalues.size()), r.lin.counts.unstable,
                r.lin.counts.stable, r.lin.counts.neutral, r.lin.counts.zero, r.lin.tolerance);
    std::printf("        %-36s %-24s %5s %14s\n", "eigenvalue λ [1/s]", "mode", "order", "period [s]");
    int shown = 0, hidden_orbit = 0, hidden = 0;
    for (Eigen::Index k = 0; k < r.lin.eigenvalues.size(); ++k) {
      const std::complex<double> l = r.lin.eigenvalues[k];
      if (l.imag() < -r.lin.tolerance) continue;  // one of each conjugate pair
      const ModeShape& m = r.modes[static_cast<std::size_t>(k)];
      if (full && !all_modes && (m.kind == ModeKind::orbit || shown >= 12)) {
        (m.kind == ModeKind::orbit ? hidden_orbit : hidden)++;
        continue;
      }
      ++shown;
      const bool oscillatory = l.imag() > r.lin.tolerance;
      char period[32] = "-";
      if (oscillatory) std::snprintf(period, sizeof period, "%.4f", 2 * constants::pi / l.imag());
      const std::string eig = format_eigenvalue(l, oscillatory);
      std::printf("        %-36s %-24s %5d %14s\n", eig.c_str(), std::string(to_string(m.kind)).c_str(), m.order,
                  period);
    }
    if (hidden_orbit || hidden)
      std::printf("        (%d orbit modes and %d higher modes not shown; --all-modes lists them)\n", hidden_orbit,
                  hidden);
  }
}

void write_rows(const cli::CommandLine& cl, const std::vector<Row>& rows, const std::string& model_name,
                const Sweep& sweep) {
  const Case& c = cl.config;
  ResultFile out(cl.output, cl.force);
  out.write_provenance({cl.text, model_name});
  out.write_parameters(c);
  const std::size_t R = rows.size();
  Eigen::Index D = 0;
  for (const Row& r : rows) D = std::max(D, r.lin.eigenvalues.size());
  std::vector<double> index(R), eig_index(static_cast<std::size_t>(D));
  for (std::size_t i = 0; i < R; ++i) index[i] = static_cast<double>(i);
  for (std::size_t i = 0; i < eig_index.size(); ++i) eig_index[i] = static_cast<double>(i);
  const std::string g = "/equilibria/";
  out.write_coordinate(g + "equilibrium", index, "", "row: one equilibrium (at one sweep point)");
  out.write_coordinate(g + "eigenvalue", eig_index, "",
                       "eigenvalue index: real eigenvalues first (Re descending), then by |Im λ|, +Im first in a pair");
  std::vector<double> pitch, x, y, tension, rate, residual, value;
  std::vector<std::string> name, type;
  Eigen::MatrixXd re = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(R), D, NAN), im = re, period = re,
                  kind = re, order = re;
  for (std::size_t i = 0; i < R; ++i) {
    const Row& r = rows[i];
    pitch.push_back(r.pitch);
    x.push_back(r.x);
    y.push_back(r.y);
    tension.push_back(r.tension);
    rate.push_back(r.rate);
    residual.push_back(r.residual);
    value.push_back(r.sweep_value);
    name.push_back(r.name);
    type.push_back(std::string(analysis::to_string(r.lin.type)));
    for (Eigen::Index k = 0; k < r.lin.eigenvalues.size(); ++k) {
      const auto row = static_cast<Eigen::Index>(i);
      const std::complex<double> l = r.lin.eigenvalues[k];
      re(row, k) = l.real();
      im(row, k) = l.imag();
      if (std::abs(l.imag()) > r.lin.tolerance) period(row, k) = 2 * constants::pi / std::abs(l.imag());
      kind(row, k) = static_cast<double>(r.modes[static_cast<std::size_t>(k)].kind);
      order(row, k) = r.modes[static_cast<std::size_t>(k)].order;
    }
  }
  const std::string dim = g + "equilibrium", edim = g + "eigenvalue";
  out.write_strings(g + "name", name, "equilibrium: down (θ≈0), up (θ≈π), along+ / along- (θ≈±π/2)", dim);
  out.write_vector(g + "pitch", pitch, "rad", "pitch angle θ of S at the equilibrium", dim);
  out.write_vector(g + "x", x, "m", "x of S in the orbital frame o-xyz (against the flight direction)", dim);
  out.write_vector(g + "y", y, "m", "y of S in the orbital frame o-xyz (zenith)", dim);
  out.write_vector(g + "tension", tension, "N", "tether tension at S", dim);
  out.write_vector(g + "rate", rate, "rad/s", "rotation rate Ω of the frame in which the equilibrium is at rest", dim);
  out.write_vector(g + "residual", residual, "m/s^2", "max-norm of the state derivative at the equilibrium", dim);
  out.write_strings(g + "type", type, "stability type from the eigenvalues (centre, saddle, ...)", dim);
  out.write_matrix(g + "eigenvalues_real", re, "1/s", "real part of the Jacobian eigenvalue (growth rate)", dim, edim);
  out.write_matrix(g + "eigenvalues_imag", im, "1/s", "imaginary part of the Jacobian eigenvalue (angular frequency)",
                   dim, edim);
  out.write_matrix(g + "periods", period, "s", "linear period 2π/|Im λ| (NaN for a real eigenvalue)", dim, edim);
  out.write_matrix(g + "mode", kind, "", "mode of the eigenvector (flag_values / flag_meanings)", dim, edim);
  out.set_attribute(g + "mode", "flag_values", "0 1 2 3 4 5");
  out.set_attribute(g + "mode", "flag_meanings",
                    "orbit pitch_libration out_of_plane_libration longitudinal in_plane_string out_of_plane_string");
  out.write_matrix(g + "mode_order", order, "", "1 + sign changes of the mode's dominant displacement along the chain",
                   dim, edim);
  if (!sweep.key.empty()) {
    const KeySpec* k = find_key(sweep.key);
    out.write_vector(g + sweep.key, value, k ? k->unit : "", "swept case key " + sweep.key, dim);
    out.set_attribute("/equilibria", "sweep", sweep.key);
  }
  out.commit();
}

}  // namespace

int equilibria(int argc, const char* const* argv) {
  const std::vector<cli::ExtraFlag> flags = {
      {"sweep", "section.key=FROM:TO:COUNT", true},
      {"seeds", "number K of seed angles around M (default 16)", true},
      {"all-modes", "list every mode of the full model", false},
  };
  const cli::CommandLine cl = cli::parse(argc, argv, flags);
  if (cl.help) {
    std::cout
        << "tether equilibria [CASE.ini] [--section.key=value ...] [--sweep section.key=FROM:TO:COUNT]\n"
           "                  [--seeds K] [--all-modes] [-o FILE.h5] [--force]\n"
           "  Equilibria on the case's circular orbit (orbit.eccentricity = 0), found by Newton from K seeds\n"
           "  around M and de-duplicated; their Jacobian eigenvalues, stability type, modes and linear periods\n"
           "  2π/|Im λ|. model.type=reduced: the two-DOF model (4 states). model.type=full: the n-bead chain's\n"
           "  relative equilibria, linearised in the rotating frame (6(n+2) states, M's orbit included).\n"
           "  --sweep repeats the analysis over COUNT evenly spaced values of one real or integer key, e.g.\n"
           "  --sweep orbit.perigee_altitude=200e3:1000e3:9 or --sweep model.nodes=5:40:8.\n"
           "  Writes /equilibria/{name, pitch, x, y, tension, rate, residual, type, eigenvalues_real,\n"
           "  eigenvalues_imag, periods, mode, mode_order} over the dimensions (equilibrium, eigenvalue),\n"
           "  plus /equilibria/<section.key> with --sweep.\n";
    cli::print_keys(std::cout, Case{});
    return 0;
  }
  Sweep sweep;
  if (cli::has_extra(cl, "sweep")) sweep = parse_sweep(cli::extra_value(cl, "sweep", ""));
  const int seeds =
      static_cast<int>(cli::integer_option("--seeds", cli::extra_value(cl, "seeds", "16"), 4, 1000));
  const bool all_modes = cli::has_extra(cl, "all-modes");
  check_output_path(cl.output, cl.force);

  const bool full = cl.config.model.type == ModelType::full;
  std::vector<double> points = sweep.values;
  if (points.empty()) points.push_back(NAN);
  std::vector<Row> rows;
  for (double p : points) {
    Case c = cl.config;
    if (!sweep.key.empty()) {
      char text[64];
      std::snprintf(text, sizeof text, "%.17g", p);
      set_case_value(c, sweep.key, text);
      validate(c);
    }
    if (c.orbit.eccentricity != 0.0)
      throw CaseError("orbit.eccentricity = " + format_number(c.orbit.eccentricity) +
                      ": equilibria exist on a circular orbit only (allowed: 0)");
    std::string note;
    std::vector<Row> found = full ? full_rows(c, seeds, note) : reduced_rows(c, seeds, note);
    std::stable_sort(found.begin(), found.end(),
                     [](const Row& a, const Row& b) { return name_rank(a.name) < name_rank(b.name); });
    for (Row& r : found) r.sweep_value = p;
    if (!cl.quiet) {
      if (!sweep.key.empty()) std::printf("\n== %s = %.6g: %s\n", sweep.key.c_str(), p, note.c_str());
      else std::printf("tether equilibria: %s model, %s\n", full ? "full" : "reduced", note.c_str());
      print_rows(found, full, all_modes, "");
    }
    rows.insert(rows.end(), found.begin(), found.end());
  }
  write_rows(cl, rows, full ? "full" : "reduced", sweep);
  if (!cl.quiet) std::printf("\n-> %s\n", cl.output.c_str());
  return rows.empty() ? 1 : 0;
}

}  // namespace tether::commands
