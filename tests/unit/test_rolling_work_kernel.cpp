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

TEST(RollingWork, EpsdDashpotAsTheLibraryHasIt)
{
  // Contact normal z, spin w = (2, 0, 5): the torsion (5 about z) is removed,
  // w_t = (2, 0, 0). kr = 100, dt = 1e-3, no torque kept: the spring's trial
  // torque is dt kr w_t = (0.2, 0, 0), below the limit 1: the dashpot acts,
  // c = eta 2 sqrt(I_r kr) = 0.5 x 2 x sqrt(0.04 x 100) = 2, d = c w_t = (4, 0, 0).
  const double m_old[3] = {0.0, 0.0, 0.0}, w[3] = {2.0, 0.0, 5.0}, n[3] = {0.0, 0.0, 1.0};
  double d[3];
  EXPECT_TRUE(RW::epsd_dashpot(m_old, w, n, 1e-3, 100.0, 1.0, 0.5, 0.04, d));
  EXPECT_DOUBLE_EQ(d[0], 4.0);
  EXPECT_DOUBLE_EQ(d[1], 0.0);
  EXPECT_DOUBLE_EQ(d[2], 0.0);
  // its power dissipates: c |w_t|^2 = 8 W taken from the spheres
  const double still[3] = {0.0, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(RW::power(d, w, still), 8.0);
  // the spring slips (kept torque 0.9 + 0.2 > 1): no dashpot at all
  const double loaded[3] = {0.9, 0.0, 0.0};
  EXPECT_FALSE(RW::epsd_dashpot(loaded, w, n, 1e-3, 100.0, 1.0, 0.5, 0.04, d));
  EXPECT_EQ(d[0], 0.0);
  // ... nor with eta 0
  EXPECT_TRUE(RW::epsd_dashpot(m_old, w, n, 1e-3, 100.0, 1.0, 0.0, 0.04, d));
  EXPECT_EQ(d[0], 0.0);
}

TEST(RollingWork, EpsdRollingInertia)
{
  // (mi ri^2)(mj rj^2) / (mi ri^2 + mj rj^2) x 1.4: 2 x 3 / 5 x 1.4 = 1.68
  EXPECT_DOUBLE_EQ(RW::epsd_inertia(2.0, 1.0, 12.0, 0.5), 1.4 * 2.0 * 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(RW::epsd_wall_inertia(2.0, 0.5), 0.7);
}
