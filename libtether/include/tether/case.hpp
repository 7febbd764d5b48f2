#pragma once
// A case: every parameter of a run, SI units unless the key name says otherwise.
// Defaults are physics.md §5 (the paper's Table 1, reconstructed), so a default Case
// is the paper's ideal case: 350 km circular orbit, n = 20, no perturbations.
//
// `case_keys()` is the single table of keys (section.key, unit, default, range,
// meaning) from which the command line, `--help`, validation and the HDF5
// `/parameters` group are all built.
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace tether {

enum class ModelType { full, reduced };
enum class SpringLaw { two_sided, tension_only };

struct Case {
  struct Model {
    ModelType type = ModelType::full;
    int nodes = 20;                          // n tether beads
    SpringLaw spring = SpringLaw::two_sided;  // reduced model only
  } model;
  struct Orbit {
    double perigee_altitude = 350e3;  // [m]
    double eccentricity = 0.0;        // [-]
    double arg_perigee = 1.5707963267948966;  // ω [rad]
    double inclination_deg = 15.0;    // δ [deg]
    double sun_angle_deg = 0.0;       // γ [deg]
  } orbit;
  struct Initial {
    double pitch = 0.0;       // θ0 [rad]
    double pitch_rate = 0.0;  // θ̇0 [rad/s]
  } initial;
  struct Tether {
    double length = 10e3;             // l [m]
    double youngs_modulus = 50e9;     // E [Pa]
    double area = 1e-6;               // A [m^2]
    double linear_density = 5e-3;     // ρ [kg/m]
    double damping = 0.05;            // α_d [s]
    double diameter = std::sqrt(4e-6 / 3.14159265358979323846);  // d [m]
    double solar_absorptivity = 0.9;  // α_sr [-]
    double ir_absorptivity = 0.9;     // α_er [-]
    double emissivity = 0.9;          // ε_t [-]
    double heat_capacity = 1420.0;    // c_t [J/(kg K)]
    double expansion_coefficient = 1.5e-5;  // α_l [1/K]
    double reference_temperature = 293.0;   // T_st [K]
    double drag_coefficient = 2.2;    // C_D of a bead [-]
    double reflectivity = 0.3;        // α_r of the tether [-]
  } tether;
  struct Satellites {
    double mother_mass = 1.0e6;      // m_M [kg]
    double sub_mass = 1.0e3;         // m_S [kg]
    double mother_area = 100.0;      // S_M [m^2]
    double sub_area = 1.0;           // S_S [m^2]
    // Sun-facing (solar-panel) areas for radiation pressure, cos γ = 1. Not in physics.md,
    // which uses the frontal area for both; S_S,sun is calibrated to the paper's 0.20 m
    // lateral SRP amplitude (results/REPRODUCTION.md).
    double mother_sun_area = 100.0;  // [m^2]
    double sub_sun_area = 50.0;      // [m^2]
    double drag_coefficient = 2.2;   // C_D [-]
    double reflectivity = 0.5;       // α_r [-]
  } satellites;
  struct Environment {
    bool j2 = false;
    bool drag = false;
    bool solar_pressure = false;
    bool heating = false;
  } environment;
  struct Integrator {
    double rtol = 1e-10;
    double atol = 1e-10;
    double max_step = 0.0;  // [s], 0 = unbounded
    std::string stepper = "dopri5";
    int max_steps = 100000000;  // step budget of one integration
    double tangent_tolerance = 0.0;  // of the variational equations' tangent vectors; 0 = atol and rtol
    bool stability_limit = true;  // explicit steps capped by the stiff modes' stability (integrator.hpp)
    bool handover = false;        // lsrk134 hands accuracy-held steps to dopri5 (integrator.hpp)
  } integrator;
  struct Output {
    double duration = 10980.0;  // [s], two orbits at 350 km
    double interval = 1.0;      // [s]
    bool full_state = false;
  } output;
  struct Analysis {
    std::string parameter = "orbit.eccentricity";
    double from = 0.0;
    double to = 0.4;
    int count = 300;
    int transient_orbits = 50;
    int samples = 100;
    std::string seeding = "fixed";  // fixed | continuation
    std::string values;             // explicit grid, comma-separated; empty = from/to/count
    int continuation_block = 0;     // points per continuation chain; 0 = the whole grid
    bool lyapunov = false;          // also the largest Lyapunov exponent per grid point
    double lyapunov_time = 0.0;     // [s]; 0 = lyapunov_orbits orbits
    int lyapunov_orbits = 200;      // Lyapunov time in orbits, when lyapunov_time = 0
    double renormalisation_interval = 0.0;  // [s]; 0 = 1/20 orbit
    int exponents = 0;              // Lyapunov exponents computed; 0 = the full spectrum
    int ensemble = 1;               // Lyapunov starts (analysis/lyapunov_ensemble.hpp); 1 = the case's start only
    double ensemble_radius = 1e-4;  // [rad] radius of the starts' disk in the plane (pitch, pitch rate / n)
    double separation = 0.0;        // [state units] two-trajectory start separation d0; 0 = 1e-8 ‖x‖
  } analysis;
};

// One key of the case file: its name, unit, meaning, allowed values and accessors.
struct KeySpec {
  enum class Kind { real, integer, boolean, choice, list };  // list: comma-separated numbers
  std::string section;
  std::string name;
  std::string unit;
  std::string meaning;
  Kind kind = Kind::real;
  double min = -INFINITY, max = INFINITY;  // allowed range of reals and integers
  bool min_open = false, max_open = false;  // whether the bound itself is excluded
  std::vector<std::string> choices;         // allowed words of a choice
  std::function<std::string(const Case&)> get;             // value as written in a case file
  std::function<void(Case&, const std::string&)> assign;   // from an already validated word

  std::string full_name() const { return section + "." + name; }
  std::string range_text() const;
};

const std::vector<KeySpec>& case_keys();
const KeySpec* find_key(const std::string& full_name);

// Raised for a bad key or value; the message names the key, the value and the allowed range.
class CaseError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// The one number parser of the case keys and of every command option (--sweep, --seeds,
// --shard, --threads): the whole text, blanks around it aside, must be one finite number
// ("2e5x", "10abc", "1e400", "inf" and "nan" are refused).
bool parse_real(const std::string& text, double& out);
// An integer: a finite number without a fractional part ("1e3" is 1000, "2.5" is refused),
// at most 2^53 in magnitude.
bool parse_integer(const std::string& text, long long& out);

// A number for a message: the shortest decimal form that reads back to the same double
// ("1e-300", "0.5", "200000"; never std::to_string's "0.000000").
std::string format_number(double v);

// Bounds of the cross-key checks (validate), stated in their messages.
inline constexpr double max_output_samples = 1e8;   // output.duration / output.interval + 1
inline constexpr double max_lyapunov_blocks = 1e7;  // Lyapunov time / renormalisation interval

// The tangent flow's durations for an orbit of period T [s]: analysis.lyapunov_time, or
// analysis.lyapunov_orbits * T when it is 0 (a map over e then gives every point the same
// number of its own orbits); analysis.renormalisation_interval, or T / 20 when it is 0.
double lyapunov_duration(const Case& c, double period);
double renormalisation_interval(const Case& c, double period);

// Sets section.key from its text form, checking type and range; throws CaseError.
void set_case_value(Case& c, const std::string& full_name, const std::string& value);
// Checks every range and the cross-key consistency (e.g. a perigee below 100 km, e >= 1,
// more output samples or Lyapunov renormalisation blocks than the bounds above, a sweep over
// its own grid key).
void validate(const Case& c);

}  // namespace tether
