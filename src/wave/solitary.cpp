/// \file solitary.cpp
/// \brief Solitary-wave closed forms and the Newton solve of Goring's paddle trajectory.
#include <cpm/wave/solitary.hpp>
#include <algorithm>
#include <cmath>

namespace cpm::wave {

namespace {
inline Real sech2(Real a)
{
  const Real c = std::cosh(std::min(std::fabs(a), Real(350)));
  return 1.0 / (c * c);
}
} // namespace

Real SolitaryWave::k() const { return std::sqrt(3.0 * H / (4.0 * h * h * h)); }
Real SolitaryWave::c() const { return std::sqrt(g * (h + H)); }
Real SolitaryWave::eta(Real x, Real xc) const { return H * sech2(k() * (x - xc)); }

void SolitaryWave::velocity(Real x, Real z, Real xc, Real *u, Real *w) const
{
  const Real kk = k(), cc = c(), theta = kk * (x - xc), e = H * sech2(theta);
  *u = cc * e / (h + e);
  // z measured from the floor is (z_still + h) in method.md's formula
  *w = 2.0 * kk * cc * h * z * e * std::tanh(theta) / ((h + e) * (h + e));
}

Real SolitaryWave::bulge_volume() const { return 4.0 * std::sqrt(H * h * h * h / 3.0); }
Real SolitaryWave::bulge_kinetic_energy(Real rho) const { return 0.5 * rho * bulge_volume() * c() * c(); }
Real SolitaryWave::half_length(Real fraction) const { return std::acosh(1.0 / std::sqrt(fraction)) / k(); }

Real GoringPaddle::stroke() const { return std::sqrt(16.0 * m_w.H * m_w.h / 3.0); }
Real GoringPaddle::duration() const { return 2.0 * (3.8 + m_w.H / m_w.h) / (m_w.k() * m_w.c()); }

Real GoringPaddle::xi_centered(Real t) const
{
  // f(xi) = xi - a tanh(k (c t' - xi)); f' = 1 + (H/h) sech^2 > 0, so Newton from the linear
  // guess converges monotonically
  const Real kk = m_w.k(), cc = m_w.c(), a = m_w.H / (kk * m_w.h);
  const Real tp = t - 0.5 * duration();
  Real xi = 0;
  for (int it = 0; it < 60; ++it) {
    const Real arg = kk * (cc * tp - xi), th = std::tanh(arg);
    const Real f = xi - a * th, df = 1.0 + a * kk * (1.0 - th * th);
    const Real step = f / df;
    xi -= step;
    if (std::fabs(step) < 1e-15 * (1.0 + std::fabs(xi))) break;
  }
  return xi;
}

Real GoringPaddle::position(Real t) const
{
  const Real T = duration(), t_c = std::clamp(t, Real(0), T);
  // shift so that the paddle starts exactly at x_rest and stops exactly after the stroke S
  // (the tanh profile is 0.9995 S at the ends of T; the residual is spread linearly)
  const Real x0 = xi_centered(0), x1 = xi_centered(T);
  const Real s = (x1 - x0) > 0 ? stroke() / (x1 - x0) : 1.0;
  return m_x0 + s * (xi_centered(t_c) - x0);
}

Real GoringPaddle::velocity(Real t) const
{
  const Real T = duration();
  if (t <= 0 || t >= T) return 0.0;
  const Real kk = m_w.k(), cc = m_w.c(), a = m_w.H / (kk * m_w.h);
  const Real xi = xi_centered(t), th = std::tanh(kk * (cc * (t - 0.5 * T) - xi)), s2 = 1.0 - th * th;
  const Real x0 = xi_centered(0), x1 = xi_centered(T), s = stroke() / (x1 - x0);
  // implicit differentiation of xi = a tanh(k (c t' - xi))
  return s * a * kk * cc * s2 / (1.0 + a * kk * s2);
}

Real GoringPaddle::acceleration(Real t) const
{
  const Real h = 1e-5 * duration();
  if (t <= 0 || t >= duration()) return 0.0;
  return (velocity(t + h) - velocity(t - h)) / (2 * h);
}

Real GoringPaddle::crest_time(Real x) const { return 0.5 * duration() + (x - (m_x0 + 0.5 * stroke())) / m_w.c(); }

} // namespace cpm::wave
