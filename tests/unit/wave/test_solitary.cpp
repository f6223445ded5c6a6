// Solitary-wave closed forms and Goring's paddle against their definitions (method.md section 8).
#include <cpm/wave/solitary.hpp>
#include <gtest/gtest.h>
#include <cmath>

using cpm::wave::GoringPaddle;
using cpm::wave::SolitaryWave;

namespace {
const SolitaryWave T2(0.0638, 0.22, 9.81); // flume.md T2
}

TEST(Solitary, ClosedForms)
{
  EXPECT_NEAR(T2.k(), std::sqrt(3 * 0.0638 / (4 * std::pow(0.22, 3))), 1e-14);
  EXPECT_NEAR(T2.c(), std::sqrt(9.81 * (0.22 + 0.0638)), 1e-14);
  EXPECT_NEAR(T2.eta(3.0, 3.0), 0.0638, 1e-15);
  // V = 2H/k = 4 sqrt(H h^3 / 3): the two forms agree, and equal the integral of eta
  EXPECT_NEAR(T2.bulge_volume(), 2 * 0.0638 / T2.k(), 1e-14);
  double integral = 0;
  for (double x = -20; x < 20; x += 1e-4) integral += T2.eta(x + 0.5e-4, 0.0) * 1e-4;
  EXPECT_NEAR(integral, T2.bulge_volume(), 1e-8);
  EXPECT_NEAR(T2.bulge_kinetic_energy(1000), 0.5 * 1000 * T2.bulge_volume() * T2.c() * T2.c(), 1e-9);
  EXPECT_NEAR(T2.eta(T2.half_length(0.01), 0.0), 0.01 * 0.0638, 1e-12);
}

TEST(Solitary, DirectKinematicsSatisfyContinuity)
{
  // du/dx + dw/dz = 0 for the depth-uniform u and the linear-in-z w of method.md section 8
  const double xc = 2.0, h = 1e-6;
  for (double x : {1.5, 1.9, 2.0, 2.3, 2.8})
    for (double z : {0.05, 0.15, 0.25}) {
      double u1, w1, u2, w2, u3, w3, u4, w4;
      T2.velocity(x + h, z, xc, &u1, &w1);
      T2.velocity(x - h, z, xc, &u2, &w2);
      T2.velocity(x, z + h, xc, &u3, &w3);
      T2.velocity(x, z - h, xc, &u4, &w4);
      const double div = (u1 - u2) / (2 * h) + (w3 - w4) / (2 * h);
      EXPECT_NEAR(div, 0.0, 1e-6) << "x " << x << " z " << z;
    }
  double u, w;
  T2.velocity(2.0, 0.1, 2.0, &u, &w);
  EXPECT_NEAR(u, T2.c() * 0.0638 / (0.22 + 0.0638), 1e-14);
  EXPECT_NEAR(w, 0.0, 1e-14); // the crest: no vertical motion
}

TEST(Goring, TrajectoryMatchesItsOwnOde)
{
  // d xi/dt = c eta(xi, t) / (h + eta(xi, t)) with the wave centred at mid stroke at t = T/2
  const GoringPaddle P(T2, 0.0);
  const double T = P.duration(), S = P.stroke();
  EXPECT_NEAR(T, 2.0 / (T2.k() * T2.c()) * (3.8 + 0.0638 / 0.22), 1e-12);
  EXPECT_NEAR(S, std::sqrt(16 * 0.0638 * 0.22 / 3), 1e-12);
  EXPECT_DOUBLE_EQ(P.position(-1.0), 0.0);
  EXPECT_NEAR(P.position(T), S, 1e-12);
  EXPECT_NEAR(P.position(T + 5), S, 1e-12);
  EXPECT_NEAR(P.position(0.5 * T), 0.5 * S, 1e-3 * S); // odd symmetry about mid stroke
  const double scale = S / (P.position(T) - P.position(0)); // 1 by construction
  for (double t = 0.05 * T; t < T; t += 0.05 * T) {
    const double xi = P.position(t);
    // the crest is at x = S/2 + c (t - T/2) in the paddle's frame
    const double eta = T2.eta(xi, 0.5 * S + T2.c() * (t - 0.5 * T));
    const double ode = T2.c() * eta / (0.22 + eta);
    // the ends are spread by 0.05%, so the velocity is the ODE's within that
    EXPECT_NEAR(P.velocity(t), ode * scale, 1e-3 * T2.c() * 0.0638 / 0.22) << "t " << t;
    // velocity is the derivative of position
    const double fd = (P.position(t + 1e-6) - P.position(t - 1e-6)) / 2e-6;
    EXPECT_NEAR(P.velocity(t), fd, 1e-6);
    const double fa = (P.velocity(t + 1e-5) - P.velocity(t - 1e-5)) / 2e-5;
    EXPECT_NEAR(P.acceleration(t), fa, 1e-4 * std::max(1.0, std::fabs(fa)));
  }
  EXPECT_EQ(P.velocity(0.0), 0.0);
  EXPECT_EQ(P.velocity(T), 0.0);
  // monotone stroke: the paddle never moves back
  double last = -1;
  for (double t = 0; t <= T; t += T / 1000) {
    EXPECT_GE(P.position(t), last);
    last = P.position(t);
  }
}

TEST(Goring, CrestTimeAtG1)
{
  // flume.md: the crest passes g1 (x = 5.9) about 4.6-4.7 s after the paddle starts (T2)
  const GoringPaddle P(T2, 0.0);
  EXPECT_GT(P.crest_time(5.9), 4.55);
  EXPECT_LT(P.crest_time(5.9), 4.70);
}
