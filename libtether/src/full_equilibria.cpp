#include "tether/models/full_equilibria.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace tether {

namespace {

using Mat3 = Eigen::Matrix3d;

Mat3 skew(const Vec3& w) {
  Mat3 m;
  m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return m;
}

Vec3 gravity(const Vec3& R, double mu) {
  const double r2 = R.squaredNorm();
  return (-mu / (r2 * std::sqrt(r2))) * R;
}

}  // namespace

// --- RotatingFrame ------------------------------------------------------------------------

RotatingFrame::RotatingFrame(const FullModel& model, double rate) : model_(model), rate_(rate) {
  if (!(rate > 0.0) || !std::isfinite(rate)) throw std::invalid_argument("RotatingFrame: the rate must be positive");
}

State RotatingFrame::to_inertial(const State& x_rot) const {
  State x = x_rot;
  const Vec3 w = omega();
  for (int i = 0; i < model_.node_count(); ++i) {
    x.segment<3>(model_.velocity_index(i)) += w.cross(Vec3(x_rot.segment<3>(FullModel::position_index(i))));
  }
  return x;
}

State RotatingFrame::from_inertial(const State& x_inertial) const {
  State x = x_inertial;
  const Vec3 w = omega();
  for (int i = 0; i < model_.node_count(); ++i) {
    x.segment<3>(model_.velocity_index(i)) -= w.cross(Vec3(x_inertial.segment<3>(FullModel::position_index(i))));
  }
  return x;
}

// Analysis-only wrapper: it allocates the inertial state, unlike the models' hot-path RHS.
void RotatingFrame::operator()(const State& x, State& dxdt, double) const {
  const State xi = to_inertial(x);
  model_(xi, dxdt, 0.0);
  const Vec3 w = omega();
  for (int i = 0; i < model_.node_count(); ++i) {
    const Eigen::Index p = FullModel::position_index(i), v = model_.velocity_index(i);
    const Vec3 r = x.segment<3>(p), vr = x.segment<3>(v);
    dxdt.segment<3>(p) = vr;
    dxdt.segment<3>(v) += -2.0 * w.cross(vr) - w.cross(w.cross(r));
  }
}

// FullModel's exact Jacobian, in rotating-frame coordinates. With x_in = C x_rot
// (v_in = v_rot + Ω × r per node) and v̇_rot = a(C x_rot) − 2 Ω × v_rot − Ω × (Ω × r):
//   ∂v̇_rot/∂r = ∂a/∂r + ∂a/∂v [Ω×] − [Ω×]²,   ∂v̇_rot/∂v_rot = ∂a/∂v − 2 [Ω×],   ṙ = v_rot.
Matrix RotatingFrame::jacobian(const State& x, double) const {
  const Matrix inertial(model_.jacobian(to_inertial(x), 0.0));
  const Mat3 W = skew(omega());
  Matrix J = inertial;
  for (int i = 0; i < model_.node_count(); ++i)
    J.middleCols<3>(FullModel::position_index(i)) += inertial.middleCols<3>(model_.velocity_index(i)) * W;
  for (int i = 0; i < model_.node_count(); ++i) {
    const Eigen::Index p = FullModel::position_index(i), v = model_.velocity_index(i);
    J.middleRows<3>(p).setZero();
    J.block<3, 3>(p, v) = Mat3::Identity();
    J.block<3, 3>(v, v) -= 2.0 * W;
    J.block<3, 3>(v, p) -= W * W;
  }
  return J;
}

// --- FullStaticProblem --------------------------------------------------------------------

FullStaticProblem::FullStaticProblem(const FullModel& model) : model_(model) {
  const State x0 = model.initial_state(0.0, 0.0);
  const Vec3 rM = x0.segment<3>(0);
  mother_radius_ = rM.norm();
  up_ = rM / mother_radius_;
  back_ = up_.cross(Vec3::UnitZ());  // x̂ = ŷ × ẑ of o-xyz
}

