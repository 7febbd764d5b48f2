#pragma once
// Sparse LU factorisation for repeated solves with one sparsity pattern: KLU (Davis &
// Palamadai Natarajan, ACM TOMS 37, 2010; SuiteSparse, Debian's libsuitesparse-dev), which
// orders once (block triangular form, then AMD within the blocks) and factorises each new set
// of values with partial pivoting. For the full tether model's W = I/(γh) − J (n = 132,
// 1.8e3 nonzeros) it factorises 3× faster than Eigen's SparseLU, whose supernodal set-up
// dominates at this size (results/BENCHMARKS.md).
#include <Eigen/SparseCore>
#include <memory>

namespace tether {

class SparseLu {
 public:
  using Sparse = Eigen::SparseMatrix<double>;  // compressed column storage, int indices
  SparseLu();
  ~SparseLu();
  SparseLu(SparseLu&&) noexcept;
  SparseLu& operator=(SparseLu&&) noexcept;
  SparseLu(const SparseLu&);  // a copy analyses afresh on its first factorise
  SparseLu& operator=(const SparseLu&);

  // Symbolic analysis of a's pattern (a compressed); factorise then needs that pattern.
  void analyse(const Sparse& a);
  // Numeric factorisation of a (the analysed pattern). Returns false when a is singular.
  bool factorise(const Sparse& a);
  // b ← a⁻¹ b with the last factorisation.
  void solve(Eigen::VectorXd& b) const;

 private:
  struct Klu;
  std::unique_ptr<Klu> klu_;
};

}  // namespace tether
