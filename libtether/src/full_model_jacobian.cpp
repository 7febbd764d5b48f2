// The full model's exact Jacobian (full_model.hpp, "exact linearisation").
//
// The derivatives are taken in absolute coordinates, per node and per segment, then mapped to
// the state's Encke layout: with X_i = r_M + ρ_i (X_0 = r_M) and the absolute accelerations
// A_i, the state's rates are A_0 for M and A_i − A_0 for the others, so
//   δA_i = ∂A_i/∂X_i δX_i + ∂A_i/∂V_i δV_i + Σ_segments at i (± δf + ½ δF_s)/m_i,
// with each segment's δd = δρ_j − δρ_{j−1} taken from the relative coordinates directly (not
// as a difference of absolute ones, which would lose the tether's scale to M's 6.7e6 m).
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "tether/models/full_model.hpp"

namespace tether {

using forces::JacobianBlocks;

// Each switched-on component fills its blocks (full_model_forces.hpp), from one geometry pass;
// the pattern and the product below read the kinds they declare (blocks_), not the switches.
void FullModel::linearise(const State& x, JacobianBlocks& b) const {
  thread_local forces::Geometry g;
  measure(x, g);
  if (static_cast<int>(b.own_position.size()) != node_count()) b.resize(node_count());
  gravity_.linearise(g, b);
  if (blocks_.own_velocity) std::fill(b.own_velocity.begin(), b.own_velocity.end(), forces::Mat3::Zero());
  tension_.linearise(g, env_.heating ? &heating_.natural_slope() : nullptr, b);
  if (env_.drag) drag_.linearise(g, inverse_mass_, b);
  if (env_.solar_pressure) solar_pressure_.linearise(g, b);
  if (env_.heating) heating_.linearise(g, b);
}

// The product on transposed directions, vt = vᵀ (K × n) to jt = (J v)ᵀ: each state component's
// K values are contiguous, so that every block product, (K × 3)·(3 × 3), vectorises across the
// directions, in fixed-size code for the slices below.
template <int K>
void FullModel::apply_transposed(const JacobianBlocks& l, const Eigen::Ref<const Eigen::Matrix<double, K, Eigen::Dynamic>>& vt,
                                 Eigen::Ref<Eigen::Matrix<double, K, Eigen::Dynamic>> jt) const {
  const int N = node_count(), S = N - 1;
  const Eigen::Index vel = velocity_index(0), temp = 6 * N;
  thread_local Eigen::Matrix<double, K, Eigen::Dynamic> da;  // δAᵀ, 3 columns per node [m/s²]
  Eigen::Matrix<double, K, 3> dx(vt.rows(), 3), dd(vt.rows(), 3), df(vt.rows(), 3);
  da.resize(vt.rows(), 3 * N);
  const auto position = [&](int i) { return vt.template middleCols<3>(position_index(i)); };
  const auto velocity = [&](int i) { return vt.template middleCols<3>(velocity_index(i)); };
  for (int i = 0; i < N; ++i) {  // δA_i = ∂A_i/∂X_i δX_i + ∂A_i/∂V_i δV_i, δX_i = δr_M + δρ_i
    dx = position(0);
    if (i) dx += position(i);
    da.template middleCols<3>(3 * i).noalias() = dx * l.own_position[i].transpose();
    if (!blocks_.own_velocity) continue;
    dx = velocity(0);
    if (i) dx += velocity(i);
    da.template middleCols<3>(3 * i).noalias() += dx * l.own_velocity[i].transpose();
  }
  for (int s = 0; s < S; ++s) {  // segment s + 1 joins nodes s and s + 1; δd = δρ_{s+1} − δρ_s
    dd = position(s + 1);
    if (s) dd -= position(s);
    dx = velocity(s + 1);
    if (s) dx -= velocity(s);
    df.noalias() = dd * l.stiffness[s].transpose();
    df.noalias() += dx * l.damping[s].transpose();
    if (blocks_.temperature) df.noalias() += vt.col(temp + s) * l.thermal[s].transpose();
    da.template middleCols<3>(3 * s) += inverse_mass_[s] * df;
    da.template middleCols<3>(3 * (s + 1)) -= inverse_mass_[s + 1] * df;
    if (blocks_.light) {
      df.noalias() = 0.5 * dd * l.light[s].transpose();
      da.template middleCols<3>(3 * s) += inverse_mass_[s] * df;
      da.template middleCols<3>(3 * (s + 1)) += inverse_mass_[s + 1] * df;
    }
    if (blocks_.temperature) {
      dx = position(0) + 0.5 * position(s + 1);  // δr_c
      if (s) dx += 0.5 * position(s);
      jt.col(temp + s).noalias() = dd * l.heat_stretch[s];
      jt.col(temp + s).noalias() += dx * l.heat_centre[s];
      jt.col(temp + s) += l.heat_self[s] * vt.col(temp + s);
    }
  }
  jt.leftCols(vel) = vt.middleCols(vel, vel);  // ṙ = v
  jt.template middleCols<3>(vel) = da.template leftCols<3>();
  for (int i = 1; i < N; ++i)
    jt.template middleCols<3>(velocity_index(i)) = da.template middleCols<3>(3 * i) - da.template leftCols<3>();
}

// Fixed-size slices of 4 directions, then of 2, read in place: in the x86-64-v3 build each
// slice's k × 3 blocks are one AVX2 register per column, and its intermediates stay in L1. A
// last odd direction is gathered into a contiguous row. Against the dynamic-size block code
// and one direction at a time (results/BENCHMARKS.md "The product in slices"): 1.54× at
// k = 4, 1.9× at k = 8, 1.27× for the 132-exponent spectrum.
void FullModel::apply_to_transposed(const JacobianBlocks& l, const Eigen::Ref<const Matrix>& vt,
                                    Eigen::Ref<Matrix> jvt) const {
  Eigen::Index c = 0;
  for (; c + 4 <= vt.rows(); c += 4) apply_transposed<4>(l, vt.middleRows<4>(c), jvt.middleRows<4>(c));
  if (c + 2 <= vt.rows()) {
    apply_transposed<2>(l, vt.middleRows<2>(c), jvt.middleRows<2>(c));
    c += 2;
  }
  if (c < vt.rows()) {
    thread_local Eigen::RowVectorXd row, product;
    product.resize(vt.cols());
    row = vt.row(c);
    apply_transposed<1>(l, row, product);
    jvt.row(c) = product;
  }
}

// jv = J v through the transposed product.
void FullModel::apply(const JacobianBlocks& l, const Eigen::Ref<const Matrix>& v, Eigen::Ref<Matrix> jv) const {
  thread_local Matrix vt, jt;
  vt = v.transpose();
  jt.resize(vt.rows(), vt.cols());
  apply_to_transposed(l, vt, jt);
  jv = jt.transpose();
}

void FullModel::jacobian_product(const State& x, double, const Eigen::Ref<const Matrix>& v,
                                 Eigen::Ref<Matrix> jv) const {
  thread_local JacobianBlocks l;
  linearise(x, l);
  apply(l, v, jv);
}

void FullModel::transposed_jacobian_product(const State& x, double, const Eigen::Ref<const Matrix>& vt,
                                            Eigen::Ref<Matrix> jvt) const {
  thread_local JacobianBlocks l;
  linearise(x, l);
  apply_to_transposed(l, vt, jvt);
}

FullModel::SparseMatrix FullModel::build_jacobian_pattern() const {
  const int N = node_count(), S = N - 1;
  const Eigen::Index n = dimension();
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> mask = Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>::Zero(n, n);
  const auto mark = [&](Eigen::Index row, Eigen::Index rows, Eigen::Index col, Eigen::Index cols) {
    mask.block(row, col, rows, cols).setConstant(true);
  };
  const auto T = [&](int segment) { return temperature_index(segment); };
  for (int i = 0; i < N; ++i) {
    const Eigen::Index p = position_index(i), v = velocity_index(i);
    for (int c = 0; c < 3; ++c) mask(p + c, v + c) = true;
    mark(v, 3, position_index(0), 3);
    for (int j = std::max(1, i - 1); j <= std::min(N - 1, i + 1); ++j) {
      mark(v, 3, position_index(j), 3);
      mark(v, 3, velocity_index(j), 3);
    }
    if (i >= 1) {
      mark(v, 3, position_index(1), 3);
      mark(v, 3, velocity_index(1), 3);
    }
    if (blocks_.own_velocity) {
      mark(v, 3, velocity_index(0), 3);
      mark(v, 3, v, 3);
    }
    if (blocks_.temperature) {
      if (i >= 1) mark(v, 3, T(i), 1);
      if (i + 1 <= S) mark(v, 3, T(i + 1), 1);
      if (i >= 1) mark(v, 3, T(1), 1);
    }
  }
  if (blocks_.temperature) {
    for (int j = 1; j <= S; ++j) {
      mark(T(j), 1, position_index(0), 3);
      if (j - 1 >= 1) mark(T(j), 1, position_index(j - 1), 3);
      mark(T(j), 1, position_index(j), 3);
      mask(T(j), T(j)) = true;
    }
  }
  std::vector<Eigen::Triplet<double>> entries;
  for (Eigen::Index c = 0; c < n; ++c)
    for (Eigen::Index r = 0; r < n; ++r)
      if (mask(r, c)) entries.emplace_back(r, c, 1.0);
  SparseMatrix pattern(n, n);
  pattern.setFromTriplets(entries.begin(), entries.end());
  return pattern;
}

// Column colouring of the pattern (Curtis, Powell & Reid, J. Inst. Maths Applics 13, 1974):
// columns that share no row get one colour, greedily in column order, so that J·E, E the
// n × colours seed matrix with E(c, colour(c)) = 1, holds every entry of J once:
// J(r, c) = (J E)(r, colour(c)). The tether's band and M's dense columns need about 30
// colours for any n, against n columns for J·I.
void FullModel::colour_jacobian_columns() {
  const Eigen::Index n = dimension();
  const Eigen::SparseMatrix<double, Eigen::RowMajor> rows = pattern_;
  std::vector<int> colour(static_cast<std::size_t>(n), -1);
  std::vector<Eigen::Index> used_by;  // used_by[k] == c: colour k is taken by a neighbour of column c
  int colours = 0;
  for (Eigen::Index c = 0; c < n; ++c) {
    used_by.assign(static_cast<std::size_t>(colours) + 1, -1);
    for (SparseMatrix::InnerIterator r(pattern_, c); r; ++r)
      for (decltype(rows)::InnerIterator other(rows, r.row()); other; ++other) {
        const int k = colour[static_cast<std::size_t>(other.col())];
        if (k >= 0) used_by[static_cast<std::size_t>(k)] = c;
      }
    int k = 0;
    while (used_by[static_cast<std::size_t>(k)] == c) ++k;
    colour[static_cast<std::size_t>(c)] = k;
    colours = std::max(colours, k + 1);
  }
  colour_ = Eigen::Map<const Eigen::VectorXi>(colour.data(), n);
  seed_ = Matrix::Zero(n, colours);
  for (Eigen::Index c = 0; c < n; ++c) seed_(c, colour_[c]) = 1.0;
}

// J·E by the product (one formula for J and for J·V), read into the pattern.
FullModel::SparseMatrix FullModel::jacobian(const State& x, double) const {
  thread_local Matrix compressed;
  compressed.resize(dimension(), seed_.cols());
  jacobian_product(x, 0.0, seed_, compressed);
  SparseMatrix j = pattern_;
  for (Eigen::Index c = 0; c < j.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(j, c); it; ++it) it.valueRef() = compressed(it.row(), colour_[c]);
  return j;
}

const Eigen::VectorXcd& FullModel::reference_spectrum() const {
  std::call_once(reference_spectrum_->computed, [this] {
    const Eigen::EigenSolver<Matrix> solver(Matrix(jacobian(initial_state(0.0, 0.0), 0.0)), false);
    if (solver.info() != Eigen::Success)
      throw std::runtime_error("the full model's reference spectrum: the eigenvalue iteration did not converge (n = " +
                               std::to_string(p_.beads) + ")");
    reference_spectrum_->values = solver.eigenvalues();
  });
  return reference_spectrum_->values;
}

}  // namespace tether