Vec3 FullStaticProblem::offset(const State& u, int node) const {
  return u[2 * node - 1] * back_ + u[2 * node] * up_;
}

void FullStaticProblem::operator()(const State& u, State& residual, double) const {
  const int N = model_.node_count();
  const FullModel::Parameters& p = model_.parameters();
  const double w2 = std::pow(rate(u), 2);
  const Vec3 rM = mother_radius_ * up_;
  const Vec3 gM = gravity(rM, p.mu);
  // Tension forces per node [N], elastic law on both sides of η = 1.
  Eigen::Matrix3Xd force = Eigen::Matrix3Xd::Zero(3, N);
  Vec3 prev = Vec3::Zero();
  for (int j = 1; j < N; ++j) {
    const Vec3 cur = offset(u, j);
    const Vec3 d = cur - prev;
    const double ell = d.norm();
    const Vec3 f = (p.axial_stiffness * (ell / model_.natural_length(j) - 1.0) / ell) * d;
    force.col(j - 1) += f;
    force.col(j) -= f;
    prev = cur;
  }
  const Vec3 aM = w2 * rM + gM + force.col(0) / model_.node_mass(0);
  residual[0] = aM.dot(up_);
  for (int i = 1; i < N; ++i) {
    const Vec3 rho = offset(u, i);
    const Vec3 rel = w2 * rho + (gravity(rM + rho, p.mu) - gM) + force.col(i) / model_.node_mass(i) -
                     force.col(0) / model_.node_mass(0);
    residual[2 * i - 1] = rel.dot(back_);
    residual[2 * i] = rel.dot(up_);
  }
}

State FullStaticProblem::seed(double pitch, double distance, double rate) const {
  const int N = model_.node_count();
  State u(dimension());
  u[0] = rate * mother_radius_;
  const double scale = distance / model_.parameters().length;
  double along = 0.0;
  for (int i = 1; i < N; ++i) {
    along += model_.natural_length(i);
    u[2 * i - 1] = scale * along * std::sin(pitch);
    u[2 * i] = -scale * along * std::cos(pitch);
  }
  return u;
}

State FullStaticProblem::state_at(const State& u) const {
  State x = State::Zero(model_.dimension());
  x.segment<3>(0) = mother_radius_ * up_;
  for (int i = 1; i < model_.node_count(); ++i) x.segment<3>(FullModel::position_index(i)) = offset(u, i);
  return x;
}

double FullStaticProblem::rounding_scale() const {
  const FullModel::Parameters& p = model_.parameters();
  double stiffest = 0.0;
  for (int i = 0; i < model_.node_count(); ++i) {
    double k = 0.0;
    if (i > 0) k += p.axial_stiffness / model_.natural_length(i);
    if (i + 1 < model_.node_count()) k += p.axial_stiffness / model_.natural_length(i + 1);
    stiffest = std::max(stiffest, k / model_.node_mass(i));
  }
  return std::numeric_limits<double>::epsilon() *
         (p.mu / (mother_radius_ * mother_radius_) + p.length * stiffest);
}

Eigen::VectorXd FullStaticProblem::tensions(const State& u) const {
  Eigen::VectorXd P(model_.segment_count());
  Vec3 prev = Vec3::Zero();
  for (int j = 1; j <= model_.segment_count(); ++j) {
    const Vec3 cur = offset(u, j);
    P[j - 1] = model_.parameters().axial_stiffness * ((cur - prev).norm() / model_.natural_length(j) - 1.0);
    prev = cur;
  }
  return P;
}

// --- modes --------------------------------------------------------------------------------

std::string_view to_string(ModeKind k) {
  switch (k) {
    case ModeKind::orbit: return "orbit";
    case ModeKind::pitch: return "pitch libration";
    case ModeKind::roll: return "out-of-plane libration";
    case ModeKind::longitudinal: return "longitudinal";
    case ModeKind::lateral_in_plane: return "in-plane string";
    case ModeKind::lateral_out_of_plane: return "out-of-plane string";
  }
  return "unknown";
}

