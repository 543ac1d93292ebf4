// Factorisations of the small fixed-size matrices the controller builds at construction and
// on an adaptive update (the terminal Riccati equation, the estimator's gain, the validator's
// definiteness rules), written as plain loops.
//
// Why not Eigen's LLT/PartialPivLU/SelfAdjointEigenSolver: for a matrix right-hand side, or a
// size above 3, they run blocked algorithms on dynamic-size blocks, and those link
// Eigen::internal::aligned_malloc (and alloca) into the image even when the sizes are fixed
// and small: a flight image of tsr_rt_create_in + step must reference no heap, and its stack
// bound must have no dynamic frame. These loops allocate nothing, throw nothing, and have a
// bounded number of iterations.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "tsr_rt/real.hpp"

namespace tsr_rt {

template <int N>
using SquareMat = Eigen::Matrix<Real, N, N>;

// A (in/out): symmetric (its lower triangle is read); on success its lower triangle is L with
// A = L L'. Returns false if A is not positive definite (a pivot <= 0 or not finite).
template <int N>
bool cholesky_in_place(SquareMat<N>& A) noexcept {
  for (int j = 0; j < N; ++j) {
    Real d = A(j, j);
    for (int k = 0; k < j; ++k) d -= A(j, k) * A(j, k);
    if (!(d > Real(0.0)) || !std::isfinite(d)) return false;
    const Real l = std::sqrt(d);
    A(j, j) = l;
    for (int i = j + 1; i < N; ++i) {
      Real s = A(i, j);
      for (int k = 0; k < j; ++k) s -= A(i, k) * A(j, k);
      A(i, j) = s / l;
    }
  }
  return true;
}

// L (in): the factor of cholesky_in_place (lower triangle); B (in/out): A^-1 B.
template <int N, int M>
void cholesky_solve(const SquareMat<N>& L, Eigen::Matrix<Real, N, M>& B) noexcept {
  for (int c = 0; c < M; ++c) {
    for (int i = 0; i < N; ++i) {
      Real s = B(i, c);
      for (int k = 0; k < i; ++k) s -= L(i, k) * B(k, c);
      B(i, c) = s / L(i, i);
    }
    for (int i = N - 1; i >= 0; --i) {
      Real s = B(i, c);
      for (int k = i + 1; k < N; ++k) s -= L(k, i) * B(k, c);
      B(i, c) = s / L(i, i);
    }
  }
}

// A = P^-1 L U with partial pivoting, in place: the factor and its row order.
template <int N>
struct LuFactor {
  SquareMat<N> lu;
  int perm[N];  // row perm[i] of A is row i of L U
  bool ok = false;  // false: a zero or non-finite pivot (A singular to working precision)

  explicit LuFactor(const SquareMat<N>& A) noexcept : lu(A) {
    for (int i = 0; i < N; ++i) perm[i] = i;
    for (int k = 0; k < N; ++k) {
      int p = k;
      for (int i = k + 1; i < N; ++i)
        if (std::abs(lu(i, k)) > std::abs(lu(p, k))) p = i;
      if (!(std::abs(lu(p, k)) > Real(0.0)) || !std::isfinite(lu(p, k))) return;
      if (p != k) {
        lu.row(p).swap(lu.row(k));
        const int t = perm[p];
        perm[p] = perm[k];
        perm[k] = t;
      }
      for (int i = k + 1; i < N; ++i) {
        const Real f = lu(i, k) / lu(k, k);
        lu(i, k) = f;
        for (int j = k + 1; j < N; ++j) lu(i, j) -= f * lu(k, j);
      }
    }
    ok = true;
  }

  // A^-1 B for B (in), M columns.
  template <int M>
  Eigen::Matrix<Real, N, M> solve(const Eigen::Matrix<Real, N, M>& B) const noexcept {
    Eigen::Matrix<Real, N, M> X;
    for (int c = 0; c < M; ++c) {
      for (int i = 0; i < N; ++i) {
        Real s = B(perm[i], c);
        for (int k = 0; k < i; ++k) s -= lu(i, k) * X(k, c);
        X(i, c) = s;
      }
      for (int i = N - 1; i >= 0; --i) {
        Real s = X(i, c);
        for (int k = i + 1; k < N; ++k) s -= lu(i, k) * X(k, c);
        X(i, c) = s / lu(i, i);
      }
    }
    return X;
  }
};

// Eigenvalues of a symmetric A (in; both triangles read, as symmetric), ascending, by cyclic
// Jacobi rotations: each sweep zeroes every off-diagonal entry once, and the off-diagonal mass
// falls quadratically, so kMaxSweeps bounds it far above what a 6 x 6 needs (about 6 sweeps).
template <int N>
Eigen::Matrix<Real, N, 1> symmetric_eigenvalues(SquareMat<N> A) noexcept {
  constexpr int kMaxSweeps = 50;
  A = (Real(0.5) * (A + A.transpose())).eval();
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    Real off = 0.0, diag = 0.0;
    for (int i = 0; i < N; ++i) {
      diag += A(i, i) * A(i, i);
      for (int j = i + 1; j < N; ++j) off += A(i, j) * A(i, j);
    }
    if (!(off > 1e-36 * diag) || !std::isfinite(off)) break;
    for (int p = 0; p < N; ++p)
      for (int q = p + 1; q < N; ++q) {
        if (A(p, q) == Real(0.0)) continue;
        // The rotation that zeroes A(p, q): t = tan(angle), the smaller root for stability.
        const Real theta = (A(q, q) - A(p, p)) / (Real(2.0) * A(p, q));
        const Real t = (theta >= Real(0.0) ? Real(1.0) : -Real(1.0)) / (std::abs(theta) + std::sqrt(theta * theta + Real(1.0)));
        const Real c = Real(1.0) / std::sqrt(t * t + Real(1.0)), s = t * c;
        for (int k = 0; k < N; ++k) {
          const Real akp = A(k, p), akq = A(k, q);
          A(k, p) = c * akp - s * akq;
          A(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < N; ++k) {
          const Real apk = A(p, k), aqk = A(q, k);
          A(p, k) = c * apk - s * aqk;
          A(q, k) = s * apk + c * aqk;
        }
      }
  }
  Eigen::Matrix<Real, N, 1> ev = A.diagonal();
  for (int i = 1; i < N; ++i)  // insertion sort: N <= 6
    for (int j = i; j > 0 && ev(j) < ev(j - 1); --j) {
      const Real t = ev(j);
      ev(j) = ev(j - 1);
      ev(j - 1) = t;
    }
  return ev;
}

}  // namespace tsr_rt
