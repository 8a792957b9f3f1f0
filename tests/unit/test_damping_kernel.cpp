// Unit tests of fix damping/local's arithmetic (plugin/fix_damping_local.h):
// the per-component formulas, the kernels of a step and of a setup, and the
// energy they book, on a one-dimensional velocity-Verlet particle driven the
// way LIGGGHTS drives the fix. Milliseconds, no LIGGGHTS run.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "fix_damping_local.h"

namespace DL = LAMMPS_NS::DampingLocal;

TEST(DampingLocalSign, ZeroIsZero)
{
  EXPECT_EQ(DL::sign(0.0), 0.0);
  EXPECT_EQ(DL::sign(-0.0), 0.0);
  EXPECT_EQ(DL::sign(1e-300), 1.0);
  EXPECT_EQ(DL::sign(-1e-300), -1.0);
  EXPECT_EQ(DL::sign(std::numeric_limits<double>::denorm_min()), 1.0);
}

TEST(DampingLocalForce, OpposesVelocityWithMagnitudeAlphaF)
{
  // Force along the motion: reduced by a|F|.
  EXPECT_DOUBLE_EQ(DL::force(0.3, -10.0, -2.0), 3.0);
  // Force against the motion: increased by a|F|.
  EXPECT_DOUBLE_EQ(DL::force(0.3, -10.0, 2.0), -3.0);
  EXPECT_DOUBLE_EQ(DL::force(0.3, 10.0, 2.0), -3.0);
  // The sign of F does not matter, only |F| and the sign of v.
  EXPECT_EQ(DL::force(0.3, 10.0, -2.0), DL::force(0.3, -10.0, -2.0));
}

TEST(DampingLocalForce, LimitsOfAlpha)
{
  EXPECT_EQ(DL::force(0.0, 123.0, -4.0), 0.0);
  // a = 1 cancels a force that drives the motion.
  EXPECT_DOUBLE_EQ(-7.0 + DL::force(1.0, -7.0, -1.0), 0.0);
  // At rest nothing is damped, whatever a.
  EXPECT_EQ(DL::force(1.0, 55.0, 0.0), 0.0);
}

// 11 components: not a multiple of any vector width, so the remainder loop of
// the vectorised kernel is exercised too.
const int N = 11;

struct Components {
  std::vector<double> coef, v, f, fd;
  Components() : coef(N), v(N), f(N), fd(N, 99.0)
  {
    for (int j = 0; j < N; j++) {
      coef[j] = (j % 4) * 0.25;                 // 0, 0.25, 0.5, 0.75
      v[j] = (j % 3 - 1) * (1.0 + j);           // -, 0, + in turn
      f[j] = (j % 2 ? 1.0 : -1.0) * (3.0 + j);  // both signs
    }
  }
};

TEST(DampingLocalKernel, StepDampsEveryComponentAndKeepsTheDampingForce)
{
  Components c;
  const std::vector<double> f0 = c.f;
  DL::damp(N, &c.coef[0], &c.v[0], &c.f[0], &c.fd[0]);
  for (int j = 0; j < N; j++) {
    const double expected = -c.coef[j] * std::fabs(f0[j]) * DL::sign(c.v[j]);
    EXPECT_EQ(c.fd[j], expected) << "component " << j;
    EXPECT_EQ(c.f[j], f0[j] + expected) << "component " << j;
    if (c.coef[j] == 0.0 || c.v[j] == 0.0) {
      EXPECT_EQ(c.f[j], f0[j]) << "untouched " << j;
    }
  }
}

TEST(DampingLocalKernel, SetupUsesTheKeptSignWhereKeptAndTheVelocityElsewhere)
{
  Components c;
  const std::vector<double> f0 = c.f;
  // Kept damping forces: opposing a half-step velocity of either sign, and 0
  // where that velocity was exactly 0.
  std::vector<double> kept(N), keep(N);
  for (int j = 0; j < N; j++) {
    kept[j] = j % 3 == 0 ? 0.0 : (j % 3 == 1 ? -2.0 : 2.0);
    keep[j] = j < N / 2 ? 1.0 : 0.0;
  }
  std::vector<double> fd = kept;
  DL::damp_setup(N, &c.coef[0], &keep[0], &c.v[0], &c.f[0], &fd[0]);
  for (int j = 0; j < N; j++) {
    // Kept: the sign of the half-step velocity, -sign(fd), 0 included (a
    // half-step velocity of 0 is not "no state"); else the sign of v now.
    const double s = keep[j] != 0.0 ? -DL::sign(kept[j]) : DL::sign(c.v[j]);
    const double expected = -c.coef[j] * std::fabs(f0[j]) * s;
    EXPECT_EQ(fd[j], expected) << "component " << j;
    EXPECT_EQ(c.f[j], f0[j] + expected) << "component " << j;
  }
  // Component 3: kept sign 0 while v > 0 there; component 6 (not kept) is
  // damped by its v.
  EXPECT_EQ(keep[3], 1.0);
  EXPECT_EQ(kept[3], 0.0);
  EXPECT_NE(c.v[3], 0.0);
  EXPECT_EQ(fd[3], 0.0);
}

