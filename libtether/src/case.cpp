#include "tether/case.hpp"

#include <algorithm>
#include <cctype>
#include <cfloat>
#include <cstdio>
#include <cstdlib>
#include <type_traits>

#include "tether/constants.hpp"
#include "tether/kepler.hpp"

namespace tether {

namespace {


// A count (of samples, steps, blocks) in a message: exact while it is small, else 3 digits.
std::string count_text(double n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, n < 1e15 ? "%.0f" : "%.3g", std::floor(n));
  return buf;
}

template <class Section, class T>
KeySpec make_key(const char* section, const char* name, const char* unit, const char* meaning, Section Case::*sec,
                 T Section::*member, KeySpec::Kind kind, double min, double max, bool min_open = false,
                 bool max_open = false) {
  KeySpec k;
  k.section = section;
  k.name = name;
  k.unit = unit;
  k.meaning = meaning;
  k.kind = kind;
  k.min = min;
  k.max = max;
  k.min_open = min_open || std::isinf(min);  // values are finite: an infinite bound is open
  k.max_open = max_open || std::isinf(max);
  k.get = [sec, member](const Case& c) -> std::string {
    const T& v = c.*sec.*member;
    if constexpr (std::is_same_v<T, bool>) return v ? "true" : "false";
    else if constexpr (std::is_same_v<T, int>) return std::to_string(v);
    else if constexpr (std::is_same_v<T, double>) return format_number(v);
    else return v;
  };
  k.assign = [sec, member](Case& c, const std::string& word) {
    T& v = c.*sec.*member;
    if constexpr (std::is_same_v<T, bool>) v = word == "true";
    else if constexpr (std::is_same_v<T, int>) v = static_cast<int>(std::strtod(word.c_str(), nullptr));  // "1e3" too
    else if constexpr (std::is_same_v<T, double>) v = std::strtod(word.c_str(), nullptr);
    else v = word;
  };
  return k;
}

template <class Section>
KeySpec real(const char* section, const char* name, const char* unit, const char* meaning, Section Case::*sec,
             double Section::*member, double min, double max, bool min_open = false, bool max_open = false) {
  return make_key(section, name, unit, meaning, sec, member, KeySpec::Kind::real, min, max, min_open, max_open);
}
template <class Section>
KeySpec integer(const char* section, const char* name, const char* meaning, Section Case::*sec, int Section::*member,
                double min, double max) {
  return make_key(section, name, "-", meaning, sec, member, KeySpec::Kind::integer, min, max);
}
template <class Section>
KeySpec boolean(const char* section, const char* name, const char* meaning, Section Case::*sec,
                bool Section::*member) {
  return make_key(section, name, "-", meaning, sec, member, KeySpec::Kind::boolean, 0, 1);
}
template <class Section>
KeySpec choice(const char* section, const char* name, const char* meaning, Section Case::*sec,
               std::string Section::*member, std::vector<std::string> words) {
  KeySpec k = make_key(section, name, "-", meaning, sec, member, KeySpec::Kind::choice, 0, 0);
  k.choices = std::move(words);
  return k;
}
// Enum-valued choice: the words map to the enum values in order.
template <class Section, class E>
KeySpec enum_choice(const char* section, const char* name, const char* meaning, Section Case::*sec, E Section::*member,
                    std::vector<std::string> words) {
  KeySpec k;
  k.section = section;
  k.name = name;
  k.unit = "-";
  k.meaning = meaning;
  k.kind = KeySpec::Kind::choice;
  k.choices = words;
  k.get = [sec, member, words](const Case& c) { return words.at(static_cast<std::size_t>(c.*sec.*member)); };
  k.assign = [sec, member, words](Case& c, const std::string& w) {
    c.*sec.*member = static_cast<E>(std::find(words.begin(), words.end(), w) - words.begin());
  };
  return k;
}

constexpr double inf = INFINITY;

std::vector<KeySpec> build_keys() {
  using C = Case;
  return {
      enum_choice("model", "type", "full n-node lumped-mass model or reduced two-DOF model", &C::model,
                  &C::Model::type, {"full", "reduced"}),
      integer("model", "nodes", "number n of tether beads (full model)", &C::model, &C::Model::nodes, 1, 1000),
      enum_choice("model", "spring", "reduced model spring: two-sided (paper) or tension-only", &C::model,
                  &C::Model::spring, {"two_sided", "tension_only"}),
      real("orbit", "perigee_altitude", "m", "perigee altitude of M above R_E", &C::orbit,
           &C::Orbit::perigee_altitude, constants::min_altitude, 1e8),
      real("orbit", "eccentricity", "-", "orbital eccentricity e of M", &C::orbit, &C::Orbit::eccentricity, 0, 1,
           false, true),
      real("orbit", "arg_perigee", "rad", "argument of perigee ω", &C::orbit, &C::Orbit::arg_perigee,
           -2 * constants::pi, 2 * constants::pi),
      real("orbit", "inclination_deg", "deg", "inclination δ of the orbit plane to the equator", &C::orbit,
           &C::Orbit::inclination_deg, 0, 180),
      real("orbit", "sun_angle_deg", "deg", "angle γ from X to the Sun direction, in the orbit plane", &C::orbit,
           &C::Orbit::sun_angle_deg, -360, 360),
      real("initial", "pitch", "rad", "initial pitch θ0 in the orbital frame", &C::initial, &C::Initial::pitch,
           -constants::pi, constants::pi),
      real("initial", "pitch_rate", "rad/s", "initial pitch rate dθ/dt in the orbital frame", &C::initial,
           &C::Initial::pitch_rate, -1, 1),
      real("tether", "length", "m", "unstretched tether length l", &C::tether, &C::Tether::length, 0, 1e6, true),
      real("tether", "youngs_modulus", "Pa", "Young's modulus E", &C::tether, &C::Tether::youngs_modulus, 0, 1e13,
           true),
      real("tether", "area", "m^2", "cross-section area A", &C::tether, &C::Tether::area, 0, 1, true),
      real("tether", "linear_density", "kg/m", "linear mass density ρ", &C::tether, &C::Tether::linear_density, 0, 100,
           true),
      real("tether", "damping", "s", "Kelvin-Voigt dissipation constant α_d", &C::tether, &C::Tether::damping, 0, 100),
      real("tether", "diameter", "m", "tether diameter d (drag, solar pressure, heating)", &C::tether,
           &C::Tether::diameter, 0, 1, true),
      real("tether", "solar_absorptivity", "-", "solar absorptivity α_sr", &C::tether, &C::Tether::solar_absorptivity,
           0, 1),
      real("tether", "ir_absorptivity", "-", "infrared absorptivity α_er", &C::tether, &C::Tether::ir_absorptivity, 0,
           1),
      real("tether", "emissivity", "-", "emissivity ε_t", &C::tether, &C::Tether::emissivity, 0, 1, true),
      real("tether", "heat_capacity", "J/(kg K)", "specific heat capacity c_t", &C::tether, &C::Tether::heat_capacity, 0,
           1e5, true),
      real("tether", "expansion_coefficient", "1/K", "linear thermal expansion coefficient α_l", &C::tether,
           &C::Tether::expansion_coefficient, -1e-3, 1e-3),
      real("tether", "reference_temperature", "K", "initial and reference temperature T_st", &C::tether,
           &C::Tether::reference_temperature, 0, 3000, true),
      real("tether", "drag_coefficient", "-", "drag coefficient C_D of a bead", &C::tether,
           &C::Tether::drag_coefficient, 0, 10),
      real("tether", "reflectivity", "-", "reflectivity α_r of the tether", &C::tether, &C::Tether::reflectivity, 0,
           1),
      real("satellites", "mother_mass", "kg", "mass m_M of the mother satellite M", &C::satellites,
           &C::Satellites::mother_mass, 0, inf, true),
      real("satellites", "sub_mass", "kg", "mass m_S of the sub-satellite S", &C::satellites, &C::Satellites::sub_mass,
           0, inf, true),
      real("satellites", "mother_area", "m^2", "frontal area S_M of M", &C::satellites, &C::Satellites::mother_area, 0,
           1e6),
      real("satellites", "sub_area", "m^2", "frontal area S_S of S", &C::satellites, &C::Satellites::sub_area, 0, 1e6),
      real("satellites", "mother_sun_area", "m^2", "sun-facing area of M (solar pressure)", &C::satellites,
           &C::Satellites::mother_sun_area, 0, 1e6),
      real("satellites", "sub_sun_area", "m^2", "sun-facing area of S (solar pressure)", &C::satellites,
           &C::Satellites::sub_sun_area, 0, 1e6),
      real("satellites", "drag_coefficient", "-", "drag coefficient C_D of the satellites", &C::satellites,
           &C::Satellites::drag_coefficient, 0, 10),
      real("satellites", "reflectivity", "-", "reflectivity α_r of the satellites", &C::satellites,
           &C::Satellites::reflectivity, 0, 1),
      boolean("environment", "j2", "J2 gravity", &C::environment, &C::Environment::j2),
      boolean("environment", "drag", "air drag, co-rotating atmosphere", &C::environment, &C::Environment::drag),
      boolean("environment", "solar_pressure", "solar radiation pressure with Earth shadow", &C::environment,
              &C::Environment::solar_pressure),
      boolean("environment", "heating", "tether heating and thermal expansion", &C::environment,
              &C::Environment::heating),
      real("integrator", "rtol", "-", "relative error tolerance, at least 100 machine epsilons", &C::integrator,
           &C::Integrator::rtol, 100 * DBL_EPSILON, 1e-2),
      real("integrator", "atol", "state units", "absolute error tolerance", &C::integrator, &C::Integrator::atol, 0,
           1, true),
      real("integrator", "max_step", "s", "largest step; 0 means unbounded (a scan of the model's perigee passages, in poincare, "
           "bifurcation and periodic orbits, holds it to a quarter turn of the true anomaly)",
           &C::integrator, &C::Integrator::max_step, 0, inf),
      choice("integrator", "stepper",
             "Dormand-Prince 5(4) or 8(5,3), both with dense output; Niegemann-Diehl-Busch LSRK(13,4) with a "
             "Hermite dense output, for the full model's stiff axial modes; Fehlberg 7(8) (simulate and bench only); "
             "the stiff Rosenbrock method RODAS with dense output (not lyapunov)",
             &C::integrator, &C::Integrator::stepper, {"dopri5", "dop853", "lsrk134", "rkf78", "rodas"}),
      integer("integrator", "max_steps", "step budget of one integration: more steps is a failed run, not a hang",
              &C::integrator, &C::Integrator::max_steps, 1, 2e9),
      real("integrator", "tangent_tolerance", "-",
           "error tolerance (atol = rtol) of the tangent vectors of lyapunov, map and periodic orbits, at least "
           "100 machine epsilons; 0 means integrator.atol and rtol",
           &C::integrator, &C::Integrator::tangent_tolerance, 0, 1e-2),
      boolean("integrator", "stability_limit",
              "cap an explicit stepper's step at 0.95 of its stability bound on the full model's stiff axial "
              "modes (eigenvalues of J at the taut reference state), instead of letting the error control "
              "find it by rejected trials",
              &C::integrator, &C::Integrator::stability_limit),
      boolean("integrator", "handover",
              "with stepper lsrk134 (the others ignore it): hand the steps to dopri5 while lsrk134's step is "
              "below dopri5's stability cap, where dopri5 needs fewer RHS calls, and back once dopri5 sits at "
              "that cap",
              &C::integrator, &C::Integrator::handover),
      real("output", "duration", "s", "simulated time span", &C::output, &C::Output::duration, 0, 1e10, true),
      real("output", "interval", "s", "time between output samples", &C::output, &C::Output::interval, 0, 1e9, true),
      boolean("output", "full_state", "also write the full state vector at every sample", &C::output,
              &C::Output::full_state),
      choice("analysis", "parameter", "swept case key", &C::analysis, &C::Analysis::parameter, {}),
      real("analysis", "from", "key unit", "first value of the swept key", &C::analysis, &C::Analysis::from, -inf,
           inf),
      real("analysis", "to", "key unit", "last value of the swept key", &C::analysis, &C::Analysis::to, -inf, inf),
      integer("analysis", "count", "number of grid points", &C::analysis, &C::Analysis::count, 1, 1e7),
      integer("analysis", "transient_orbits", "perigee passages discarded before sampling", &C::analysis,
              &C::Analysis::transient_orbits, 0, 1e7),
      integer("analysis", "samples", "perigee passages recorded", &C::analysis, &C::Analysis::samples, 1, 1e7),
      choice("analysis", "seeding", "initial state of each grid point: fixed, or continuation from the previous",
             &C::analysis, &C::Analysis::seeding, {"fixed", "continuation"}),
      make_key("analysis", "values", "key unit", "explicit grid of the swept key, comma-separated (replaces from/to/count)",
               &C::analysis, &C::Analysis::values, KeySpec::Kind::list, -inf, inf),
      integer("analysis", "continuation_block", "points per continuation chain (each restarts from initial.*); 0 = all",
              &C::analysis, &C::Analysis::continuation_block, 0, 1e7),
      boolean("analysis", "lyapunov", "also the largest Lyapunov exponent at each grid point", &C::analysis,
              &C::Analysis::lyapunov),
      real("analysis", "lyapunov_time", "s", "Lyapunov integration time; 0 means analysis.lyapunov_orbits orbits",
           &C::analysis, &C::Analysis::lyapunov_time, 0, inf),
      integer("analysis", "lyapunov_orbits", "Lyapunov integration time in orbits, used when lyapunov_time = 0",
              &C::analysis, &C::Analysis::lyapunov_orbits, 1, 1e7),
      real("analysis", "renormalisation_interval", "s", "time between QR steps; 0 means 1/20 orbit", &C::analysis,
           &C::Analysis::renormalisation_interval, 0, inf),
      integer("analysis", "exponents", "number of Lyapunov exponents (largest first); 0 means the full spectrum",
              &C::analysis, &C::Analysis::exponents, 0, 1e6),
      integer("analysis", "ensemble",
              "tether lyapunov: number of starts, the case's initial state and more in a disk around it; 1 = that "
              "start only",
              &C::analysis, &C::Analysis::ensemble, 1, 10000),
      real("analysis", "ensemble_radius", "rad",
           "radius of the starts' disk in the plane (initial.pitch, initial.pitch_rate / mean motion)", &C::analysis,
           &C::Analysis::ensemble_radius, 0, 1, true),
      real("analysis", "separation", "state units",
           "tether lyapunov: the two trajectories' initial distance d0; 0 means 1e-8 times the state's norm",
           &C::analysis, &C::Analysis::separation, 0, inf),
  };
}


bool in_range(const KeySpec& k, double v) {
  const bool lo = k.min_open ? v > k.min : v >= k.min;
  const bool hi = k.max_open ? v < k.max : v <= k.max;
  return lo && hi;
}

[[noreturn]] void reject(const KeySpec& k, const std::string& value, const std::string& allowed) {
  throw CaseError(k.full_name() + " = " + value + " is not allowed: expected " + allowed);
}

// The part of a value that is compared: booleans in any case ("TRUE", "Yes").
std::string lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

double period_of_orbit(const Case& c) {
  return KeplerOrbit::from_perigee(constants::mu_earth, constants::earth_radius + c.orbit.perigee_altitude,
                                   c.orbit.eccentricity, c.orbit.arg_perigee)
      .period();
}

}  // namespace

