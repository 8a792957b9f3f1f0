// The arithmetic of fix slip/work against exact results.
#include <gtest/gtest.h>

#include <cmath>

#include "fix_slip_work.h"

namespace SW = LAMMPS_NS::SlipWork;

namespace {

double dot(const double *a, const double *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// The library's expressions, written out as LIGGGHTS 3.8 has them, for
// the fix's kernel to be checked against.
// tangential_model_history.h: the force F_t = -kt s on sphere i, and the
// torque -cr (n x F_t), n the unit normal towards the sphere.
void library_load(const double *s, double kt, const double *n, double cr, double *f, double *tq)
{
  for (int c = 0; c < 3; c++) f[c] = -kt * s[c];
  tq[0] = -cr * (n[1] * f[2] - n[2] * f[1]);
  tq[1] = -cr * (n[2] * f[0] - n[0] * f[2]);
  tq[2] = -cr * (n[0] * f[1] - n[1] * f[0]);
}

// surface_model_default.h: the relative tangential velocity at the
// contact point, delta = x_i - x_j (on a wall: w_j = 0, v_j = 0, crj = 0).
void library_vtr(const double *vi, const double *vj, const double *wi, const double *wj, const double *delta,
                 double rinv, double cri, double crj, double *out)
{
  const double en[3] = {delta[0] * rinv, delta[1] * rinv, delta[2] * rinv};
  const double vr[3] = {vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]};
  const double vn = dot(vr, en);
  const double vt[3] = {vr[0] - vn * en[0], vr[1] - vn * en[1], vr[2] - vn * en[2]};
  const double wr[3] = {(cri * wi[0] + crj * wj[0]) * rinv, (cri * wi[1] + crj * wj[1]) * rinv,
                        (cri * wi[2] + crj * wj[2]) * rinv};
  out[0] = vt[0] - (delta[2] * wr[1] - delta[1] * wr[2]);
  out[1] = vt[1] - (delta[0] * wr[2] - delta[2] * wr[0]);
  out[2] = vt[2] - (delta[1] * wr[0] - delta[0] * wr[1]);
}

// -(F.u + T.x) for the library's load on one sphere
double taken_by(const double *f, const double *tq, const double *u, const double *x)
{
  return -(dot(f, u) + dot(tq, x));
}

}  // namespace

TEST(SlipWork, ShareIsWhatTheLibrarysLoadTakes)
{
  // normal z (towards sphere i), spring s = (0.002, 0, 0), kt = 1000:
  // F_t = (-2, 0, 0), torque -0.5 (n x F_t) = (0, 1, 0) (the force acts at
  // the contact point below the centre: (0, 0, -0.5) x (-2, 0, 0)). At
  // v = (3, 0, 0), w = (0, 4, 0) the load takes -(-6 + 4) = 2 W.
  const double s[3] = {0.002, 0.0, 0.0}, n[3] = {0.0, 0.0, 1.0};
  const double v[3] = {3.0, 0.0, 0.0}, w[3] = {0.0, 4.0, 0.0};
  double c[3];
  SW::cross(n, s, c);
  EXPECT_DOUBLE_EQ(SW::share(1000.0, s, c, 0.5, v, w), 2.0);
  double f[3], tq[3];
  library_load(s, 1000.0, n, 0.5, f, tq);
  EXPECT_DOUBLE_EQ(tq[1], 1.0);
  EXPECT_DOUBLE_EQ(taken_by(f, tq, v, w), 2.0);
  // sphere j: s and n seen from it reversed, lever arm 0.25; the kernel's
  // form share(-kt, s, c, -crj, ...) with i's s and c
  const double sj[3] = {-s[0], -s[1], -s[2]}, nj[3] = {-n[0], -n[1], -n[2]};
  const double vj[3] = {-1.0, 2.0, 0.5}, wj[3] = {7.0, -3.0, 2.0};
  library_load(sj, 1000.0, nj, 0.25, f, tq);
  EXPECT_DOUBLE_EQ(SW::share(-1000.0, s, c, -0.25, vj, wj), taken_by(f, tq, vj, wj));
}

