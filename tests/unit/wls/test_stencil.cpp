/// \file test_stencil.cpp
/// \brief CPM operators: exact for polynomials of degree <= 2 on regular, jittered and one-sided
/// particle sets; measured convergence order on a smooth field (validation.md section 1).
#include <cpm/wls/wls_stencil.hpp>
#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

using namespace cpm;

namespace {
struct Cloud {
  std::vector<Real> x, y;
  std::size_t centre_begin, centre_end; ///< particles whose stencils are tested
};

/// Lattice on [0, n l0]^2 jittered by +-jitter l0; `one_sided` keeps only y <= y_centre rows (a surface).
Cloud lattice(int n, Real l0, Real jitter, bool one_sided, unsigned seed = 1)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<Real> U(-jitter, jitter);
  Cloud c;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= (one_sided ? n / 2 : n); ++j) c.x.push_back(i * l0 + U(rng) * l0), c.y.push_back(j * l0 + U(rng) * l0);
  c.centre_begin = 0, c.centre_end = c.x.size();
  return c;
}

struct Built {
  neighbors::NeighborList nl;
  wls::Stencils st;
};

Built build(const Cloud &c, Real l0, Real ratio, wls::Weight w = wls::Weight::mps)
{
  Built b;
  b.nl.build(c.x, c.y, c.x.size(), c.x.size(), ratio * l0);
  std::vector<std::uint8_t> active(b.nl.size(), 1), want(c.x.size(), 1);
  b.st.build(c.x, c.y, b.nl, active, want, wls::WlsParams{w, ratio * l0, l0, 6, 1e-9});
  return b;
}

bool interior(const Cloud &c, std::size_t i, Real lo, Real hi) { return c.x[i] > lo && c.x[i] < hi && c.y[i] > lo && c.y[i] < hi; }

/// What storing the coefficients as wls::Coef may cost an operator at particle i: each stored
/// c_k is the double fit's value times (1 + d), |d| <= half an ulp, so the sum of c_k (f_j - f_i)
/// moves by at most that times the sum of |c_k (f_j - f_i)|. Zero when Coef is double.
Real rounding_bound(const std::vector<wls::Coef> &c, const neighbors::NeighborList &nl, const std::vector<Real> &f, std::size_t i)
{
  if (sizeof(wls::Coef) == sizeof(Real)) return 0;
  Real s = 0;
  for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) s += std::fabs(c[k] * (f[nl[k]] - f[i]));
  return 0.5 * std::numeric_limits<wls::Coef>::epsilon() * s;
}
} // namespace

class Polynomial : public ::testing::TestWithParam<std::tuple<double, bool, int>> {};

TEST_P(Polynomial, ExactForQuadratics)
{
  const auto [jitter, one_sided, weight] = GetParam();
  const Real l0 = 0.01;
  Cloud c = lattice(12, l0, jitter, one_sided, 7);
  Built b = build(c, l0, 2.6, weight ? wls::Weight::quartic : wls::Weight::mps);
  // f = a + bx + cy + dx^2 + exy + fy^2 with random coefficients
  const Real a = 0.3, bx = -1.2, cy = 0.7, d = 2.5, e = -1.5, f = 0.9;
  std::vector<Real> field(c.x.size());
  for (std::size_t i = 0; i < c.x.size(); ++i) field[i] = a + bx * c.x[i] + cy * c.y[i] + d * c.x[i] * c.x[i] + e * c.x[i] * c.y[i] + f * c.y[i] * c.y[i];
  int tested = 0;
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    // one-sided: the top row is the surface; its stencils see no particle above
    const bool take = one_sided ? (c.x[i] > 0.03 && c.x[i] < 0.09 && c.y[i] > 0.045) : interior(c, i, 0.03, 0.09);
    if (!take) continue;
    ASSERT_EQ(b.st.order[i], wls::order_second) << "particle " << i;
    Real gx, gy;
    b.st.gradient(b.nl, field, i, &gx, &gy);
    const Real lap = b.st.laplacian(b.nl, field, i);
    // the double fit is exact to 1e-9 (1e-6 relative for the Laplacian) here; the stored
    // coefficients' rounding adds its bound
    EXPECT_NEAR(gx, bx + 2 * d * c.x[i] + e * c.y[i], 1e-9 + rounding_bound(b.st.gx, b.nl, field, i));
    EXPECT_NEAR(gy, cy + e * c.x[i] + 2 * f * c.y[i], 1e-9 + rounding_bound(b.st.gy, b.nl, field, i));
    EXPECT_NEAR(lap, 2 * d + 2 * f, 1e-6 * (2 * d + 2 * f) + rounding_bound(b.st.lap, b.nl, field, i));
    ++tested;
  }
  EXPECT_GT(tested, 5);
}

