#pragma once
// Householder reflections on raw column-major storage, for the native
// solver's small dense blocks (n of a few to a few tens), where Eigen's
// block expressions cost more in dispatch than in arithmetic. Same
// convention as Eigen: H = I − τ v vᵀ with v = (1, essential).
// Internal to src/solvers (and tests/test-native.cpp, which checks them).

#include <Eigen/Core>
#include <cmath>
#include <limits>

namespace hqp::householder {

/// Σ a[i] b[i]: plain below 8 entries, four interleaved partial sums above
/// (which the compiler vectorises for the instruction set of the caller).
inline double dot(const double* a, const double* b, int len) {
  if (len < 8) {
    double s = 0.0;
    for (int i = 0; i < len; ++i) s += a[i] * b[i];
    return s;
  }
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  int i = 0;
  for (; i + 4 <= len; i += 4) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
    s3 += a[i + 3] * b[i + 3];
  }
  for (; i < len; ++i) s0 += a[i] * b[i];
  return (s0 + s2) + (s1 + s3);
}

/// x[0..len): on return x[0] = β (H x = β e₁), x[1..len) the essential part.
inline double make(double* x, int len) {
  const double tail = dot(x + 1, x + 1, len - 1);
  const double c0 = x[0];
  if (tail <= std::numeric_limits<double>::min()) {
    for (int i = 1; i < len; ++i) x[i] = 0.0;
    return 0.0;
  }
  double beta = std::sqrt(c0 * c0 + tail);
  if (c0 >= 0.0) beta = -beta;
  const double s = 1.0 / (c0 - beta);
  for (int i = 1; i < len; ++i) x[i] *= s;
  x[0] = beta;
  return (beta - c0) / beta;
}

/// A (rows x cols, leading dimension lda) := H A; ess has rows − 1 entries.
inline void applyLeft(double* A, int lda, int rows, int cols, const double* ess, double tau) {
  if (tau == 0.0) return;
  for (int c = 0; c < cols; ++c) {
    double* a = A + static_cast<long>(c) * lda;
    const double s = tau * (a[0] + dot(ess, a + 1, rows - 1));
    a[0] -= s;
    for (int i = 1; i < rows; ++i) a[i] -= s * ess[i - 1];
  }
}

/// applyLeft on vectors of W doubles (GCC's and Clang's vector extensions:
/// W = 2 is SSE2 or NEON; W = 4 wants AVX2, a caller compiled for it), four
/// columns at a time: each load of ess serves four columns, and four sums
/// run side by side. The same arithmetic but for the order of the sums.
template <int W>
struct Doubles;  // W doubles, loaded and stored unaligned
template <>
struct Doubles<2> {
  typedef double type __attribute__((vector_size(16), aligned(8)));
};
template <>
struct Doubles<4> {
  typedef double type __attribute__((vector_size(32), aligned(8)));
};

/// One reflection on G columns side by side (G sums in flight), column(c + g)
/// the first entry of each; every column gets the same sums in the same order.
template <int W, int G, class Column>
[[gnu::always_inline]] inline void applyLeftColumns(Column column, int c, int m, const double* ess, double tau) {
  using V = typename Doubles<W>::type;  // no function takes or returns one (their ABI differs by instruction set)
#define HQP_LD(p) (*reinterpret_cast<const V*>(p))
#define HQP_ST(p) (*reinterpret_cast<V*>(p))
  double* a[G];
  V acc[G];
  for (int g = 0; g < G; ++g) {
    a[g] = column(c + g) + 1;
    acc[g] = V{};
  }
  int i = 0;
  for (; i + W <= m; i += W) {
    const V e = HQP_LD(ess + i);
    for (int g = 0; g < G; ++g) acc[g] += e * HQP_LD(a[g] + i);
  }
  double s[G];
  for (int g = 0; g < G; ++g) {
    if constexpr (W == 4)
      s[g] = a[g][-1] + ((acc[g][0] + acc[g][2]) + (acc[g][1] + acc[g][3]));
    else
      s[g] = a[g][-1] + (acc[g][0] + acc[g][1]);
  }
  for (; i < m; ++i) {
    const double e = ess[i];
    for (int g = 0; g < G; ++g) s[g] += e * a[g][i];
  }
  for (int g = 0; g < G; ++g) {
    s[g] *= tau;
    a[g][-1] -= s[g];
  }
  for (i = 0; i + W <= m; i += W) {
    const V e = HQP_LD(ess + i);
    for (int g = 0; g < G; ++g) HQP_ST(a[g] + i) = HQP_LD(a[g] + i) - s[g] * e;
  }
  for (; i < m; ++i) {
    const double e = ess[i];
    for (int g = 0; g < G; ++g) a[g][i] -= s[g] * e;
  }
#undef HQP_LD
#undef HQP_ST
}

/// column(c) gives column c's first entry, c < cols: four columns at a
/// time, then two, then one.
template <int W, class Column>
[[gnu::always_inline]] inline void applyLeftWideTo(Column column, int rows, int cols, const double* ess, double tau) {
  if (tau == 0.0) return;
  const int m = rows - 1;  // below the first entry, where ess applies
  int c = 0;
  for (; c + 4 <= cols; c += 4) applyLeftColumns<W, 4>(column, c, m, ess, tau);
  if (c + 2 <= cols) {
    applyLeftColumns<W, 2>(column, c, m, ess, tau);
    c += 2;
  }
  if (c < cols) applyLeftColumns<W, 1>(column, c, m, ess, tau);
}