// The two spheres' shares sum to kt s . vtr, vtr as the library computes
// it: the power of F_t at the contact point's relative velocity.
TEST(SlipWork, SharesSumToTheSpringPowerAtTheContactPoint)
{
  const double xi[3] = {0.1, -0.02, 0.3}, xj[3] = {0.02, 0.05, 0.25};
  const double delta[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
  const double r = std::sqrt(dot(delta, delta));
  const double n[3] = {delta[0] / r, delta[1] / r, delta[2] / r};
  const double ri = 0.07, rj = 0.05, deltan = ri + rj - r;
  ASSERT_GT(deltan, 0.0);
  const double cri = ri - 0.5 * deltan, crj = rj - 0.5 * deltan;
  // a spring normal to n (the library projects it so)
  const double a[3] = {0.3e-3, -0.7e-3, 0.2e-3};
  const double an = dot(a, n);
  const double s[3] = {a[0] - an * n[0], a[1] - an * n[1], a[2] - an * n[2]};
  const double kt = 4e5;
  const double vi[3] = {1.5, -0.3, 0.2}, vj[3] = {-0.4, 0.9, 0.1};
  const double wi[3] = {3.0, -7.0, 11.0}, wj[3] = {-5.0, 2.0, 4.0};
  const double zero[3] = {0.0, 0.0, 0.0};
  double c[3];
  SW::cross(n, s, c);
  const double p = SW::share(kt, s, c, cri, vi, wi) + SW::share(-kt, s, c, -crj, vj, wj);
  double vtr[3];
  library_vtr(vi, vj, wi, wj, delta, 1.0 / r, cri, crj, vtr);
  const double expected = kt * dot(s, vtr);
  EXPECT_NEAR(p, expected, 1e-12 * std::fabs(expected));
  EXPECT_GT(std::fabs(expected), 1.0);  // a case where it matters
  // both shares in one, as the fix takes a pair of spheres of one rank
  const double du[3] = {vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]};
  const double wsum[3] = {cri * wi[0] + crj * wj[0], cri * wi[1] + crj * wj[1], cri * wi[2] + crj * wj[2]};
  EXPECT_NEAR(SW::share(kt, s, c, 1.0, du, wsum), expected, 1e-12 * std::fabs(expected));
  // and each share is what the library's load takes from its sphere
  double f[3], tq[3];
  library_load(s, kt, n, cri, f, tq);
  EXPECT_NEAR(SW::share(kt, s, c, cri, vi, wi), taken_by(f, tq, vi, wi), 1e-12 * std::fabs(expected));
  // the wall: w_j = 0, v_j = 0, and only sphere i's share
  const double rw = 0.068, dw[3] = {0.0, 0.0, rw};
  const double nw[3] = {0.0, 0.0, 1.0};
  const double sw[3] = {0.4e-3, -0.1e-3, 0.0};
  const double crw = ri - 0.5 * (ri - rw);
  SW::cross(nw, sw, c);
  library_vtr(vi, zero, wi, zero, dw, 1.0 / rw, crw, 0.0, vtr);
  EXPECT_NEAR(SW::share(kt, sw, c, crw, vi, wi), kt * dot(sw, vtr), 1e-12 * std::fabs(kt * dot(sw, vtr)));
}

// Booked to t: a constant force F on a sphere under velocity Verlet (half
// kick, drift, force, half kick). The booked work to t is the kinetic
// energy that F took, step by step, to round-off; with the half kick after
// t counted as done it is off by that half kick.
TEST(SlipWork, BookedToTIsTheKineticEnergyTaken)
{
  const double m = 2.0, dt = 1e-3;
  const double f[3] = {-3.0, 0.5, 0.0}, zero[3] = {0.0, 0.0, 0.0};
  const double kv = 0.5 * dt / m;
  double v[3] = {4.0, -1.0, 2.0};
  const double ke0 = 0.5 * m * dot(v, v);
  double work = 0.0, half = 0.0;
  // the setup: the half kick after t0 with the setup's force
  // F is the load of a spring s = -F / kt with no torque (c = 0):
  // p = -F.v, q = -F.(dt/2 F / m)
  const double kt = 10.0, s[3] = {-f[0] / kt, -f[1] / kt, -f[2] / kt};
  const double kick[3] = {kv * f[0], kv * f[1], kv * f[2]};
  double p = SW::share(kt, s, zero, 0.0, v, zero), q = SW::share(kt, s, zero, 0.0, kick, zero);
  EXPECT_DOUBLE_EQ(p, -dot(f, v));
  const double h0 = 0.5 * dt * p + 0.25 * dt * q;
  work += h0 - half;
  half = h0;
  EXPECT_DOUBLE_EQ(work - half, 0.0);
  for (int step = 1; step <= 1000; step++) {
    for (int c = 0; c < 3; c++) v[c] += 2 * kv * f[c];  // the two half kicks around the drift
    p = SW::share(kt, s, zero, 0.0, v, zero);
    SW::book(work, half, p, q, dt);
    const double taken = ke0 - 0.5 * m * dot(v, v);
    ASSERT_NEAR(work - half, taken, 1e-12 * (1.0 + std::fabs(taken))) << "step " << step;
  }
  // what the pending half kick is: 1/2 m (|v + kv F|^2 - |v|^2) taken back
  double vn[3];
  for (int c = 0; c < 3; c++) vn[c] = v[c] + kv * f[c];
  EXPECT_NEAR(half, 0.5 * m * (dot(v, v) - dot(vn, vn)), 1e-12);
  EXPECT_GT(std::fabs(half), 1e-3);  // so that reporting `work` would be wrong
}

TEST(SlipWork, DissipationIsTheWorkLessTheSpringsGain)
{
  // 5 J taken, springs from 1 J to 1.5 J: 4.5 J dissipated; a spring that
  // broke with 1 J in it (E_t back to 0) leaves all 5 J plus that 1 J
  EXPECT_DOUBLE_EQ(SW::dissipation(5.0, 1.5, 1.0), 4.5);
  EXPECT_DOUBLE_EQ(SW::dissipation(5.0, 0.0, 1.0), 6.0);
}

TEST(SlipWork, HalfKickIsNveSpheresOfASolidSphere)
{
  // fix nve/sphere's half step: dv = dt/2 F / m, dw = dt/2 T / I with
  // I = 2/5 m r^2. m = 3 kg, r = 0.1 m: I = 0.012 kg m^2; dt/2 = 0.5 s.
  const double f[3] = {6.0, -3.0, 0.0}, t[3] = {0.0, 0.024, -0.012};
  double k[6];
  SW::half_kick(0.5, 3.0, 0.1, f, t, k);
  EXPECT_DOUBLE_EQ(k[0], 1.0);
  EXPECT_DOUBLE_EQ(k[1], -0.5);
  EXPECT_DOUBLE_EQ(k[2], 0.0);
  EXPECT_DOUBLE_EQ(k[3], 0.0);
  EXPECT_DOUBLE_EQ(k[4], 1.0);
  EXPECT_DOUBLE_EQ(k[5], -0.5);
}
