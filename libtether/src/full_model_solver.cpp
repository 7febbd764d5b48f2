// The full model's (a I − J)⁻¹ in J's own structure (full_model.hpp, ShiftedSolver).
//
// The blocks, in absolute coordinates first (A_i, X_i, V_i node i's acceleration, position and
// velocity; segment s joins nodes s and s + 1, d_s = X_{s+1} − X_s; K_s, C_s, L_s its stiffness,
// damping and light blocks, G_i, D_i node i's own ∂A_i/∂X_i and ∂A_i/∂V_i):
//   ∂A_s/∂d_s = (K_s + ½ L_s)/m_s,  ∂A_{s+1}/∂d_s = (−K_s + ½ L_s)/m_{s+1},
//   ∂A_s/∂ḋ_s = C_s/m_s,            ∂A_{s+1}/∂ḋ_s = −C_s/m_{s+1}.
// S = a² I − a C − K is block tridiagonal:
//   upper_i = S(i, i+1) = −(K_i + ½ L_i + a C_i)/m_i,
//   lower_i = S(i, i−1) = −(K_{i−1} − ½ L_{i−1} + a C_{i−1})/m_i,
//   diag_i  = a² I − a D_i − G_i − upper_i − lower_i  (a row's segment terms add to zero).
// Heating adds the temperatures T_s to the state: J's velocity rows gain the columns
// H = ∂A/∂T (segment s pulls as ∂f_s/∂T_s = t_s, thermal expansion), and the temperature rows
// are Θ = ∂Ṫ/∂X, with ∂Ṫ_s = h_s·δd_s + c_s·δr_c + θ_s δT_s (heat_stretch, heat_centre,
// heat_self; r_c the segment's centre), and no velocity columns. With D = diag(a − θ_s)
// (θ_s ≤ 0: the radiation's −4 T_s³ times positive constants; so a − θ_s ≥ a > 0) the
// temperatures are eliminated first,
//   y_T = D⁻¹ (b_T + Θ y_p),   (a² I − a C − K − H D⁻¹ Θ) y_p = b_v + (a − C) b_p + H D⁻¹ b_T,
// so K above stands for K + H D⁻¹ Θ: each segment's K_s gains t_s (h_s ± ½ c_s)ᵀ/(a − θ_s)
// (+ in upper_s, − in lower_{s+1}), and each node's G_i the row sums of those, which do not
// vanish: + t_i c_iᵀ/((a − θ_i) m_i) from its segment below, − t_{i−1} c_{i−1}ᵀ/((a − θ_{i−1}) m_i)
// from the one above. The structure is unchanged.
// In the Encke layout (rows i ≥ 1 are A_i − A_0, and δX_i = δr_M + δρ_i) it becomes S':
//   S'(0, 0) = a² I − a D_0 − G_0,   S'(0, 1) = upper_0,   S'(0, j ≥ 2) = 0,
//   S'(i, 0) = −a (D_i − D_0) − (G_i − G_0),   S'(i, 1) = S(i, 1) − upper_0,
//   S'(i, j ≥ 2) = S(i, j)   for i ≥ 1.
// The differences D_i − D_0 and G_i − G_0 are formed before a² I could round them away.
#include <cmath>

#include "tether/models/full_model.hpp"

