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
  if (model.env_.heating) return false;  // the temperature rows are not in this structure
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
  const auto own_velocity = [&](int i) { return kinds_.own_velocity ? j.own_velocity[i] : Mat3::Zero().eval(); };
  const auto segment = [&](int s, double half) {  // K_s + a C_s ± ½ L_s
    Mat3 m = j.stiffness[s] + a * j.damping[s];
    if (kinds_.light) m += half * j.light[s];
    return m;
  };
  const auto upper = [&](int i) -> Mat3 { return -inverse_mass_[i] * segment(i, 0.5); };
  const auto lower = [&](int i) -> Mat3 { return -inverse_mass_[i] * segment(i - 1, -0.5); };
  const auto diagonal = [&](int i) -> Mat3 {
    Mat3 m = a * a * Mat3::Identity() - a * own_velocity(i) - j.own_position[i];
    if (i + 1 < N) m -= upper(i);
    if (i >= 1) m -= lower(i);
    return m;
  };
  const auto border_0 = [&](int i) -> Mat3 {  // S'(i, 0), i ≥ 1
    return -a * (own_velocity(i) - own_velocity(0)) - (j.own_position[i] - j.own_position[0]);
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
  schur.topLeftCorner<3, 3>() = a * a * Mat3::Identity() - a * own_velocity(0) - j.own_position[0];
  schur.topRightCorner<3, 3>() = upper_0;
  schur.bottomLeftCorner<3, 3>() = border_0(1);
  schur.bottomRightCorner<3, 3>() = diagonal(1) - upper_0;
  schur.bottomRows<3>().noalias() -= upper_1_ * border_solved_[2];
  schur_lu_.compute(schur);
  return schur_lu_.rcond() >= 1e-12;
}

// out = C' u: δA_i from δV_i = u_0 + u_i (u_0 for M) and each segment's δḋ, then rows i ≥ 1 less M's.
void FullModel::ShiftedSolver::damping_product(const double* u, double* out) const {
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
    const Vec3 df = linear_.damping[s] * rate;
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
  work_.resize(3 * N);
  double* const y = work_.data();
  damping_product(bp, y);
  for (int c = 0; c < 3 * N; ++c) y[c] = bv[c] + a * bp[c] - y[c];  // S' y_p = b_v + (a − C') b_p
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
  for (int c = 0; c < 3 * N; ++c) {  // y_v = a y_p − b_p, then y_p
    bv[c] = a * y[c] - bp[c];
    bp[c] = y[c];
  }
}

}  // namespace tether
