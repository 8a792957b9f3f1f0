// Unit tests of fix damping/local's arithmetic (plugin/fix_damping_local.h):
// the per-component formulas, the kernel of a step, the damping of a setup,
// and the energy they book, on a one-dimensional velocity-Verlet particle
// driven the way LIGGGHTS drives the fix. Milliseconds, no LIGGGHTS run.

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

// 11 components: not a multiple of the 4 lanes, so the remainder loop of
// the kernel is exercised too.
const int N = 11;

struct Components {
  std::vector<double> kick, v, f;
  Components() : kick(N), v(N), f(N)
  {
    for (int j = 0; j < N; j++) {
      kick[j] = 0.01 * (1 + j % 3);
      v[j] = (j % 3 - 1) * (1.0 + j);           // -, 0, + in turn
      f[j] = (j % 2 ? 1.0 : -1.0) * (3.0 + j);  // both signs
    }
  }
};

TEST(DampingLocalKernel, StepDampsEveryComponentAndSumsItsWork)
{
  for (double a : {0.0, 0.25, 0.75, 1.0}) {
    Components c;
    const std::vector<double> f0 = c.f;
    double sums[2] = {1.0, 2.0};
    DL::damp(N, a, &c.kick[0], &c.v[0], &c.f[0], sums);
    double p[4] = {0.0, 0.0, 0.0, 0.0}, q[4] = {0.0, 0.0, 0.0, 0.0};
    for (int j = 0; j < N; j++) {
      const double fd = -a * std::fabs(f0[j]) * DL::sign(c.v[j]);
      EXPECT_EQ(c.f[j], f0[j] + fd) << "component " << j;
      if (a == 0.0 || c.v[j] == 0.0) {
        EXPECT_EQ(c.f[j], f0[j]) << "untouched " << j;
      }
      p[j % 4] += fd * c.v[j];  // lane j mod 4, in order
      q[j % 4] += fd * c.kick[j] * c.f[j];
    }
    EXPECT_EQ(sums[0], 1.0 + ((p[0] + p[1]) + (p[2] + p[3])));
    EXPECT_EQ(sums[1], 2.0 + ((q[0] + q[1]) + (q[2] + q[3])));
    if (a > 0.0) {
      EXPECT_LT(sums[0], 1.0);  // the damping force opposes the velocity
    }
  }
}

TEST(DampingLocalKernel, SumsDoNotDependOnHowTheComponentsAreSplit)
{
  // The fix calls the kernel on runs of atoms of one type, of any length.
  Components a, b;
  double whole[2] = {0.0, 0.0}, parts[2] = {0.0, 0.0};
  DL::damp(N, 0.3, &a.kick[0], &a.v[0], &a.f[0], whole);
  for (int j = 0; j < N; j += 3) {
    const int n = j + 3 <= N ? 3 : N - j;
    DL::damp(n, 0.3, &b.kick[j], &b.v[j], &b.f[j], parts);
  }
  EXPECT_EQ(a.f, b.f);
  EXPECT_NEAR(whole[0], parts[0], 1e-12);
  EXPECT_NEAR(whole[1], parts[1], 1e-12);
}

TEST(DampingLocalKernel, HalfStepSignIsExactFromTheOnStepState)
{
  // v = v' + kick fn rounded as fix nve/sphere rounds it: half_step_sign
  // gives sign(v') for half-step velocities down to 1e-300 of either sign
  // and kicks of every size, except where v' is below half an ulp of kick fn
  // (then v = kick fn, and it gives 0).
  int checked = 0, tiny = 0;
  for (double fn : {-7.3, 1e-9, 3.1e5}) {
    for (double kick : {1e-7, 2.5e-4, 0.13}) {
      for (int e = -300; e <= 2; e += 1) {
        for (double m : {-1.7, -1.0, 1.0, 1.3}) {
          const double vh = m * std::pow(10.0, e), d = kick * fn, v = vh + d;
          const double s = DL::half_step_sign(v, kick, fn);
          if (v == d) {
            EXPECT_LE(std::fabs(vh), 0.5 * std::fabs(d) * 2.3e-16);
            EXPECT_EQ(s, 0.0);
            tiny++;
          } else {
            EXPECT_EQ(s, DL::sign(vh)) << "v' " << vh << " kick " << kick << " fn " << fn;
          }
          checked++;
        }
      }
    }
  }
  EXPECT_EQ(DL::half_step_sign(0.0 + 0.01 * 5.0, 0.01, 5.0), 0.0);  // v' = 0
  EXPECT_GT(checked - tiny, 500);
  EXPECT_GT(tiny, 0);
}

