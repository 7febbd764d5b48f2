// The full model's force components (full_model_forces.hpp). Loops over 3-vectors read the flat
// arrays through raw pointers, so that the compiler vectorises them across nodes and segments
// (stride-3 loads); -fno-trapping-math lets it turn the shadow test into a select. The kernels
// read the members they use through locals: a store to a scratch array could otherwise alias a
// member double, and the compiler would reload it in every iteration instead of vectorising.
#include "tether/models/full_model_forces.hpp"

#include <cmath>
#include <utility>

#include "tether/environment/gravity.hpp"
#include "tether/environment/solar.hpp"

namespace tether::forces {

namespace {
constexpr double switch_band = 1e-9;  // within this of the slack surface J takes the taut branch
}  // namespace

void Geometry::resize(int node_count) {
  nodes = node_count;
  const int segments = node_count - 1;
  r.resize(3, node_count);
  d.resize(3, segments);
  dv.resize(3, segments);
  for (Eigen::ArrayXd* a : {&r2, &inv_r}) a->resize(node_count);
  for (Eigen::ArrayXd* a : {&ell, &inv_ell, &d_dot_dv, &natural, &heated_inv_natural, &projected, &centre2})
    a->resize(segments);
}

void Scratch::resize(int node_count) {
  pull.resize(3, node_count - 1);
  wind.resize(3, node_count);
  for (Eigen::ArrayXd* a : {&speed, &drag, &along_sun, &radial, &axial}) a->resize(node_count);
}

void JacobianBlocks::resize(int node_count) {
  const auto N = static_cast<std::size_t>(node_count), S = N - 1;
  own_position.resize(N);
  own_velocity.resize(N);
  for (std::vector<Mat3>* m : {&stiffness, &damping, &light}) m->resize(S);
  for (std::vector<Vec3>* v : {&thermal, &heat_stretch, &heat_centre}) v->resize(S);
  heat_self.resize(S);
}

// --- gravity -------------------------------------------------------------------------------

Gravity::Gravity(double mu, double earth_radius, bool j2, double j2_coefficient, const Vec3& spin_axis)
    : mu_(mu), re_(earth_radius), j2_coefficient_(j2_coefficient), j2_(j2), k_(spin_axis) {}

void Gravity::field(const Geometry& g, Scratch& s) const {
  const double* r = g.r.data();
  const double mu = mu_, re = re_, j2_coefficient = j2_coefficient_;
  const bool j2 = j2_;
  const Vec3 k = k_;
  for (int i = 0; i < g.nodes; ++i) {
    const double* ri = r + 3 * i;
    const double z = ri[0] * k[0] + ri[1] * k[1] + ri[2] * k[2];
    const environment::GravityCoefficients c = environment::gravity_coefficients(g.inv_r[i], z, mu, re, j2_coefficient, j2);
    s.radial[i] = c.radial;
    s.axial[i] = c.axial;
  }
}

void Gravity::linearise(const Geometry& g, JacobianBlocks& b) const {
  for (int i = 0; i < g.nodes; ++i) {
    const Vec3 r = g.r.col(i);
    b.own_position[i] = environment::gravity_gradient(r, g.inv_r[i], r.dot(k_), k_, mu_, re_, j2_coefficient_, j2_);
  }
}

Gravity::Potential Gravity::energy(NodeVectors position, const std::vector<double>& mass) const {
  const Vec3 rM = position.col(0);
  double m_tot = 0.0, internal = 0.0;
  for (int i = 0; i < position.cols(); ++i) {
    m_tot += mass[i];
    if (i) internal += mass[i] * environment::point_mass_potential_difference(rM, position.col(i), mu_);
    if (j2_) {
      const Vec3 r = i ? Vec3(rM + position.col(i)) : rM;
      internal += mass[i] * environment::j2_potential(r, mu_, re_, j2_coefficient_, k_);
    }
  }
  return {-m_tot * mu_ / rM.norm(), internal};
}

// --- tension -------------------------------------------------------------------------------

// A zero-length segment is slack: its strain is −1, or NaN when the model derives 1/ℓ_e as
// ℓ/(ℓ ℓ_e) = 0·∞, hence the negated test.
double Tension::tension(double ell, double inv_ell, double d_dot_dv, double inv_natural) const {
  const double strain = ell * inv_natural - 1.0;
  if (!(strain > 0.0)) return 0.0;
  const double P = kelvin_voigt(strain, d_dot_dv * inv_ell * inv_natural);
  return P > 0.0 ? P : 0.0;
}

// Node i is segment i's upper end and segment i − 1's lower one: F_i = pull_i − pull_{i−1}, one
// pass over the flat arrays instead of three over the columns.
void Tension::set_forces(const Geometry& g, Scratch& s, MutableNodeVectors force) const {
  const int S = g.segments();
  const Tension law = *this;
  for (int k = 0; k < S; ++k) {
    const double P = law.tension(g.ell[k], g.inv_ell[k], g.d_dot_dv[k], g.inv_natural[k]);
    const double over_ell = P > 0.0 ? P * g.inv_ell[k] : 0.0;  // P/ℓ; 0, not 0·∞, for a zero-length segment
    for (int c = 0; c < 3; ++c) s.pull(c, k) = over_ell * g.d(c, k);
  }
  const double* __restrict pull = s.pull.data();
  double* __restrict f = force.data();
  for (int c = 0; c < 3; ++c) f[c] = pull[c];
  for (int j = 3; j < 3 * S; ++j) f[j] = pull[j] - pull[j - 3];
  for (int c = 0; c < 3; ++c) f[3 * S + c] = -pull[3 * (S - 1) + c];
}

void Tension::linearise(const Geometry& g, const Eigen::ArrayXd* natural_slope, JacobianBlocks& b) const {
  for (int k = 0; k < g.segments(); ++k) {
    b.stiffness[k].setZero();
    b.damping[k].setZero();
    b.thermal[k].setZero();
    const double ell = g.ell[k];
    if (!(ell > 0.0)) continue;
    // On the taut branch, u = d/ℓ:
    //   ∂P/∂d = (EA/ℓ_e) [u + α_d (ḋ − (u·ḋ) u)/ℓ],  ∂P/∂ḋ = (EA α_d/ℓ_e) u,  ∂P/∂ℓ_e = −(P + EA)/ℓ_e;
    //   f = P u:  ∂f/∂d = (P/ℓ)(I − u uᵀ) + u ∂P/∂dᵀ,  ∂f/∂ḋ = u ∂P/∂ḋᵀ.
    const Vec3 u = g.d.col(k) / ell, dv = g.dv.col(k);
    const double inv_natural = g.inv_natural[k];
    const double strain = ell * inv_natural - 1.0;
    const double P = kelvin_voigt(strain, u.dot(dv) * inv_natural);
    if (!(strain >= -switch_band && P >= -switch_band * EA_)) continue;
    const Vec3 dP_dd = (EA_ * inv_natural) * (u + (alpha_ / ell) * (dv - u.dot(dv) * u));
    b.stiffness[k] = (P / ell) * (Mat3::Identity() - u * u.transpose()) + u * dP_dd.transpose();
    b.damping[k] = (EA_ * alpha_ * inv_natural) * (u * u.transpose());
    if (natural_slope) b.thermal[k] = (-(P + EA_) * inv_natural * (*natural_slope)[k]) * u;
  }
}

double Tension::energy(const Geometry& g) const {
  double elastic = 0.0;
  for (int k = 0; k < g.segments(); ++k) {
    const double strain = g.ell[k] * g.inv_natural[k] - 1.0;
    if (strain > 0.0) elastic += 0.5 * EA_ / g.inv_natural[k] * strain * strain;
  }
  return elastic;
}

// A zero-length segment is slack, −1 for both (its 1/ℓ, and with heating its 1/ℓ_e, are not finite).
void Tension::switches(const Geometry& g, std::vector<Switch>& out) const {
  for (int k = 0; k < g.segments(); ++k) {
    const bool empty = !(g.ell[k] > 0.0);
    const double strain = empty ? -1.0 : g.ell[k] * g.inv_natural[k] - 1.0;
    const double rate = empty ? 0.0 : g.d_dot_dv[k] * g.inv_ell[k] * g.inv_natural[k];
    out.push_back({Switch::Kind::slack, k + 1, strain});
    out.push_back({Switch::Kind::clamp, k + 1, kelvin_voigt(strain, rate) / EA_});
  }
}

// --- drag ----------------------------------------------------------------------------------

Drag::Drag(const environment::AtmosphereModel& atmosphere, double earth_radius, double earth_rotation,
           const Vec3& spin_axis, Eigen::ArrayXd area, Eigen::ArrayXd coefficient)
    : density_(atmosphere), re_(earth_radius), omega_e_(earth_rotation), k_(spin_axis), area_(std::move(area)),
      coefficient_(std::move(coefficient)) {}

void Drag::add_forces(const Geometry& g, Scratch& s, MutableNodeVectors force) const {
  const int N = g.nodes;
  s.wind = NodeVectors(g.velocity, 3, N).colwise() + g.mother_velocity;
  s.wind.col(0) = g.mother_velocity;
  const double* r = g.r.data();
  const double omega_e = omega_e_, re = re_;
  const Vec3 k = k_;
  for (int i = 0; i < N; ++i) {
    Eigen::Map<Vec3> vi(s.wind.data() + 3 * i);
    vi = environment::co_rotating_wind_velocity(Eigen::Map<const Vec3>(r + 3 * i), vi, omega_e, k);
  }
  s.speed = s.wind.colwise().squaredNorm().transpose();
  s.speed = s.speed.sqrt();  // apart from the norms' pass, as FullModel::measure's lengths
  const environment::DensityProfile density = density_;
  for (int i = 0; i < N; ++i) s.drag[i] = density(g.r2[i] * g.inv_r[i] - re);  // ρ_a first, in its own loop
  for (int i = 0; i < N; ++i) s.drag[i] = environment::drag_factor(s.speed[i], s.drag[i], coefficient_[i], area_[i]);
  double* const f = force.data();
  const double* const v = s.wind.data();
  for (int i = 0; i < N; ++i)
    for (int c = 0; c < 3; ++c) f[3 * i + c] += s.drag[i] * v[3 * i + c];
}

void Drag::linearise(const Geometry& g, const Eigen::ArrayXd& inverse_mass, JacobianBlocks& b) const {
  for (int i = 0; i < g.nodes; ++i) {
    const Vec3 r = g.r.col(i);
    const Vec3 v = i ? Vec3(g.mother_velocity + Eigen::Map<const Vec3>(g.velocity + 3 * i)) : g.mother_velocity;
    const Vec3 wind = environment::co_rotating_wind_velocity(r, v, omega_e_, k_);
    const double h = g.r2[i] * g.inv_r[i] - re_;
    const double factor = environment::drag_factor(wind.norm(), density_(h), coefficient_[i], area_[i]);
    const environment::DragJacobian dj =
        environment::drag_jacobian(wind, g.inv_r[i] * r, factor, density_.log_slope(h), omega_e_, k_);
    b.own_position[i] += inverse_mass[i] * dj.position;
    b.own_velocity[i] += inverse_mass[i] * dj.velocity;
  }
}

// --- sunlight and solar pressure -----------------------------------------------------------

Sunlight::Sunlight(const Vec3& sun_direction, double earth_radius) : sun_(sun_direction), re_(earth_radius) {
  across_.col(0) = sun_.unitOrthogonal();
  across_.col(1) = sun_.cross(across_.col(0));
}

// Segment centres in the Sun's frame (e_sun, u1, u2): the distance along the light and the square
// across it give the shadow test and |r_c|²; the segment's squares across it give
// (ℓ|sin β|)² = |d × e_sun|² (solar.hpp: sunlit_projected_length).
void Sunlight::measure(Geometry& g) const {
  const Vec3 sun = sun_, u1 = across_.col(0), u2 = across_.col(1);
  const double re = re_;
  const double *r = g.r.data(), *d = g.d.data();
  double *projected = g.projected.data(), *centre2 = g.centre2.data();
  for (int k = 0; k < g.segments(); ++k) {
    const double* ends = r + 3 * k;  // node k, then node k + 1
    const double* dk = d + 3 * k;
    const double cx = 0.5 * (ends[0] + ends[3]), cy = 0.5 * (ends[1] + ends[4]), cz = 0.5 * (ends[2] + ends[5]);
    const double along = cx * sun[0] + cy * sun[1] + cz * sun[2];
    const double c1 = cx * u1[0] + cy * u1[1] + cz * u1[2], c2 = cx * u2[0] + cy * u2[1] + cz * u2[2];
    const double across2 = c1 * c1 + c2 * c2;
    const double q1 = dk[0] * u1[0] + dk[1] * u1[1] + dk[2] * u1[2];
    const double q2 = dk[0] * u2[0] + dk[1] * u2[1] + dk[2] * u2[2];
    projected[k] = environment::in_cylindrical_shadow(along, across2, re) ? 0.0 : q1 * q1 + q2 * q2;
    centre2[k] = along * along + across2;
  }
  g.projected = g.projected.sqrt();
}

void Sunlight::switches(const Geometry& g, std::vector<Switch>& out) const {
  for (int k = 0; k < g.segments(); ++k)
    out.push_back({Switch::Kind::segment_shadow, k + 1, environment::shadow_function(g.centre(k), sun_, re_)});
}

SolarPressure::SolarPressure(const Vec3& sun_direction, double earth_radius, double pressure,
                             double satellite_reflectivity, double tether_reflectivity, double diameter,
                             double mother_area, double sub_area)
    : sun_(sun_direction), re_(earth_radius),
      element_factor_(environment::solar_pressure_factor(pressure, tether_reflectivity, diameter)),
      mother_factor_(environment::solar_pressure_factor(pressure, satellite_reflectivity, mother_area)),
      sub_factor_(environment::solar_pressure_factor(pressure, satellite_reflectivity, sub_area)) {}

void SolarPressure::add_forces(const Geometry& g, Scratch& s, MutableNodeVectors force) const {
  const int N = g.nodes, S = N - 1;
  s.along_sun.head(S) = (0.5 * element_factor_) * g.projected;
  s.along_sun[S] = 0.0;
  s.along_sun.tail(S) += (0.5 * element_factor_) * g.projected;
  if (!environment::in_shadow(g.r.col(0), sun_, re_)) s.along_sun[0] += mother_factor_;
  if (!environment::in_shadow(g.r.col(S), sun_, re_)) s.along_sun[S] += sub_factor_;
  double* const f = force.data();
  const Vec3 sun = sun_;
  for (int i = 0; i < N; ++i)
    for (int c = 0; c < 3; ++c) f[3 * i + c] += s.along_sun[i] * sun[c];
}

void SolarPressure::linearise(const Geometry& g, JacobianBlocks& b) const {
  for (int k = 0; k < g.segments(); ++k)
    b.light[k] = element_factor_ *
                 (sun_ * environment::sunlit_projected_length_gradient(g.d.col(k), sun_, g.projected[k]).transpose());
}

void SolarPressure::switches(const Geometry& g, std::vector<Switch>& out) const {
  const int S = g.segments();
  out.push_back({Switch::Kind::node_shadow, 0, environment::shadow_function(g.r.col(0), sun_, re_)});
  out.push_back({Switch::Kind::node_shadow, S, environment::shadow_function(g.r.col(S), sun_, re_)});
}

// --- heating -------------------------------------------------------------------------------

Heating::Heating(const environment::ThermalParameters& thermal, double solar_flux, double earth_temperature,
                 const Vec3& sun_direction, double earth_radius, const Eigen::ArrayXd& reference_length,
                 double linear_density)
    : thermal_(thermal), heat_(thermal, solar_flux, earth_temperature), sun_(sun_direction), re_(earth_radius),
      reference_length_(reference_length), slope_(thermal.alpha_l * reference_length),
      inverse_heat_capacity_((thermal.heat_capacity * linear_density * reference_length).inverse()) {}

void Heating::expand(Geometry& g) const {
  const double alpha_l = thermal_.alpha_l, T_st = thermal_.T_st;
  for (int k = 0; k < g.segments(); ++k)
    g.natural[k] = environment::natural_length(reference_length_[k], alpha_l, g.temperature[k], T_st);
  g.inv_ell = (g.ell * g.natural).inverse();
  g.heated_inv_natural = g.ell * g.inv_ell;
  g.inv_ell *= g.natural;
  g.inv_natural = g.heated_inv_natural.data();
}

void Heating::rates(const Geometry& g, double* rate) const {
  const environment::HeatingCoefficients heat = heat_;
  const double re = re_;
  for (int k = 0; k < g.segments(); ++k) {
    const double view = environment::view_factor_of_squared_distance(g.centre2[k], re);
    const double phi_s = heat.solar * g.projected[k];  // φ_s = α_sr I_s d ℓ|sin β|, zero in shadow
    const double phi_e = environment::earth_ir_power(heat.earth_ir, g.ell[k], view);
    const double phi_t = environment::emitted_power(heat.emission, g.temperature[k], g.ell[k]);
    rate[k] = (phi_s + phi_e - phi_t) * inverse_heat_capacity_[k];
  }
}

// Ṫ = (heat.solar q + heat.earth_ir ℓ f(|r_c|²) − heat.emission T⁴ ℓ) / (c_t m_j), q = ℓ|sin β|.
void Heating::linearise(const Geometry& g, JacobianBlocks& b) const {
  for (int k = 0; k < g.segments(); ++k) {
    const Vec3 d = g.d.col(k), centre = g.centre(k);
    const Vec3 u = g.ell[k] > 0.0 ? Vec3(d / g.ell[k]) : Vec3::Zero();
    const Vec3 dq_dd = environment::sunlit_projected_length_gradient(d, sun_, g.projected[k]);
    const double c = inverse_heat_capacity_[k], T = g.temperature[k], t3 = T * T * T;
    const double view = environment::view_factor_of_squared_distance(g.centre2[k], re_);
    b.heat_stretch[k] = c * (heat_.solar * dq_dd + (heat_.earth_ir * view - heat_.emission * t3 * T) * u);
    b.heat_centre[k] = (c * heat_.earth_ir * g.ell[k] * 2.0 * environment::view_factor_slope(g.centre2[k], re_)) * centre;
    b.heat_self[k] = -4.0 * c * heat_.emission * t3 * g.ell[k];
  }
}

}  // namespace tether::forces
