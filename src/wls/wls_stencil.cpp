/// \file wls_stencil.cpp
/// \brief Per-particle 5x5 (or 2x2 fallback) weighted least-squares fits with Eigen fixed-size matrices.
#include <cpm/core/buffers.hpp>
#include <cpm/wls/wls_stencil.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace cpm::wls {

namespace {

/// Inverse of the symmetric positive definite M (lower triangle read) by Cholesky, L^-1 and
/// L^-T L^-1, written out for 5x5: Eigen's general solve path (blocked triangular solves and its
/// L1 condition estimator, several solves more) cost more than the moments themselves.
/// Returns the exact reciprocal 1-norm condition number 1 / (|M|_1 |M^-1|_1), or 0 when M is
/// not positive definite.
Real inverse_spd(const Eigen::Matrix<Real, 5, 5> &M, Eigen::Matrix<Real, 5, 5> *C) noexcept
{
  Real L[5][5] = {}, inv_d[5];
  for (int j = 0; j < 5; ++j) {
    Real d = M(j, j);
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
    if (!(d > 0)) return 0;
    L[j][j] = std::sqrt(d), inv_d[j] = 1.0 / L[j][j];
    for (int i = j + 1; i < 5; ++i) {
      Real v = M(i, j);
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
      L[i][j] = v * inv_d[j];
    }
  }
  // L^-1 by forward substitution on each unit vector, from its 1 down (the entries above are
  // zero); then M^-1 = L^-T L^-1, symmetric, one triangle of products. About half the
  // multiplications of five forward and five backward substitutions.
  Real Li[5][5] = {};
  for (int c = 0; c < 5; ++c) {
    Li[c][c] = inv_d[c];
    for (int i = c + 1; i < 5; ++i) {
      Real v = 0;
      for (int k = c; k < i; ++k) v -= L[i][k] * Li[k][c];
      Li[i][c] = v * inv_d[i];
    }
  }
  for (int j = 0; j < 5; ++j)
    for (int i = j; i < 5; ++i) {
      Real v = 0;
      for (int k = i; k < 5; ++k) v += Li[k][i] * Li[k][j];
      (*C)(i, j) = (*C)(j, i) = v;
    }
  Real norm_m = 0, norm_c = 0;
  for (int c = 0; c < 5; ++c) {
    Real sm = 0, sc = 0;
    for (int r = 0; r < 5; ++r) sm += std::fabs(r >= c ? M(r, c) : M(c, r)), sc += std::fabs((*C)(r, c));
    norm_m = std::max(norm_m, sm), norm_c = std::max(norm_c, sc);
  }
  return 1.0 / (norm_m * norm_c);
}

/// The lower triangle (15 of 25 entries; M is symmetric and inverse_spd reads only that) of
/// M = sum_k w_k^2 P_k P_k^T, P = (h, k, h^2/2, h k, k^2/2), over one particle's entries; returns
/// how many have w > 0 (a zero weight adds nothing). The sums are named scalars: accumulated into
/// Eigen's M in place, they lived on the stack and every entry's update waited on the previous
/// one's store (perf: the two hottest instructions of the fit, 13% of its samples, were such
/// stalls; the stencils 17% faster without them).
int accumulate_moments(const Real *H, const Real *K, const Real *W, std::size_t n, Eigen::Matrix<Real, 5, 5> *M) noexcept
{
  Real m00 = 0, m10 = 0, m11 = 0, m20 = 0, m21 = 0, m22 = 0, m30 = 0, m31 = 0, m32 = 0, m33 = 0, m40 = 0, m41 = 0, m42 = 0, m43 = 0, m44 = 0;
  int count = 0;
  for (std::size_t q = 0; q < n; ++q) {
    const Real w = W[q] > 0 ? W[q] : 0, h = H[q], kk = K[q], w2 = w * w; // a select: a quartic weight can round below 0
    const Real p2 = 0.5 * h * h, p3 = h * kk, p4 = 0.5 * kk * kk;
    const Real a0 = w2 * h, a1 = w2 * kk, a2 = w2 * p2, a3 = w2 * p3, a4 = w2 * p4;
    m00 += a0 * h;
    m10 += a1 * h, m11 += a1 * kk;
    m20 += a2 * h, m21 += a2 * kk, m22 += a2 * p2;
    m30 += a3 * h, m31 += a3 * kk, m32 += a3 * p2, m33 += a3 * p3;
    m40 += a4 * h, m41 += a4 * kk, m42 += a4 * p2, m43 += a4 * p3, m44 += a4 * p4;
    count += W[q] > 0;
  }
  auto &m = *M;
  m(0, 0) = m00, m(1, 0) = m10, m(1, 1) = m11, m(2, 0) = m20, m(2, 1) = m21, m(2, 2) = m22;
  m(3, 0) = m30, m(3, 1) = m31, m(3, 2) = m32, m(3, 3) = m33;
  m(4, 0) = m40, m(4, 1) = m41, m(4, 2) = m42, m(4, 3) = m43, m(4, 4) = m44;
  return count;
}

} // namespace

