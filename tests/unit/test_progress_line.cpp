// The text of fix progress's lines.
#include <string>

#include <gtest/gtest.h>

#include "fix_progress.h"

namespace P = LAMMPS_NS::Progress;

TEST(Progress, Durations)
{
  EXPECT_EQ(P::duration(0.2), "0 s");
  EXPECT_EQ(P::duration(42.4), "42 s");
  EXPECT_EQ(P::duration(185.0), "3 min 05 s");
  EXPECT_EQ(P::duration(7620.0), "2 h 07 min");
}

TEST(Progress, LineWithAnEnd)
{
  // 1000 of 4000 steps done at 250 steps/s: 3000 steps, 12 s left
  EXPECT_EQ(P::line("drop", 0.125, 0.5, 250.0, 3000.0),
            "Progress drop: t = 0.125 s of 0.5 s (25 %), 250 steps/s, about 12 s left");
}

TEST(Progress, LineWithoutAnEnd)
{
  EXPECT_EQ(P::line("bed", 1.5, -1.0, 830.4, 0.0), "Progress bed: t = 1.5 s, 830 steps/s");
}
