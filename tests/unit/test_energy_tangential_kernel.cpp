// The arithmetic of compute energy/tangential against exact results.
#include <cmath>

#include <gtest/gtest.h>

#include "compute_energy_tangential.h"

using LAMMPS_NS::EnergyTangential::spring_energy;
using LAMMPS_NS::EnergyTangential::tangential_part;

TEST(EnergyTangential, TangentialPartRemovesTheNormalPart)
{
  // centres along z, force (3, 4, 12): the tangential part is (3, 4, 0)
  const double xi[3] = {1.0, 2.0, 3.0}, xj[3] = {1.0, 2.0, 3.1};
  const double f[3] = {3.0, 4.0, 12.0};
  double ft[3];
  tangential_part(f, xi, xj, ft);
  EXPECT_DOUBLE_EQ(ft[0], 3.0);
  EXPECT_DOUBLE_EQ(ft[1], 4.0);
  EXPECT_NEAR(ft[2], 0.0, 1e-15);
}

TEST(EnergyTangential, TangentialPartIsOrthogonalAndIndependentOfOrder)
{
  const double xi[3] = {0.3, -0.2, 0.05}, xj[3] = {0.38, -0.15, 0.11};
  const double f[3] = {-7.5, 2.25, 19.0};
  double a[3], b[3];
  tangential_part(f, xi, xj, a);
  tangential_part(f, xj, xi, b);  // the line of centres the other way round
  const double n[3] = {xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
  EXPECT_NEAR(a[0] * n[0] + a[1] * n[1] + a[2] * n[2], 0.0, 1e-14);
  for (int k = 0; k < 3; k++) EXPECT_NEAR(a[k], b[k], 1e-14);
  // f = ft + fn with fn along n: |f|^2 = |ft|^2 + (f.n)^2/|n|^2
  const double fn = (f[0] * n[0] + f[1] * n[1] + f[2] * n[2]);
  const double n2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  EXPECT_NEAR(a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + fn * fn / n2,
              f[0] * f[0] + f[1] * f[1] + f[2] * f[2], 1e-11);
}

TEST(EnergyTangential, SpringEnergyOfALinearSpring)
{
  // kt = 2.5e6 N/m stretched by 1 mm carries 2500 N and stores 1.25 J
  EXPECT_DOUBLE_EQ(spring_energy(2500.0, 0.0, 0.0, 2.5e6), 1.25);
  EXPECT_DOUBLE_EQ(spring_energy(0.0, -1500.0, 2000.0, 2.5e6), 1.25);
  EXPECT_EQ(spring_energy(0.0, 0.0, 0.0, 1.0), 0.0);
}