std::string format_number(double v) {
  char buf[64];
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int precision = 1; precision < 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

double lyapunov_duration(const Case& c, double period) {
  return c.analysis.lyapunov_time > 0.0 ? c.analysis.lyapunov_time : c.analysis.lyapunov_orbits * period;
}

double renormalisation_interval(const Case& c, double period) {
  return c.analysis.renormalisation_interval > 0.0 ? c.analysis.renormalisation_interval : period / 20.0;
}

bool parse_real(const std::string& text, double& out) {
  const char* begin = text.c_str();
  char* end = nullptr;
  out = std::strtod(begin, &end);
  if (end == begin || text.find('\0') != std::string::npos) return false;
  while (*end == ' ' || *end == '\t') ++end;
  return *end == '\0' && std::isfinite(out);
}

bool parse_integer(const std::string& text, long long& out) {
  double v = 0.0;
  if (!parse_real(text, v) || v != std::floor(v) || std::abs(v) > 9007199254740992.0) return false;
  out = static_cast<long long>(v);
  return true;
}

std::string KeySpec::range_text() const {
  switch (kind) {
    case Kind::boolean:
      return "true or false";
    case Kind::choice: {
      if (choices.empty()) return "a case key such as orbit.eccentricity";
      std::string s;
      for (std::size_t i = 0; i < choices.size(); ++i) s += (i ? " | " : "") + choices[i];
      return "one of " + s;
    }
    case Kind::list:
      return "comma-separated numbers, or empty";
    case Kind::integer:
    case Kind::real: {
      const std::string what = kind == Kind::integer ? "an integer in " : "a number in ";
      return what + (min_open ? "(" : "[") + format_number(min) + ", " + format_number(max) + (max_open ? ")" : "]");
    }
  }
  return {};
}

const std::vector<KeySpec>& case_keys() {
  static const std::vector<KeySpec> keys = build_keys();
  return keys;
}

const KeySpec* find_key(const std::string& full_name) {
  for (const KeySpec& k : case_keys())
    if (k.full_name() == full_name) return &k;
  return nullptr;
}

void set_case_value(Case& c, const std::string& full_name, const std::string& value) {
  const KeySpec* k = find_key(full_name);
  if (!k) throw CaseError("unknown key '" + full_name + "' (tether --help lists every key)");
  switch (k->kind) {
    case KeySpec::Kind::boolean: {
      const std::string word = lower(value);
      if (word != "true" && word != "false" && word != "1" && word != "0" && word != "yes" && word != "no" &&
          word != "on" && word != "off")
        reject(*k, value, k->range_text());
      k->assign(c, (word == "true" || word == "1" || word == "yes" || word == "on") ? "true" : "false");
      return;
    }
    case KeySpec::Kind::choice:
      if (k->choices.empty()) {
        const KeySpec* target = find_key(value);
        if (!target || target->kind != KeySpec::Kind::real)
          reject(*k, value, "a real-valued case key such as orbit.eccentricity");
      } else if (std::find(k->choices.begin(), k->choices.end(), value) == k->choices.end()) {
        reject(*k, value, k->range_text());
      }
      k->assign(c, value);
      return;
    case KeySpec::Kind::list: {
      if (value.find_first_not_of(" \t") != std::string::npos) {  // empty means "no list"
        for (std::size_t begin = 0; begin <= value.size();) {
          const std::size_t end = std::min(value.find(',', begin), value.size());
          double v = 0.0;
          if (!parse_real(value.substr(begin, end - begin), v))
            reject(*k, value, k->range_text());
          begin = end + 1;
        }
      }
      k->assign(c, value);
      return;
    }
    case KeySpec::Kind::integer:
    case KeySpec::Kind::real: {
      double v = 0.0;
      long long whole = 0;
      if (!parse_real(value, v) || (k->kind == KeySpec::Kind::integer && !parse_integer(value, whole)) ||
          !in_range(*k, v))
        reject(*k, value, k->range_text());
      k->assign(c, value);
      return;
    }
  }
}

void validate(const Case& c) {
  for (const KeySpec& k : case_keys()) {
    if (k.kind != KeySpec::Kind::real && k.kind != KeySpec::Kind::integer) continue;
    const std::string text = k.get(c);
    const double v = std::strtod(text.c_str(), nullptr);
    if (!std::isfinite(v) || !in_range(k, v)) reject(k, text, k.range_text());
  }
  if (c.output.interval > c.output.duration)
    throw CaseError("output.interval = " + format_number(c.output.interval) +
                    " is not allowed: expected at most output.duration = " + format_number(c.output.duration));
  const double samples = c.output.duration / c.output.interval + 1.0;
  if (!(samples <= max_output_samples))
    throw CaseError("output.interval = " + format_number(c.output.interval) + " is not allowed: output.duration = " +
                    format_number(c.output.duration) + " makes " + count_text(samples) +
                    " output samples, expected at most " + count_text(max_output_samples));
  if (c.integrator.max_step > 0.0 && !(c.output.duration / c.integrator.max_step <= c.integrator.max_steps))
    throw CaseError("integrator.max_step = " + format_number(c.integrator.max_step) +
                    " is not allowed: output.duration = " + format_number(c.output.duration) + " needs at least " +
                    count_text(std::ceil(c.output.duration / c.integrator.max_step)) +
                    " steps, expected at most integrator.max_steps = " + std::to_string(c.integrator.max_steps));
  if (c.integrator.tangent_tolerance > 0.0 && c.integrator.tangent_tolerance < 100 * DBL_EPSILON)
    throw CaseError("integrator.tangent_tolerance = " + format_number(c.integrator.tangent_tolerance) +
                    " is not allowed: expected 0 (integrator.atol and rtol) or a number in [" +
                    format_number(100 * DBL_EPSILON) + ", 0.01]");
  {
    const double period = period_of_orbit(c);
    const double total = lyapunov_duration(c, period), tau = renormalisation_interval(c, period);
    if (!(total / tau <= max_lyapunov_blocks))
      throw CaseError("analysis.renormalisation_interval = " + format_number(tau) +
                      " s is not allowed: analysis.lyapunov_time = " + format_number(total) + " s makes " +
                      count_text(total / tau) + " renormalisation blocks, expected at most " +
                      count_text(max_lyapunov_blocks));
  }
  // Drag: the density law is fitted for 200-600 km (physics.md §4); above that it is an
  // extrapolation, so an orbit whose apogee lies higher is refused rather than run on it.
  if (c.environment.drag) {
    const double rp = constants::earth_radius + c.orbit.perigee_altitude;
    const double apogee = rp * (1.0 + c.orbit.eccentricity) / (1.0 - c.orbit.eccentricity) - constants::earth_radius;
    if (!(apogee <= constants::max_drag_altitude))
      throw CaseError("orbit.eccentricity = " + format_number(c.orbit.eccentricity) +
                      " is not allowed with environment.drag = true: with orbit.perigee_altitude = " +
                      format_number(c.orbit.perigee_altitude) + " m the apogee altitude is " + format_number(std::round(apogee)) +
                      " m, expected at most " + format_number(constants::max_drag_altitude) +
                      " m (the top of the atmosphere model's fitted range, 200-600 km)");
  }
  const KeySpec* swept = find_key(c.analysis.parameter);
  if (!swept || swept->kind != KeySpec::Kind::real)
    throw CaseError("analysis.parameter = " + c.analysis.parameter +
                    " is not allowed: expected a real-valued case key such as orbit.eccentricity");
  if (swept->section == "analysis" && (swept->name == "from" || swept->name == "to"))
    throw CaseError("analysis.parameter = " + c.analysis.parameter +
                    " is not allowed: it is a key of the grid itself; expected a key of the model, orbit or run");
}

}  // namespace tether