INSTANTIATE_TEST_SUITE_P(Sets, Polynomial,
                         ::testing::Values(std::make_tuple(0.0, false, 0), std::make_tuple(0.3, false, 0), std::make_tuple(0.3, false, 1), std::make_tuple(0.0, true, 0),
                                           std::make_tuple(0.3, true, 0), std::make_tuple(0.3, true, 1)));

namespace {
/// Max error of grad and Laplacian of sin(2x) cos(3y) on interior particles at spacing l0.
/// RMS errors (max-norm errors are dominated by the single worst random neighbourhood).
std::pair<Real, Real> smooth_error(Real l0, Real jitter, Real ratio = 3.1)
{
  const int n = (int)std::lround(1.0 / l0);
  Cloud c = lattice(n, l0, jitter, false, 3);
  Built b = build(c, l0, ratio);
  std::vector<Real> f(c.x.size());
  for (std::size_t i = 0; i < f.size(); ++i) f[i] = std::sin(2 * c.x[i]) * std::cos(3 * c.y[i]);
  Real eg = 0, el = 0;
  int count = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (!interior(c, i, 0.3, 0.7)) continue;
    ++count;
    Real gx, gy;
    b.st.gradient(b.nl, f, i, &gx, &gy);
    const Real lap = b.st.laplacian(b.nl, f, i);
    const Real ex = 2 * std::cos(2 * c.x[i]) * std::cos(3 * c.y[i]), ey = -3 * std::sin(2 * c.x[i]) * std::sin(3 * c.y[i]);
    eg += (gx - ex) * (gx - ex) + (gy - ey) * (gy - ey);
    el += (lap + 13 * f[i]) * (lap + 13 * f[i]);
  }
  return {std::sqrt(eg / count), std::sqrt(el / count)};
}
} // namespace

TEST(Convergence, SmoothFieldOrders)
{
  for (Real ratio : {2.6, 3.1})
  for (Real jitter : {0.0, 0.3}) {
    auto [g1, l1] = smooth_error(0.04, jitter, ratio);
    auto [g2, l2] = smooth_error(0.02, jitter, ratio);
    auto [g3, l3] = smooth_error(0.01, jitter, ratio);
    // least-squares slope over the three spacings (log2 steps of 1)
    const Real og = (std::log2(g1) - std::log2(g3)) / 2, ol = (std::log2(l1) - std::log2(l3)) / 2;
    std::printf("r_d %.1f l0, jitter %.1f: RMS grad errors %.3e %.3e %.3e (order %.2f), lap errors %.3e %.3e %.3e (order %.2f)\n", ratio, jitter, g1, g2, g3, og, l1, l2,
                l3, ol);
    EXPECT_GT(og, 1.8) << "gradient order";
    EXPECT_GT(ol, 0.9) << "Laplacian order";
    EXPECT_LT(g3, g2);
    EXPECT_LT(l3, l2);
  }
}

TEST(Fallback, FewNeighboursGiveFirstOrderOrNone)
{
  // three collinear particles plus one off the line: too few for 2nd order, enough for a gradient
  std::vector<Real> x{0, 0.01, 0.02, 0.01}, y{0, 0, 0, 0.01};
  neighbors::NeighborList nl;
  nl.build(x, y, 4, 4, 0.026);
  std::vector<std::uint8_t> active(nl.size(), 1), want(4, 1);
  wls::Stencils st;
  st.build(x, y, nl, active, want, wls::WlsParams{wls::Weight::mps, 0.026, 0.01, 6, 1e-6});
  EXPECT_EQ(st.n_second, 0u);
  EXPECT_EQ(st.n_first + st.n_none, 4u);
  // f = 3x - 2y: the first-order gradient is exact
  std::vector<Real> f{0, 0.03, 0.06, 0.01};
  for (std::size_t i = 0; i < 4; ++i) {
    if (st.order[i] != wls::order_first) continue;
    Real gx, gy;
    st.gradient(nl, f, i, &gx, &gy);
    EXPECT_NEAR(gx, 3.0, 1e-9 + rounding_bound(st.gx, nl, f, i));
    EXPECT_NEAR(gy, -2.0, 1e-9 + rounding_bound(st.gy, nl, f, i));
  }
  // an isolated particle has no stencil at all
  std::vector<Real> x1{0, 1}, y1{0, 0};
  nl.build(x1, y1, 2, 2, 0.026);
  std::vector<std::uint8_t> a1(nl.size(), 1), w1(2, 1);
  st.build(x1, y1, nl, a1, w1, wls::WlsParams{});
  EXPECT_EQ(st.n_none, 2u);
}