TEST(DampingLocalKernel, WorkIsDtTimesDampingForceTimesVelocity)
{
  std::vector<double> fd(N), v(N), w(N, 1.0);
  for (int j = 0; j < N; j++) {
    fd[j] = 0.5 * j - 2.0;
    v[j] = 1.5 - 0.25 * j;
  }
  DL::add_work(N, 1e-3, &fd[0], &v[0], &w[0]);
  for (int j = 0; j < N; j++) EXPECT_EQ(w[j], 1.0 + 1e-3 * fd[j] * v[j]) << "component " << j;
}

// A particle on a line under gravity and an optional linear spring, moved by
// velocity Verlet with the fix's kernels in LIGGGHTS' order: setup (forces,
// then the setup damping and the half step ahead booked), then per step:
// half kick, drift, forces, damp, half kick, book the work.
struct Particle {
  double m, a, g, k, dt;
  double x, v, f, fd, w;
  bool kept;
  Particle(double x0, double v0, double alpha, double spring) :
    m(2.0), a(alpha), g(9.81), k(spring), dt(1e-3), x(x0), v(v0), f(0), fd(0), w(0), kept(false)
  {
  }
  double kick() const { return 0.5 * dt / m; }
  double applied() const { return -m * g - k * x; }
  void setup()
  {
    f = applied();
    const double keep = kept ? 1.0 : 0.0;
    DL::damp_setup(1, &a, &keep, &v, &f, &fd);
    w += DL::pending(dt, kick(), fd, v, f);
  }
  void step()
  {
    v += kick() * f;
    x += dt * v;
    f = applied();
    DL::damp(1, &a, &v, &f, &fd);
    v += kick() * f;
    DL::add_work(1, dt, &fd, &v, &w);
  }
  void end_run()
  {
    w -= DL::pending(dt, kick(), fd, v, f);
    kept = true;
  }
  void run(int n)
  {
    setup();
    for (int s = 0; s < n; s++) step();
    end_run();
  }
  double dissipated() const { return -w; }
  double mechanical() const { return 0.5 * m * v * v + m * g * x + 0.5 * k * x * x; }
};

TEST(DampingLocalEnergy, FreeFallDissipatesAlphaMgDz)
{
  // Falling (a = -g(1-alpha)) and thrown upwards without reaching the apex
  // (a = -g(1+alpha)): constant forces, so the booked energy is exactly
  // alpha m g |dz|, whatever the number of steps.
  for (double v0 : {-1.0, 5.0}) {
    Particle p(0.0, v0, 0.3, 0.0);
    p.run(300);
    const double exact = 0.3 * p.m * p.g * std::fabs(p.x);
    EXPECT_NEAR(p.dissipated(), exact, 1e-12 * exact) << "v0 = " << v0;
    const double acc = v0 < 0 ? -p.g * 0.7 : -p.g * 1.3;
    EXPECT_NEAR(p.v, v0 + acc * 0.3, 1e-12) << "v0 = " << v0;
  }
}

TEST(DampingLocalEnergy, OscillatorDissipatesTheMechanicalEnergyLost)
{
  // A damped linear oscillator about x_eq = -m g / k: the booked energy is the
  // mechanical energy lost, up to velocity Verlet's own energy error, of
  // order (omega dt)^2 of the oscillation energy (omega dt = 0.07 here).
  const double k = 1e4;
  Particle p(-2.0 * 9.81 / k + 0.01, 0.0, 0.3, k);
  const double e0 = p.mechanical();
  const double eosc = 0.5 * k * 0.01 * 0.01;
  p.setup();
  double worst = 0.0;
  for (int s = 0; s < 2000; s++) {
    p.step();
    // An output between steps: the work booked minus the half step ahead.
    const double booked = -(p.w - DL::pending(p.dt, p.kick(), p.fd, p.v, p.f));
    worst = std::fmax(worst, std::fabs(booked - (e0 - p.mechanical())));
  }
  EXPECT_LT(worst, 1e-2 * eosc);
  EXPECT_GT(e0 - p.mechanical(), 0.5 * eosc);  // most of it is dissipated
}

TEST(DampingLocalEnergy, RunsInPiecesEqualOneRunWhereTheStateIsKept)
{
  // N + N steps in two runs, the second with the kept signs, equal 2N steps
  // in one run: the trajectory bit for bit (the setup recomputes the same
  // forces), the energy to round-off. Thrown upwards, so that the sign
  // changes in the middle; split at several points around the apex.
  for (int split = 100; split < 140; split++) {
    Particle one(0.0, 1.3, 0.3, 0.0), two(0.0, 1.3, 0.3, 0.0);
    one.run(2 * split);
    two.run(split);
    two.run(split);
    EXPECT_EQ(one.x, two.x) << "split " << split;
    EXPECT_EQ(one.v, two.v) << "split " << split;
    EXPECT_NEAR(one.dissipated(), two.dissipated(), 1e-14) << "split " << split;
  }
}

TEST(DampingLocalEnergy, AFreshStartDampsWithTheVelocityNow)
{
  // Control of the test above: without the kept state, some split damps the
  // first half step of the second run differently (the sign of the on-step
  // velocity differs from that of the half step near the apex).
  int differ = 0;
  for (int split = 100; split < 140; split++) {
    Particle one(0.0, 1.3, 0.3, 0.0), two(0.0, 1.3, 0.3, 0.0);
    one.run(2 * split);
    two.run(split);
    two.kept = false;
    two.run(split);
    if (one.v != two.v) differ++;
  }
  EXPECT_GT(differ, 0);
}