ModeShape identify_mode(const FullModel& model, const State& x_rot, const Eigen::VectorXcd& vector) {
  using C = std::complex<double>;
  const int N = model.node_count();
  ModeShape m;
  const Eigen::Vector3cd dM = vector.segment<3>(0);
  double largest_rel = 0.0;
  for (int i = 1; i < N; ++i) largest_rel = std::max(largest_rel, vector.segment<3>(3 * i).norm());
  if (dM.norm() > largest_rel) {
    m.kind = ModeKind::orbit;
    return m;
  }
  const Vec3 rho_S = x_rot.segment<3>(FullModel::position_index(N - 1));
  const Vec3 e = Vec3(rho_S.x(), rho_S.y(), 0.0).normalized();
  const Vec3 z = Vec3::UnitZ();
  const Vec3 t = z.cross(e);
  // Remove the common phase: rotate so that the largest component is real.
  Eigen::Index imax = 0;
  vector.segment(3, 3 * (N - 1)).cwiseAbs().maxCoeff(&imax);
  const C phase = std::conj(vector[3 + imax]) / std::abs(vector[3 + imax]);
  std::vector<double> a(N), b(N), c(N), s(N);  // axial, in-plane transverse, out-of-plane; arc position
  double Ea = 0, Eb = 0, Ec = 0, ES = 0;
  for (int i = 1; i < N; ++i) {
    const Eigen::Vector3cd dv = vector.segment<3>(3 * i) * phase;
    // Eigen's a.dot(b) is aᴴb, so the real direction goes first.
    const C ca = e.cast<C>().dot(dv), cb = t.cast<C>().dot(dv), cc = z.cast<C>().dot(dv);
    const double mi = model.node_mass(i);
    a[i] = ca.real();
    b[i] = cb.real();
    c[i] = cc.real();
    s[i] = x_rot.segment<3>(FullModel::position_index(i)).dot(e);
    Ea += mi * std::norm(ca);
    Eb += mi * std::norm(cb);
    Ec += mi * std::norm(cc);
    if (i == N - 1) ES = mi * (std::norm(ca) + std::norm(cb) + std::norm(cc));
  }
  const double E = Ea + Eb + Ec;
  m.axial = Ea / E;
  m.in_plane = Eb / E;
  m.out_of_plane = Ec / E;
  m.sub_fraction = ES / E;
  const std::vector<double>* dominant = &a;
  if (m.axial >= m.in_plane && m.axial >= m.out_of_plane) {
    m.kind = ModeKind::longitudinal;
  } else {
    dominant = m.in_plane >= m.out_of_plane ? &b : &c;
    // Correlation with the rigid rotation δ ∝ s_i (mass-weighted).
    double num = 0, den1 = 0, den2 = 0;
    for (int i = 1; i < N; ++i) {
      const double mi = model.node_mass(i);
      num += mi * (*dominant)[i] * s[i];
      den1 += mi * (*dominant)[i] * (*dominant)[i];
      den2 += mi * s[i] * s[i];
    }
    m.rigidity = den1 > 0 && den2 > 0 ? num * num / (den1 * den2) : 0.0;
    const bool in_plane = dominant == &b;
    if (m.rigidity > 0.9) m.kind = in_plane ? ModeKind::pitch : ModeKind::roll;
    else m.kind = in_plane ? ModeKind::lateral_in_plane : ModeKind::lateral_out_of_plane;
  }
  double peak = 0.0;
  for (int i = 1; i < N; ++i) peak = std::max(peak, std::abs((*dominant)[i]));
  int sign = 0;
  for (int i = 1; i < N; ++i) {
    const double v = (*dominant)[i];
    if (std::abs(v) < 1e-3 * peak) continue;
    const int sv = v > 0 ? 1 : -1;
    if (sign != 0 && sv != sign) ++m.order;
    sign = sv;
  }
  return m;
}

}  // namespace tether
