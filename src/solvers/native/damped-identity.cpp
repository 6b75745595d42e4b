// The native solver's damped mode (damped.cpp) on a level of rows I x = t
// (a posture over every variable): its step in closed form. Apart from
// damped.cpp so that the kernels there keep their inlining.
#include <cmath>

#include "../householder.hpp"
#include "native-impl.hpp"

namespace hqp {

namespace hh = householder;

HQP_MULTIVERSION void NativeSolver::Impl::dampedStepIdentity(const Level& lv, double lambda, int q) {
  // The level's rows are I x = t, every one an equality. Y's columns being
  // orthonormal, ‖Y e − (t − x)‖² + λ²‖e + Yᵀx‖² = μ²‖e − e₀‖² + const with
  // μ² = 1 + λ², e₀ = Yᵀ(t − x − λ² x) / μ²; the s soft holds above (rows
  // S e ≈ b) add e = e₀ + Sᵀ z, (S Sᵀ + μ² I) z = b − S e₀, by the QR of
  // [Sᵀ; μ I] (q + s x s): O(n q + (q + s) s²) instead of the stacked O((n + q) q²).
  // Y is not formed: vectors reach its coordinates through Z and W's reflections.
  p_.setZero();
  const double mu2 = 1.0 + lambda * lambda, mu = std::sqrt(mu2);
  for (int i = 0; i < n_; ++i) g_[i] = lv.lower[i] - x_[i] - lambda * lambda * x_[i];
  double* c = u_.data();  // g's coordinates (Qᵀ Zᵀ g), then the step's
  toFreedom(g_.data(), c);
  double* e = c + nW_;  // on the freedom
  for (int j = 0; j < q; ++j) e[j] /= mu2;
  const int ns = nSoft_;
  if (ns > 0) {
    const int ldG = static_cast<int>(G_.rows()), ldS = static_cast<int>(Sm_.rows());
    double* K = G_.data();  // (q + s) x s: column j = (S's row j, μ e_j)
    double* z = rhs_.data();
    for (int j = 0; j < ns; ++j) {
      const double* d = softD_.data() + static_cast<long>(j) * n_;
      const double w = softW_[j];
      double* sj = Sm_.data() + static_cast<long>(j) * ldS;  // w Qᵀ Zᵀ d; S's row j from entry nW_ on
      toFreedom(d, sj);
      double* col = K + static_cast<long>(j) * ldG;
      for (int i = 0; i < q; ++i) col[i] = sj[nW_ + i] *= w;
      for (int i = 0; i < ns; ++i) col[q + i] = i == j ? mu : 0.0;
      z[j] = w * (softC_[j] - hh::dot(d, x_.data(), n_)) - hh::dot(col, e, q);
    }
    for (int j = 0; j < ns; ++j) {
      double* col = K + static_cast<long>(j) * ldG;
      const double tau = hh::make(col + j, q + ns - j);
      if (j + 1 < ns) hh::applyLeft(col + ldG + j, ldG, q + ns - j, ns - j - 1, col + j + 1, tau);
    }
    // Kᵀ K = S Sᵀ + μ² I = Rᵀ R: z = R⁻¹ R⁻ᵀ (b − S e₀).
    for (int j = 0; j < ns; ++j) {
      double v = z[j];
      for (int i = 0; i < j; ++i) v -= K[i + static_cast<long>(j) * ldG] * z[i];
      z[j] = v / K[j + static_cast<long>(j) * ldG];
    }
    hh::solveUpper(K, ldG, ns, z, z);
    for (int j = 0; j < ns; ++j) {  // e += Sᵀ z
      const double* sj = Sm_.data() + static_cast<long>(j) * ldS + nW_;
      const double zj = z[j];
      for (int i = 0; i < q; ++i) e[i] += zj * sj[i];
    }
  }
  for (int i = 0; i < nW_; ++i) c[i] = 0.0;  // no motion along W's rows
  fromFreedom(c, p_.data());
}

}  // namespace hqp