// A particle on a line under gravity and an optional linear spring, moved by
// velocity Verlet and damped in LIGGGHTS' order, with the fix's bookkeeping:
// setup (forces, damped at the first step, the half kick ahead booked), then
// per step: the share of the last half kick booked, half kick, drift, forces,
// damp and book the half kick to come, half kick. A continued run damps its
// setup force with the sign of the last half-step velocity (post_run).
struct Particle {
  double m, a, g, k, dt;
  double x, v, f, done, next, recorded;  // recorded: the last step's sign
  bool kept;
  Particle(double x0, double v0, double alpha, double spring) :
    m(2.0), a(alpha), g(9.81), k(spring), dt(1e-3), x(x0), v(v0), f(0), done(0), next(0),
    recorded(0), kept(false)
  {
  }
  double kick() const { return 0.5 * dt / m; }
  double applied() const { return -m * g - k * x; }
  void setup()
  {
    f = applied();
    const double fd = DL::force(a, f, kept ? recorded : v);
    f += fd;
    done += 0.25 * dt * fd * (2.0 * v + kick() * f);
    next = 0.0;
  }
  void step(bool first)
  {
    if (!first) done += next;
    const double kk = kick();
    v += kk * f;
    x += dt * v;
    f = applied();
    double s[2] = {0.0, 0.0};
    DL::damp(1, a, &kk, &v, &f, s);
    done += 0.25 * dt * (2.0 * s[0] + s[1]);
    next = 0.25 * dt * (2.0 * s[0] + 3.0 * s[1]);
    v += kk * f;
  }
  void run(int n)
  {
    setup();
    for (int s = 0; s < n; s++) step(s == 0);
    recorded = DL::half_step_sign(v, kick(), f);  // as post_run records it
    kept = true;
  }
  double dissipated() const { return -done; }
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
    p.step(s == 0);
    worst = std::fmax(worst, std::fabs(p.dissipated() - (e0 - p.mechanical())));
  }
  EXPECT_LT(worst, 1e-2 * eosc);
  EXPECT_GT(e0 - p.mechanical(), 0.5 * eosc);  // most of it is dissipated
}

TEST(DampingLocalEnergy, RunsInPiecesEqualOneRun)
{
  // N + N steps in two runs, the second damping its setup force with the sign
  // of the last half-step velocity told by the on-step state, equal 2N steps
  // in one run: bit for bit (the setup recomputes the same forces), and in
  // energy to round-off, also where the half-step velocity before the split
  // and the on-step one have opposite signs.
  // Thrown upwards at 20 speeds, split around the apex (step ~100).
  int banded = 0;
  for (int i = 0; i < 20; i++) {
    const double v0 = 1.25 + 0.005 * i;
    for (int split = 90; split < 120; split++) {
      Particle one(0.0, v0, 0.3, 0.0), two(0.0, v0, 0.3, 0.0);
      one.run(2 * split);
      two.run(split);
      banded += DL::sign(two.v) != two.recorded;
      two.run(split);
      EXPECT_EQ(one.x, two.x) << "v0 " << v0 << " split " << split;
      EXPECT_EQ(one.v, two.v) << "v0 " << v0 << " split " << split;
      EXPECT_NEAR(one.dissipated(), two.dissipated(), 1e-13) << "v0 " << v0 << " split " << split;
    }
  }
  EXPECT_GT(banded, 0);  // the record was needed at some split
}

TEST(DampingLocalEnergy, AFreshStartDampsWithTheVelocityNow)
{
  // Control of the test above: with sign(v) afresh, some split damps the
  // first half step of the second run differently (near the apex the
  // on-step velocity has the other sign than the half step before).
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