TEST(Fallback, RcondMinIsTheExactOneNormConditionOfTheScaledMoments)
{
  // one-sided, nearly flat neighbourhood: a thin strip three rows (0.6 l0) deep, so the moment matrix is
  // poorly conditioned in k^2 but still positive definite
  const Real l0 = 0.01, rd = 3.1 * l0;
  std::vector<Real> x, y;
  for (int i = -3; i <= 3; ++i)
    for (int j = 0; j < 3; ++j) x.push_back(i * l0 + 0.13 * l0 * j), y.push_back(-j * 0.3 * l0);
  const std::size_t centre = 9; // (0, 0)
  neighbors::NeighborList nl;
  nl.build(x, y, x.size(), x.size(), rd);
  std::vector<std::uint8_t> active(nl.size(), 1), want(x.size(), 0);
  want[centre] = 1;
  // the reference: M = sum w^2 P P^T in the scaled offsets, and 1 / (|M|_1 |M^-1|_1) from a full inverse
  Eigen::Matrix<Real, 5, 5> M = Eigen::Matrix<Real, 5, 5>::Zero();
  for (std::size_t k = nl.begin(centre); k < nl.end(centre); ++k) {
    const Real h = (x[nl[k]] - x[centre]) / l0, kk = (y[nl[k]] - y[centre]) / l0;
    const Real w = wls::weight(wls::Weight::mps, std::sqrt(h * h + kk * kk) * l0, rd);
    Eigen::Matrix<Real, 5, 1> P(h, kk, 0.5 * h * h, h * kk, 0.5 * kk * kk);
    M += w * w * P * P.transpose();
  }
  const Real rcond = 1.0 / (M.cwiseAbs().colwise().sum().maxCoeff() * M.inverse().cwiseAbs().colwise().sum().maxCoeff());
  ASSERT_GT(rcond, 1e-8);
  ASSERT_LT(rcond, 1e-2);
  wls::Stencils st;
  st.build(x, y, nl, active, want, wls::WlsParams{wls::Weight::mps, rd, l0, 6, rcond * 0.999});
  EXPECT_EQ(st.order[centre], wls::order_second);
  st.build(x, y, nl, active, want, wls::WlsParams{wls::Weight::mps, rd, l0, 6, rcond * 1.001});
  EXPECT_NE(st.order[centre], wls::order_second);
}