namespace tether {

using forces::Mat3;

bool FullModel::ShiftedSolver::linearise(const FullModel& model, const State& x, double) {
  model.linearise(x, linear_);
  kinds_ = model.blocks_;
  inverse_mass_ = model.inverse_mass_;
  nodes_ = model.node_count();
  return true;
}

namespace {

// Inverts p unless it is nearly singular: |det p| below 1e-10 of the product of its rows' norms
// (Hadamard's bound, which |det| reaches for orthogonal rows).
bool invert(const Mat3& p, Mat3& inverse) {
  const double det = p.determinant();
  const double bound = p.row(0).norm() * p.row(1).norm() * p.row(2).norm();
  if (!(std::abs(det) >= 1e-10 * bound)) return false;
  inverse = p.inverse();
  return true;
}

}  // namespace

bool FullModel::ShiftedSolver::factorise(double a) {
  const int N = nodes_;
  a_ = a;
  const forces::JacobianBlocks& j = linear_;
  const bool heated = kinds_.temperature;
  if (heated) {
    thermal_scale_.resize(N - 1);
    for (int s = 0; s + 1 < N; ++s) thermal_scale_[s] = 1.0 / (a - j.heat_self[s]);  // D⁻¹
  }
  const auto own_velocity = [&](int i) { return kinds_.own_velocity ? j.own_velocity[i] : Mat3::Zero().eval(); };
  const auto own_position = [&](int i) {  // G_i, and with heating its segments' row sums
    Mat3 m = j.own_position[i];
    if (heated && i + 1 < N) m += (inverse_mass_[i] * thermal_scale_[i]) * j.thermal[i] * j.heat_centre[i].transpose();
    if (heated && i >= 1) m -= (inverse_mass_[i] * thermal_scale_[i - 1]) * j.thermal[i - 1] * j.heat_centre[i - 1].transpose();
    return m;
  };
  const auto segment = [&](int s, double half) {  // K_s + a C_s ± ½ L_s, and t_s (h_s ± ½ c_s)ᵀ/(a − θ_s)
    Mat3 m = j.stiffness[s] + a * j.damping[s];
    if (kinds_.light) m += half * j.light[s];
    if (heated) m += thermal_scale_[s] * j.thermal[s] * (j.heat_stretch[s] + half * j.heat_centre[s]).transpose();
    return m;
  };
  const auto upper = [&](int i) -> Mat3 { return -inverse_mass_[i] * segment(i, 0.5); };
  const auto lower = [&](int i) -> Mat3 { return -inverse_mass_[i] * segment(i - 1, -0.5); };
  const auto diagonal = [&](int i) -> Mat3 {
    Mat3 m = a * a * Mat3::Identity() - a * own_velocity(i) - own_position(i);
    if (i + 1 < N) m -= upper(i);
    if (i >= 1) m -= lower(i);
    return m;
  };
  const auto border_0 = [&](int i) -> Mat3 {  // S'(i, 0), i ≥ 1
    return -a * (own_velocity(i) - own_velocity(0)) - (own_position(i) - own_position(0));
  };
  const Mat3 upper_0 = upper(0);  // S(0, 1), the border column of node 1 in every row
  upper_1_ = upper(1);
  pivot_inverse_.resize(N);
  upper_solved_.resize(N);
  lower_solved_.resize(N);
  border_solved_.resize(N);

  // The tridiagonal part, nodes 2..N−1: P_k = diag_k − L_k Q_{k−1}, Q_k = P_k⁻¹ U_k, and the
  // border columns E_k = [S'(k, 0), S'(k, 1)] carried along: (T⁻¹ E) by forward and back substitution.
  for (int k = 2; k < N; ++k) {
    Mat3 pivot = diagonal(k);
    Border e;
    e.leftCols<3>() = border_0(k);
    e.rightCols<3>() = (k == 2 ? lower(2) : Mat3::Zero().eval()) - upper_0;
    Mat3 lower_k = Mat3::Zero();
    if (k > 2) {
      lower_k = lower(k);
      pivot.noalias() -= lower_k * upper_solved_[k - 1];
      e.noalias() -= lower_k * border_solved_[k - 1];
    }
    if (!invert(pivot, pivot_inverse_[k])) return false;
    lower_solved_[k].noalias() = pivot_inverse_[k] * lower_k;
    if (k + 1 < N) upper_solved_[k].noalias() = pivot_inverse_[k] * upper(k);
    border_solved_[k].noalias() = pivot_inverse_[k] * e;
  }
  for (int k = N - 2; k >= 2; --k) border_solved_[k].noalias() -= upper_solved_[k] * border_solved_[k + 1];

  // The 6 × 6 Schur complement of the border, rows 0 and 1 (row 1 meets the tridiagonal part at node 2).
  Mat6 schur;
  schur.topLeftCorner<3, 3>() = a * a * Mat3::Identity() - a * own_velocity(0) - own_position(0);
  schur.topRightCorner<3, 3>() = upper_0;
  schur.bottomLeftCorner<3, 3>() = border_0(1);
  schur.bottomRightCorner<3, 3>() = diagonal(1) - upper_0;
  schur.bottomRows<3>().noalias() -= upper_1_ * border_solved_[2];
  schur_lu_.compute(schur);
  return schur_lu_.rcond() >= 1e-12;
}

// out = C' u − H' D⁻¹ u_T (primes: in the Encke layout): δA_i from δV_i = u_0 + u_i (u_0 for
// M) and each segment's δḋ, and with heating from δT_s = u_T,s/(a − θ_s), then rows i ≥ 1 less M's.
void FullModel::ShiftedSolver::coupling_product(const double* u, const double* u_t, double* out) const {
  const int N = nodes_;
  using V = Eigen::Map<const Vec3>;
  using W = Eigen::Map<Vec3>;
  const V u0(u);
  for (int i = 0; i < N; ++i) {
    if (kinds_.own_velocity)
      W(out + 3 * i) = linear_.own_velocity[i] * (i ? Vec3(u0 + V(u + 3 * i)) : Vec3(u0));
    else
      W(out + 3 * i).setZero();
  }
  for (int s = 0; s + 1 < N; ++s) {
    const Vec3 rate = s ? Vec3(V(u + 3 * (s + 1)) - V(u + 3 * s)) : Vec3(V(u + 3));
    Vec3 df = linear_.damping[s] * rate;
    if (kinds_.temperature) df -= (thermal_scale_[s] * u_t[s]) * linear_.thermal[s];
    W(out + 3 * s) += inverse_mass_[s] * df;
    W(out + 3 * (s + 1)) -= inverse_mass_[s + 1] * df;
  }
  const Vec3 a0 = V(out);
  for (int i = 1; i < N; ++i) W(out + 3 * i) -= a0;
}

void FullModel::ShiftedSolver::solve(State& b) const {
  const int N = nodes_;
  const double a = a_;
  double* const bp = b.data();
  double* const bv = b.data() + 3 * N;
  double* const bt = b.data() + 6 * N;  // the temperatures (heating only)
  work_.resize(3 * N);
  double* const y = work_.data();
  coupling_product(bp, bt, y);
  for (int c = 0; c < 3 * N; ++c) y[c] = bv[c] + a * bp[c] - y[c];  // S' y_p = b_v + (a − C') b_p + H' D⁻¹ b_T
  using V = Eigen::Map<Vec3>;
  // w = T⁻¹ y over nodes 2..N−1, in place. Forward as w_k = P_k⁻¹ y_k − (P_k⁻¹ L_k) w_{k−1}: one
  // 3 × 3 product per node on the chain from node to node, whose latency sets the time.
  for (int k = 2; k < N; ++k) {
    Vec3 r = pivot_inverse_[k] * V(y + 3 * k);
    if (k > 2) r.noalias() -= lower_solved_[k] * V(y + 3 * (k - 1));
    V(y + 3 * k) = r;
  }
  for (int k = N - 2; k >= 2; --k) V(y + 3 * k) -= upper_solved_[k] * V(y + 3 * (k + 1));
  Eigen::Matrix<double, 6, 1> border = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(y);
  border.tail<3>().noalias() -= upper_1_ * V(y + 6);
  const Eigen::Matrix<double, 6, 1> z_border = schur_lu_.solve(border);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> y_border(y);
  y_border = z_border;
  for (int k = 2; k < N; ++k) V(y + 3 * k).noalias() -= border_solved_[k] * z_border;
  if (kinds_.temperature) {  // y_T = D⁻¹ (b_T + Θ' y_p), δd and δr_c from the relative coordinates
    for (int s = 0; s + 1 < N; ++s) {
      Vec3 stretch = V(y + 3 * (s + 1)), centre = V(y) + 0.5 * V(y + 3 * (s + 1));
      if (s) {
        stretch -= V(y + 3 * s);
        centre += 0.5 * V(y + 3 * s);
      }
      bt[s] = thermal_scale_[s] * (bt[s] + linear_.heat_stretch[s].dot(stretch) + linear_.heat_centre[s].dot(centre));
    }
  }
  for (int c = 0; c < 3 * N; ++c) {  // y_v = a y_p − b_p, then y_p
    bv[c] = a * y[c] - bp[c];
    bp[c] = y[c];
  }
}

}  // namespace tether
