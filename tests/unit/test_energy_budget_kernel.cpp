// The arithmetic of compute energy/budget against exact results.
#include <cmath>

#include <gtest/gtest.h>

#include "compute_energy_budget.h"

namespace EB = LAMMPS_NS::EnergyBudget;

TEST(EnergyBudget, NormalSpringIsHalfKDeltaSquared)
{
  // kn = 5e6 N/m compressed by 2 mm: F = 1e4 N, E = F delta / 2 = 10 J
  EXPECT_DOUBLE_EQ(EB::normal_energy(5e6, 2e-3), 10.0);
  EXPECT_EQ(EB::normal_energy(5e6, 0.0), 0.0);
}

TEST(EnergyBudget, TangentialSpringFromItsElongation)
{
  // kt = 2.5e6 N/m stretched by 1 mm carries 2500 N and stores 1.25 J,
  // whatever the direction of the elongation
  const double a[3] = {1e-3, 0.0, 0.0}, b[3] = {0.0, -6e-4, 8e-4};
  EXPECT_DOUBLE_EQ(EB::tangential_energy(2.5e6, a), 1.25);
  EXPECT_DOUBLE_EQ(EB::tangential_energy(2.5e6, b), 1.25);
  // and equals |Ft|^2 / (2 kt) for the force Ft = -kt s the pair applies
  const double kt = 3.7e6, ft = 3.7e6 * 1e-3;
  EXPECT_NEAR(EB::tangential_energy(kt, b), ft * ft / (2 * kt), 1e-15);
}

TEST(EnergyBudget, WallSplitsNormalAndTangentialParts)
{
  // wall normal along z, force (3, 4, 12): Fn = 12, |Ft| = 5
  const double f[3] = {3.0, 4.0, 12.0}, n[3] = {0.0, 0.0, -1.0};
  double en, et;
  EB::wall_energy(f, n, 2.0, 5.0, en, et);
  EXPECT_DOUBLE_EQ(en, 144.0 / 4.0);
  EXPECT_DOUBLE_EQ(et, 25.0 / 10.0);
  // an oblique normal: the parts are those of the projection
  const double s = 1.0 / std::sqrt(2.0), m[3] = {s, s, 0.0};
  EB::wall_energy(f, m, 1.0, 1.0, en, et);
  EXPECT_NEAR(en, 0.5 * 24.5, 1e-12);                 // f.m = 7 / sqrt 2
  EXPECT_NEAR(en + et, 0.5 * (9 + 16 + 144), 1e-12);  // equal k: |f|^2 / 2k
}

TEST(EnergyBudget, SphereKineticEnergy)
{
  // 2 kg, r = 0.1 m, v = (3, 0, 4), w = (0, 10, 0): 25 J and
  // I w^2 / 2 = 0.4 * 2 * 0.01 * 100 / 2 = 0.4 J
  const double v[3] = {3.0, 0.0, 4.0}, w[3] = {0.0, 10.0, 0.0};
  double et, er;
  EB::sphere_kinetic(2.0, 0.1, v, w, et, er);
  EXPECT_DOUBLE_EQ(et, 25.0);
  EXPECT_NEAR(er, 0.4, 1e-15);
}

TEST(EnergyBudget, ContactAcrossRanksCountsOnce)
{
  // the same pair seen from both ranks: owned 7 / ghost 3 and owned 3 / ghost 7
  EXPECT_TRUE(EB::counts_here(true, 7, 3));
  EXPECT_FALSE(EB::counts_here(true, 3, 7));
  // both owned: listed once in a half list, always counted
  EXPECT_TRUE(EB::counts_here(false, 3, 7));
  EXPECT_TRUE(EB::counts_here(false, 7, 3));
}

TEST(EnergyBudget, RollingSpringOfEpsd2)
{
  // kr = kt R^2: kt = 2.5e6 N/m, R = 0.025 m -> 1562.5 N m/rad; a torque of
  // 0.0625 N m (= kr x 4e-5 rad) stores M^2 / (2 kr) = 1.25e-6 J
  const double kr = EB::rolling_stiffness(EB::ROLLING_EPSD2, 5e6, 2.5e6, 0.2, 0.025);
  EXPECT_DOUBLE_EQ(kr, 1562.5);
  // epsd: 2.25 kn mu_r^2 R^2 = 2.25 x 5e6 x 0.04 x 6.25e-4 = 281.25
  EXPECT_DOUBLE_EQ(EB::rolling_stiffness(EB::ROLLING_EPSD, 5e6, 2.5e6, 0.2, 0.025), 281.25);
  const double m[3] = {0.0375, -0.05, 0.0};           // |M| = 0.0625
  EXPECT_NEAR(EB::rolling_energy(kr, m), 0.0625 * 0.0625 / 3125.0, 1e-18);
  // which is the work of winding the spring up from 0: integral of kr theta dtheta
  const double theta = 0.0625 / kr;
  EXPECT_NEAR(EB::rolling_energy(kr, m), 0.5 * kr * theta * theta, 1e-18);
}