TEST(Hyperviscosity, DampsParticleScaleNoiseAndLeavesWavesAlone)
{
  // one step of u -= C l0^4 L(L(u)) (numerics.hyperviscosity) on a lattice: a mode of wavelength
  // 2 l0 must shrink without changing sign, a wave of 40 l0 must be left alone, as must a
  // quadratic field (L of it is constant, so L(L) vanishes)
  const Real l0 = 0.01, C = 3e-3;
  Cloud c = lattice(40, l0, 0.0, false);
  Built b = build(c, l0, 3.1);
  const std::size_t n = c.x.size();
  auto step = [&](const std::function<Real(Real, Real)> &u0, std::vector<Real> *u1, std::vector<Real> *u) {
    u->resize(n), u1->resize(n);
    for (std::size_t i = 0; i < n; ++i) (*u)[i] = u0(c.x[i], c.y[i]);
    std::vector<Real> lu(n, NAN);
    for (std::size_t i = 0; i < n; ++i)
      if (b.st.order[i] == wls::order_second) lu[i] = b.st.laplacian(b.nl, *u, i);
    for (std::size_t i = 0; i < n; ++i)
      (*u1)[i] = (*u)[i] - (std::isnan(lu[i]) ? 0.0 : C * std::pow(l0, 4) * b.st.laplacian_where_defined(b.nl, lu, i));
  };
  std::vector<Real> u, u1;
  Real shortest = 0, longest = 0, quad = 0;
  int count = 0;
  step([&](Real x, Real) { return std::cos(M_PI * x / l0); }, &u1, &u);
  for (std::size_t i = 0; i < n; ++i) {
    if (!interior(c, i, 0.1, 0.3)) continue;
    const Real f = u1[i] / u[i];
    EXPECT_GT(f, 0.0) << "the damping overshoots";
    shortest = std::max(shortest, f);
    ++count;
  }
  // a resolved wave sees the exact bilaplacian: u changes by -C (k l0)^4 u
  const Real k = 2 * M_PI / (40 * l0), expect = C * std::pow(k * l0, 4);
  step([&](Real x, Real y) { return std::sin(k * x) + 0.3 * std::cos(k * y); }, &u1, &u);
  for (std::size_t i = 0; i < n; ++i)
    if (interior(c, i, 0.1, 0.3)) longest = std::max(longest, std::fabs(u1[i] - u[i] + expect * u[i]) / (1.3 * expect));
  step([&](Real x, Real y) { return 1 + 2 * x - y + 3 * x * x - x * y + 0.5 * y * y; }, &u1, &u);
  for (std::size_t i = 0; i < n; ++i)
    if (interior(c, i, 0.1, 0.3)) quad = std::max(quad, std::fabs(u1[i] - u[i]));
  std::printf("one step, C = %g: 2 l0 mode kept %.4f of its amplitude; the 40 l0 wave lost %.2e of it (%.1f%% off C (k l0)^4); "
              "quadratic changed %.2e\n", C, shortest, expect, 100 * longest, quad);
  ASSERT_GT(count, 100);
  EXPECT_LT(shortest, 0.99) << "particle-scale noise must lose at least 1% per step";
  EXPECT_LT(longest, 0.05) << "a resolved wave must be damped as by the exact bilaplacian";
  EXPECT_GT((1 - shortest) / expect, 1000.0) << "the 2 l0 mode must be damped at least 1000 times more than the 40 l0 wave";
  EXPECT_LT(quad, 1e-9);
}

TEST(Operators, PairedFieldsMatchTheSingleFieldOperatorsBitForBit)
{
  // the shifting's velocity gradients and the hyperviscosity's second Laplacian take both
  // velocity components in one pass over a row; each component must come out exactly as the
  // single-field operator sums it, NaN neighbours (no first Laplacian) included
  const Real l0 = 0.01;
  Cloud c = lattice(14, l0, 0.1, false, 3);
  Built b = build(c, l0, 3.1);
  const std::size_t n = c.x.size();
  std::mt19937 rng(11);
  std::uniform_real_distribution<Real> U(-1, 1);
  std::vector<Real> f(n), g(n), h(n);
  for (std::size_t i = 0; i < n; ++i) f[i] = U(rng), g[i] = (i % 7 == 0) ? NAN : U(rng), h[i] = f[i] * f[i] - 0.5 * f[i];
  int compared = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (b.st.order[i] != wls::order_second) continue;
    Real pair[4], one[4];
    b.st.gradients(b.nl, f, h, i, &pair[0], &pair[1], &pair[2], &pair[3]);
    b.st.gradient(b.nl, f, i, &one[0], &one[1]);
    b.st.gradient(b.nl, h, i, &one[2], &one[3]);
    for (int q = 0; q < 4; ++q) EXPECT_EQ(pair[q], one[q]) << "particle " << i << ", component " << q;
    if (std::isnan(g[i])) continue;
    Real lf, lg;
    b.st.laplacians_where_defined(b.nl, f, g, i, &lf, &lg);
    EXPECT_EQ(lf, b.st.laplacian_where_defined(b.nl, f, i));
    EXPECT_EQ(lg, b.st.laplacian_where_defined(b.nl, g, i));
    EXPECT_FALSE(std::isnan(lg)) << "a NaN neighbour must be skipped, not summed";
    ++compared;
  }
  EXPECT_GT(compared, 100);
}
