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

TEST(DampingLocalSigns, EncodeDecodeAllCombinations)
{
  const double values[3] = {-2.5, 0.0, 1e-12};
  int count = 0;
  for (int c = 0; c < 729; c++) {
    double v[3], w[3], s[6];
    int k = c;
    for (int i = 0; i < 3; i++, k /= 3) v[i] = values[k % 3];
    for (int i = 0; i < 3; i++, k /= 3) w[i] = values[k % 3];
    const double code = DL::encode_signs(v, w);
    EXPECT_GE(code, 0.0);
    EXPECT_LE(code, 728.0);
    DL::decode_signs(code, s);
    for (int i = 0; i < 3; i++) EXPECT_EQ(s[i], DL::sign(v[i]));
    for (int i = 0; i < 3; i++) EXPECT_EQ(s[3 + i], DL::sign(w[i]));
    count++;
  }
  EXPECT_EQ(count, 729);
}
