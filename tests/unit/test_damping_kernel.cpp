// Unit tests of the per-component arithmetic of fix damping/local
// (plugin/fix_damping_local.h): milliseconds, no LIGGGHTS run.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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

TEST(DampingLocalSigns, KeptSignIsTheSignOfTheHalfStepVelocity)
{
  // A kept damping force opposes the half-step velocity of its step.
  const double vhalf[3] = {-2.0, 3.0, 1e-300};
  for (int i = 0; i < 3; i++) {
    const double fd = DL::force(0.3, 5.0, vhalf[i]);
    EXPECT_EQ(DL::kept_sign(fd, -vhalf[i]), DL::sign(vhalf[i]));  // not the current v
  }
  // No kept force (a = 0, F = 0, v = 0, or a new atom): the current velocity decides.
  EXPECT_EQ(DL::kept_sign(0.0, -4.0), -1.0);
  EXPECT_EQ(DL::kept_sign(0.0, 4.0), 1.0);
  EXPECT_EQ(DL::kept_sign(0.0, 0.0), 0.0);
}