template <int W>
[[gnu::always_inline]] inline void applyLeftWide(double* A, int lda, int rows, int cols, const double* ess,
                                                 double tau) {
  applyLeftWideTo<W>(
      [=](int c) __attribute__((always_inline)) { return A + static_cast<long>(c) * lda; }, rows, cols, ess, tau);
}

/// applyLeftWide on the columns idx[0..count) of A.
template <int W>
[[gnu::always_inline]] inline void applyLeftWideAt(double* A, int lda, int rows, const int* idx, int count,
                                                   const double* ess, double tau) {
  applyLeftWideTo<W>(
      [=](int c) __attribute__((always_inline)) { return A + static_cast<long>(idx[c]) * lda; }, rows, count, ess, tau);
}

/// W (rows x cols, leading dimension ldw) := W H; ess has cols − 1 entries,
/// tmp room for rows.
inline void applyRight(double* W, int ldw, int rows, int cols, const double* ess, double tau, double* tmp) {
  if (tau == 0.0) return;
  for (int r = 0; r < rows; ++r) tmp[r] = W[r];
  for (int c = 1; c < cols; ++c) {
    const double e = ess[c - 1];
    const double* w = W + static_cast<long>(c) * ldw;
    for (int r = 0; r < rows; ++r) tmp[r] += e * w[r];
  }
  for (int r = 0; r < rows; ++r) W[r] -= tau * tmp[r];
  for (int c = 1; c < cols; ++c) {
    const double e = tau * ess[c - 1];
    double* w = W + static_cast<long>(c) * ldw;
    for (int r = 0; r < rows; ++r) w[r] -= e * tmp[r];
  }
}

/// x[0..n) := R⁻¹ b, R upper triangular (n x n, leading dimension ld): back
/// substitution; x may be b.
inline void solveUpper(const double* R, int ld, int n, const double* b, double* x) {
  for (int j = n - 1; j >= 0; --j) {
    double v = b[j];
    for (int i = j + 1; i < n; ++i) v -= R[j + static_cast<long>(i) * ld] * x[i];
    x[j] = v / R[j + static_cast<long>(j) * ld];
  }
}

/// Householder QR with column pivoting of A (rows x cols, lda), in place,
/// stopping at the first pivot of norm <= tol (<= tolKeep for the first
/// `keep` pivots: a rank kept with hysteresis): returns that rank. perm gets
/// the column order, tau the coefficients; R is on and above the diagonal.
/// Always inlined, so it runs with its caller's instruction set; W > 0: its
/// reflections by applyLeftWide<W>. With work (2 cols entries) the columns'
/// norms are downdated from step to step (recomputed where that lost half
/// the digits, as LAPACK's xLAQP2), else recomputed every step; the pivot's
/// own norm, which decides the rank, is computed either way.
template <int W = 0>
[[gnu::always_inline]] inline int qrcp(double* A, int lda, int rows, int cols, double tol, int* perm, double* tau,
                                       int keep = 0, double tolKeep = 0.0, double* work = nullptr) {
  for (int j = 0; j < cols; ++j) perm[j] = j;
  double *nrm = work, *ref = work ? work + cols : nullptr;  // squared norms below row j; at their last computation
  if (work)
    for (int c = 0; c < cols; ++c) {
      const double* a = A + static_cast<long>(c) * lda;
      nrm[c] = ref[c] = dot(a, a, rows);
    }
  const int steps = rows < cols ? rows : cols;
  for (int j = 0; j < steps; ++j) {
    int p = j;
    double best = -1.0;
    for (int c = j; c < cols; ++c) {
      const double* a = A + static_cast<long>(c) * lda;
      const double v = work ? nrm[c] : dot(a + j, a + j, rows - j);
      if (v > best) {
        best = v;
        p = c;
      }
    }
    if (work) {
      const double* a = A + static_cast<long>(p) * lda;
      best = dot(a + j, a + j, rows - j);
    }
    if (std::sqrt(best) <= (j < keep ? tolKeep : tol)) return j;
    double* aj = A + static_cast<long>(j) * lda;
    if (p != j) {
      double* ap = A + static_cast<long>(p) * lda;
      for (int i = 0; i < rows; ++i) {
        const double t = aj[i];
        aj[i] = ap[i];
        ap[i] = t;
      }
      const int t = perm[j];
      perm[j] = perm[p];
      perm[p] = t;
      if (work) {
        nrm[p] = nrm[j];
        ref[p] = ref[j];
      }
    }
    tau[j] = make(aj + j, rows - j);
    if (j + 1 < cols) {
      if constexpr (W > 0)
        applyLeftWide<W>(aj + lda + j, lda, rows - j, cols - j - 1, aj + j + 1, tau[j]);
      else
        applyLeft(aj + lda + j, lda, rows - j, cols - j - 1, aj + j + 1, tau[j]);
    }
    if (work)
      for (int c = j + 1; c < cols; ++c) {
        const double* a = A + static_cast<long>(c) * lda;
        nrm[c] -= a[j] * a[j];
        if (!(nrm[c] > 1.5e-8 * ref[c])) nrm[c] = ref[c] = dot(a + j + 1, a + j + 1, rows - j - 1);
      }
  }
  return steps;
}

}  // namespace hqp::householder
