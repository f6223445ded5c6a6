/// \file wls_stencil.hpp
/// \brief CPM derivative stencils: weighted least squares of a 2nd-order Taylor series (method.md section 3).
///
/// For particle i and neighbour j, h = x_j - x_i, k = y_j - y_i, P_j = [h, k, h^2/2, hk, k^2/2]
/// (scaled by l0 for conditioning), M = sum_j w_j^2 P_j P_j^T and C = M^-1. Each derivative is a
/// fixed linear combination of (f_j - f_i): the coefficients of f_x, f_y and f_xx + f_yy are
/// stored per neighbour, aligned with the neighbour list, and reused by every operator of the step
/// (viscous term, PPE row, pressure gradient). Rows whose moment matrix is ill-conditioned fall back
/// to a first-order fit (gradient only) or to no stencil; the fallbacks are counted.
/// Pure numerics, not collective. Reference: CPM paper Eqs. 9-12.
#pragma once
#include <cpm/core/buffers.hpp>
#include <cpm/core/types.hpp>
#include <cpm/neighbors/neighbor_list.hpp>
#include <cstdint>
#include <vector>

namespace cpm::wls {

/// The stored coefficients' type. The fit is done in double; the coefficients are kept in single
/// precision: they are the largest per-particle storage (three per neighbour entry, 27 entries a
/// particle), and each term c_k (f_j - f_i) of an operator then carries a relative error of at
/// most 2^-24, far below the fit's own truncation error and the PPE's tolerance
/// (docs/performance.md, session 32). `-DCPM_DOUBLE_STENCILS=ON` at configure time keeps them in
/// double, to check that a result does not depend on it.
#ifdef CPM_DOUBLE_STENCILS
using Coef = double;
#else
using Coef = float;
#endif
inline constexpr const char *coef_precision = sizeof(Coef) == sizeof(double) ? "double" : "single";

enum class Weight { mps, quartic };
/// w(r) for support radius rd: MPS r_d/r - 1, or the quartic spline 1 - 6q^2 + 8q^3 - 3q^4.
Real weight(Weight kind, Real r, Real rd) noexcept;

struct WlsParams {
  Weight weight = Weight::mps;
  Real radius = 0.026;     ///< r_d
  Real l0 = 0.01;
  int min_neighbors = 6;   ///< fewer active neighbours: no 2nd-order stencil
  Real rcond_min = 1e-6;   ///< reciprocal 1-norm condition number of the scaled M below which it is rejected
};

enum Order : std::uint8_t { order_none = 0, order_first = 1, order_second = 2 };

class Stencils {
public:
  std::vector<Coef> gx, gy, lap; ///< per CSR entry
  std::vector<std::uint8_t> order; ///< per owned particle
  std::size_t n_second = 0, n_first = 0, n_none = 0;

  /// \brief Build stencils for every owned particle with want[i] != 0 (want[i] == 2: a first-order
  /// gradient only, by request, not counted as a fallback), using the CSR entries with
  /// active[k] != 0 within params.radius. Entries not used get zero coefficients.
  void build(const std::vector<Real> &x, const std::vector<Real> &y, const neighbors::NeighborList &nl,
             const std::vector<std::uint8_t> &active, const std::vector<std::uint8_t> &want, const WlsParams &params) noexcept;

  /// Gradient of f at owned particle i.
  void gradient(const neighbors::NeighborList &nl, const std::vector<Real> &f, std::size_t i, Real *fx, Real *fy) const noexcept
  {
    Real a = 0, b = 0;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const Real df = f[nl[k]] - f[i];
      a += gx[k] * df, b += gy[k] * df;
    }
    *fx = a, *fy = b;
  }
  /// Gradients of f and g at owned particle i in one pass over the row (the velocity's two
  /// components), each summed as gradient() sums it.
  void gradients(const neighbors::NeighborList &nl, const std::vector<Real> &f, const std::vector<Real> &g, std::size_t i, Real *fx, Real *fy, Real *gx_,
                 Real *gy_) const noexcept
  {
    Real a = 0, b = 0, c = 0, d = 0;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const std::size_t j = nl[k];
      const Real df = f[j] - f[i], dg = g[j] - g[i];
      a += gx[k] * df, b += gy[k] * df, c += gx[k] * dg, d += gy[k] * dg;
    }
    *fx = a, *fy = b, *gx_ = c, *gy_ = d;
  }
  /// Frees the Laplacian's coefficients once the step's last reader (the PPE assembly) is done:
  /// they are a third of the stencils' memory, and the PPE solve that follows needs the room
  /// (docs/performance.md, memory). The next build() makes them again.
  void release_laplacian() { release(lap); }
  Real laplacian(const neighbors::NeighborList &nl, const std::vector<Real> &f, std::size_t i) const noexcept
  {
    Real s = 0;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) s += lap[k] * (f[nl[k]] - f[i]);
    return s;
  }

  /// Laplacian of f at owned particle i over the neighbours where f is defined (not NaN): a
  /// neighbour without a value counts as equal to the centre (the hyperviscosity's second pass).
  Real laplacian_where_defined(const neighbors::NeighborList &nl, const std::vector<Real> &f, std::size_t i) const noexcept
  {
    Real s = 0;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const Real fj = f[nl[k]];
      if (fj == fj) s += lap[k] * (fj - f[i]);
    }
    return s;
  }

  /// laplacian_where_defined of f and g at owned particle i in one pass over the row.
  void laplacians_where_defined(const neighbors::NeighborList &nl, const std::vector<Real> &f, const std::vector<Real> &g, std::size_t i, Real *lf,
                                Real *lg) const noexcept
  {
    Real s = 0, t = 0;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const std::size_t j = nl[k];
      const Real fj = f[j], gj = g[j];
      if (fj == fj) s += lap[k] * (fj - f[i]);
      if (gj == gj) t += lap[k] * (gj - g[i]);
    }
    *lf = s, *lg = t;
  }

private:
  std::vector<Real> m_h, m_k, m_w; ///< scratch of build(): one row (the longest) of offsets and weights
};

} // namespace cpm::wls
