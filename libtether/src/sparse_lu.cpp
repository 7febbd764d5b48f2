#include "tether/sparse_lu.hpp"

#include <klu.h>

#include <stdexcept>

namespace tether {

struct SparseLu::Klu {
  klu_common common;
  klu_symbolic* symbolic = nullptr;
  klu_numeric* numeric = nullptr;
  int n = 0;

  Klu() { klu_defaults(&common); }
  ~Klu() { release(); }
  void release() {
    if (numeric) klu_free_numeric(&numeric, &common);
    if (symbolic) klu_free_symbolic(&symbolic, &common);
  }
};

SparseLu::SparseLu() : klu_(std::make_unique<Klu>()) {}
SparseLu::~SparseLu() = default;
SparseLu::SparseLu(SparseLu&&) noexcept = default;
SparseLu& SparseLu::operator=(SparseLu&&) noexcept = default;
SparseLu::SparseLu(const SparseLu&) : klu_(std::make_unique<Klu>()) {}
SparseLu& SparseLu::operator=(const SparseLu& other) {
  if (this != &other) klu_ = std::make_unique<Klu>();
  return *this;
}

void SparseLu::analyse(const Sparse& a) {
  if (!a.isCompressed() || a.rows() != a.cols()) throw std::invalid_argument("SparseLu: a square compressed matrix");
  klu_->release();
  klu_->n = static_cast<int>(a.rows());
  klu_->symbolic = klu_analyze(klu_->n, const_cast<int*>(a.outerIndexPtr()), const_cast<int*>(a.innerIndexPtr()),
                               &klu_->common);
  if (!klu_->symbolic) throw std::runtime_error("SparseLu: KLU's analysis failed");
}

// After the first factorisation, klu_refactor reuses its pivot order and memory (no allocation);
// when those pivots have become poor (KLU's reciprocal pivot ratio below 1e-10) or zero, the
// values are factorised afresh with new pivots.
bool SparseLu::factorise(const Sparse& a) {
  if (!klu_->symbolic || a.rows() != klu_->n) analyse(a);
  int* columns = const_cast<int*>(a.outerIndexPtr());
  int* rows = const_cast<int*>(a.innerIndexPtr());
  double* values = const_cast<double*>(a.valuePtr());
  klu_common& common = klu_->common;
  if (klu_->numeric && klu_refactor(columns, rows, values, klu_->symbolic, klu_->numeric, &common) &&
      klu_rcond(klu_->symbolic, klu_->numeric, &common) && common.rcond > 1e-10)
    return true;
  if (klu_->numeric) klu_free_numeric(&klu_->numeric, &common);
  klu_->numeric = klu_factor(columns, rows, values, klu_->symbolic, &common);
  return klu_->numeric != nullptr && common.status == KLU_OK;
}

void SparseLu::solve(Eigen::VectorXd& b) const {
  klu_solve(klu_->symbolic, klu_->numeric, klu_->n, 1, b.data(), &klu_->common);
}

}  // namespace tether
