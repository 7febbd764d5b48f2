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

// ∂g/∂R of point-mass gravity g = −μ R/|R|³: −μ/|R|³ (I − 3 R̂ R̂ᵀ) [1/s²].
Mat3 gravity_gradient(const Vec3& R, double mu) {
  const double r = R.norm();
  const Vec3 u = R / r;
  return (-mu / (r * r * r)) * (Mat3::Identity() - 3.0 * u * u.transpose());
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

// Absolute accelerations A_i (inertial) of every node, differentiated with respect to the
// rotating-frame state; then v̇_M = A_0 + frame terms, ρ̈_i = A_i − A_0 + frame terms.
// The segment extension rate d·Δv is the same in both frames (d·(Ω × d) = 0), so the
// tether's damping adds no Ω-dependent position terms.
Matrix RotatingFrame::jacobian(const State& x, double) const {
  const int N = model_.node_count();
  const FullModel::Parameters& p = model_.parameters();
  const Eigen::Index n = dimension();
  Matrix dA = Matrix::Zero(3 * N, n);  // ∂A_i/∂x
  auto P = [](int i) { return FullModel::position_index(i); };
  auto V = [&](int i) { return model_.velocity_index(i); };
  const Vec3 rM = x.segment<3>(0);
  for (int i = 0; i < N; ++i) {
    const Vec3 R = i == 0 ? rM : Vec3(rM + x.segment<3>(P(i)));
    const Mat3 G = gravity_gradient(R, p.mu);
    dA.block<3, 3>(3 * i, P(0)) += G;
    if (i > 0) dA.block<3, 3>(3 * i, P(i)) += G;
  }
  for (int j = 1; j < N; ++j) {
    const Vec3 d = x.segment<3>(P(j)) - (j > 1 ? Vec3(x.segment<3>(P(j - 1))) : Vec3::Zero());
    const Vec3 w = x.segment<3>(V(j)) - (j > 1 ? Vec3(x.segment<3>(V(j - 1))) : Vec3::Zero());
    const double ell = d.norm(), natural = model_.natural_length(j), EA = p.axial_stiffness, alpha = p.damping;
    const double strain = ell / natural - 1.0;
    if (strain < -1e-9) continue;  // clearly slack: no force, no stiffness
    const Vec3 u = d / ell;
    const double rate = d.dot(w) / ell;  // ℓ̇
    const double tension = EA * (strain + alpha * rate / natural);
    const Vec3 dP_dd = (EA / natural) * (u + alpha * (w / ell - (d.dot(w) / (ell * ell * ell)) * d));
    const Mat3 Kd = (tension / ell) * (Mat3::Identity() - u * u.transpose()) + u * dP_dd.transpose();
    const Mat3 Kw = (EA * alpha / natural) * (u * u.transpose());
    // f = P d/ℓ pulls node j−1 by +f and node j by −f; d = ρ_j − ρ_{j−1} (ρ_0 ≡ 0).
    for (int node : {j - 1, j}) {
      const double sign = (node == j - 1 ? 1.0 : -1.0) / model_.node_mass(node);
      dA.block<3, 3>(3 * node, P(j)) += sign * Kd;
      dA.block<3, 3>(3 * node, V(j)) += sign * Kw;
      if (j > 1) {
        dA.block<3, 3>(3 * node, P(j - 1)) -= sign * Kd;
        dA.block<3, 3>(3 * node, V(j - 1)) -= sign * Kw;
      }
    }
  }
  const Mat3 W = skew(omega());
  Matrix J = Matrix::Zero(n, n);
  for (int i = 0; i < N; ++i) {
    J.block<3, 3>(P(i), V(i)) = Mat3::Identity();
    J.block(V(i), 0, 3, n) = dA.middleRows(3 * i, 3);
    if (i > 0) J.block(V(i), 0, 3, n) -= dA.middleRows(0, 3);
    J.block<3, 3>(V(i), V(i)) += -2.0 * W;
    J.block<3, 3>(V(i), P(i)) += -W * W;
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
