// The arithmetic of fix rolling/work against exact results.
#include <gtest/gtest.h>

#include "fix_rolling_work.h"

namespace RW = LAMMPS_NS::RollingWork;

TEST(RollingWork, PowerTakenFromBothSpheres)
{
  // The model puts -M on sphere i and +M on sphere j: the spheres lose
  // M.w_i - M.w_j. M = (0, 2, 0) N m against w_i = (0, 3, 1), w_j = (0, -1, 5):
  // 2 x 3 + 2 x 1 = 8 W; the components along the torque alone count.
  const double m[3] = {0.0, 2.0, 0.0}, wi[3] = {0.0, 3.0, 1.0}, wj[3] = {0.0, -1.0, 5.0};
  EXPECT_DOUBLE_EQ(RW::power(m, wi, wj), 8.0);
  // spheres turning together (no relative rotation) do no work on the spring
  EXPECT_DOUBLE_EQ(RW::power(m, wi, wi), 0.0);
  // a wall does not turn: w_j = 0
  const double zero[3] = {0.0, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(RW::power(m, wi, zero), 6.0);
  // a torque that drives the rotation gives energy back: negative
  const double back[3] = {0.0, -2.0, 0.0};
  EXPECT_DOUBLE_EQ(RW::power(back, wi, zero), -6.0);
}