Real weight(Weight kind, Real r, Real rd) noexcept
{
  if (r >= rd || r <= 0) return 0;
  if (kind == Weight::mps) return rd / r - 1.0;
  const Real q = r / rd;
  return 1.0 - 6.0 * q * q + 8.0 * q * q * q - 3.0 * q * q * q * q;
}

void Stencils::build(const std::vector<Real> &x, const std::vector<Real> &y, const neighbors::NeighborList &nl,
                     const std::vector<std::uint8_t> &active, const std::vector<std::uint8_t> &want, const WlsParams &prm) noexcept
{
  using Vec5 = Eigen::Matrix<Real, 5, 1>;
  using Mat5 = Eigen::Matrix<Real, 5, 5>;
  const std::size_t n = nl.offsets().size() - 1;
  // every entry is written below, row by row (zero where unused): no separate clearing pass, and
  // nothing to keep when the arrays must grow
  reserve_fresh(gx, nl.size()), reserve_fresh(gy, nl.size()), reserve_fresh(lap, nl.size());
  gx.resize(nl.size()), gy.resize(nl.size()), lap.resize(nl.size());
  order.assign(n, order_none);
  const auto clear_row = [&](std::size_t i) {
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) gx[k] = gy[k] = lap[k] = 0.0;
  };
  n_second = n_first = n_none = 0;
  const Real inv = 1.0 / prm.l0, rd = prm.radius;
  // scaled offsets and weights of one particle's entries, computed once and shared by the fits
  // below (an inactive entry gets weight 0 and so drops out everywhere); sized to the longest
  // row, not to every entry, which would cost 24 bytes per neighbour of every particle
  std::size_t longest = 0;
  for (std::size_t i = 0; i < n; ++i) longest = std::max(longest, nl.end(i) - nl.begin(i));
  if (m_h.size() < longest) m_h.resize(longest), m_k.resize(longest), m_w.resize(longest);
  for (std::size_t i = 0; i < n; ++i) {
    if (!want[i]) {
      clear_row(i);
      continue;
    }
    const std::size_t b = nl.begin(i); // the scratch arrays start at the row's first entry
    const bool first_only = want[i] == 2;
    Mat5 M = Mat5::Zero();
    Eigen::Matrix<Real, 2, 2> M1 = Eigen::Matrix<Real, 2, 2>::Zero();
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const std::size_t j = nl[k];
      const Real h = (x[j] - x[i]) * inv, kk = (y[j] - y[i]) * inv;
      m_h[k - b] = h, m_k[k - b] = kk, m_w[k - b] = active[k] ? weight(prm.weight, dist(h, kk) * prm.l0, rd) : 0.0;
    }
    const int count = accumulate_moments(m_h.data(), m_k.data(), m_w.data(), nl.end(i) - b, &M);
    Mat5 C;
    if (count >= prm.min_neighbors && !first_only && inverse_spd(M, &C) >= prm.rcond_min) {
      // C is symmetric: f_x, f_y and the Laplacian take its columns 0, 1 and 2 + 4
      const Vec5 cx = C.col(0), cy = C.col(1), cl = C.col(2) + C.col(4);
      for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
        const Real h = m_h[k - b], kk = m_k[k - b], w = m_w[k - b];
        if (w <= 0) {
          gx[k] = gy[k] = lap[k] = 0.0;
          continue;
        }
        const Vec5 P(h, kk, 0.5 * h * h, h * kk, 0.5 * kk * kk);
        const Real w2 = w * w;
        gx[k] = Coef(w2 * cx.dot(P) * inv), gy[k] = Coef(w2 * cy.dot(P) * inv), lap[k] = Coef(w2 * cl.dot(P) * inv * inv);
      }
      order[i] = order_second, ++n_second;
      continue;
    }
    // First-order fallback: a gradient from the 2x2 fit, no Laplacian.
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      if (!active[k]) continue;
      const Real h = m_h[k - b], kk = m_k[k - b], w = m_w[k - b];
      M1(0, 0) += w * w * h * h, M1(0, 1) += w * w * h * kk, M1(1, 1) += w * w * kk * kk;
    }
    M1(1, 0) = M1(0, 1);
    const Real det = M1.determinant(), tr = M1.trace();
    if (tr > 0 && det > 1e-3 * tr * tr) {
      const Eigen::Matrix<Real, 2, 2> C1 = M1.inverse();
      for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
        lap[k] = 0.0;
        if (!active[k]) {
          gx[k] = gy[k] = 0.0;
          continue;
        }
        const Real h = m_h[k - b], kk = m_k[k - b], w = m_w[k - b];
        gx[k] = Coef(w * w * (C1(0, 0) * h + C1(0, 1) * kk) * inv);
        gy[k] = Coef(w * w * (C1(1, 0) * h + C1(1, 1) * kk) * inv);
      }
      order[i] = order_first;
      if (!first_only) ++n_first;
    } else {
      clear_row(i);
      ++n_none;
    }
  }
}

} // namespace cpm::wls
