#!/usr/bin/python3
"""Checks of fix slip/work (the slip dissipation at the contacts) against
exact results.

    slip_checks.py CHECK --exe build/liggghts-pfc [--mpiexec mpirun] [--workdir DIR]

One CTest test per check, slip.CHECK (seconds each):

  slide     a sphere launched sliding on a frictional floor wall
  pair      two spheres whose contact slides until they roll like gears,
            on 1 and 2 ranks (the pair split across them)
  pile      288 frictional spheres falling into a box: the budget closes
            with D, and does not without it
  edits     reads between runs, after delete_atoms, over a restart file
            (2 ranks)
  tally     pair gran/lean's per-sphere tally against the contact pass, on
            the pile, on 1 and 2 ranks
  refusals  bad keyword, wrong model, gammat != 0, mesh and moving walls

Each tolerance is stated where it is used, with the reason for its size.
"""

import argparse
import math
import os
import shutil
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DECKS = os.path.join(HERE, "decks")
# the damping checks' runner and their one way of saying ok or failing
sys.path.insert(0, os.path.join(HERE, os.pardir, "damping"))
import damping_checks  # noqa: E402
from damping_checks import CheckFailed, expect  # noqa: E402

G = 9.81
RHO = 2650.0


def sphere(r):
    """Mass and moment of inertia of a solid sphere of radius r."""
    m = 4.0 / 3.0 * math.pi * r**3 * RHO
    return m, 0.4 * m * r * r


def runner_for(args):
    ns = argparse.Namespace(exe=args.exe, stock=None, scalar_exe=None, mpiexec=args.mpiexec,
                            workdir=args.workdir)
    runner = damping_checks.Runner(ns)
    runner.decks = DECKS
    return runner


def run(runner, deck, variables=(), **kw):
    # damping_checks.Runner passes its own decks folder: ours are given by path
    return runner.run(os.path.join(DECKS, deck), variables, **kw)


def slip_integral(t, u):
    """The slip distance, the trapezoid rule on the rows (u is linear in t
    while a contact slides at a constant force: exact there)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(t))])


# ---------------------------------------------------------------------------
# a sphere sliding on a floor


def check_slide(runner):
    """v0 along x, no spin, at the static overlap delta = m g / kn (so the
    normal force is m g to round-off). While it slides the friction is
    mu m g against the slip velocity u = v_x - w_y cr of the contact point,
    cr = r - delta/2 the library's lever arm (surface_model_default.h), so
    D grows as mu m g times the slip distance; once it rolls (after
    t_s = 2 v0 / (7 mu g)) D stays."""
    r, v0, mu, kn, kt, dt = 0.05, 2.0, 0.3, 1e6, 5e5, 1e-5
    m, inertia = sphere(r)
    delta = m * G / kn
    cr = r - 0.5 * delta
    ts = 2 * v0 / (7 * mu * G)
    fmax = mu * m * G
    for pair, roll in (("gran", "off"), ("gran/lean", "off"), ("gran", "epsd2"), ("gran", "epsd")):
        tag = "slide_%s_%s" % (pair.replace("/", "_"), roll)
        # epsd's rolling dashpot makes the spin-up slightly curved, which
        # the trapezoid rule on every 10th step misses by 2e-8 of D: rows
        # every step for it
        every = 1 if roll == "epsd" else 10
        folder, _ = run(runner, "slide.lmp", [("pair", pair), ("roll", roll), ("every", every)], tag=tag)
        d = damping_checks.load_table(os.path.join(folder, "slide.txt"))
        t = np.concatenate([[0.0], d[:, 0]])
        vx = np.concatenate([[v0], d[:, 1]])
        wy = np.concatenate([[0.0], d[:, 2]])
        D = np.concatenate([[0.0], d[:, 3]])
        expect(np.all(d[:, 4] == 0.0) and np.array_equal(d[:, 3], d[:, 5]),
               "%s: all of D is the wall's (f_ID[1] = 0, f_ID[2] = f_ID)" % tag)
        slip = slip_integral(t, np.abs(vx - wy * cr))
        # From the second row on, D - mu m g slip must not change: each
        # step adds mu m g u dt exactly (the force is at the Coulomb
        # limit, antiparallel to the slip). Measured: constant to 5e-13 J
        # (round-off of 20,000 steps); 1e-9 of D leaves room for it and
        # catches a lever arm off by delta/2 (1e-4 of D) or a lost torque.
        sl = (t > 10 * every * dt) & (t < 0.9 * ts)
        gap = D[sl] - fmax * slip[sl]
        spread = gap.max() - gap.min()
        expect(spread < 1e-9 * D[sl][-1],
               "%s: while it slides D = mu m g x slip distance + const (spread %.3g J of D = %.4g J)"
               % (tag, spread, D[sl][-1]))
        # The constant: the force reaches mu m g within the first step
        # (the spring loads over mu m g / kt = 8e-6 m, 4 us at 2 m/s), so
        # W lags mu m g slip by at most mu m g (v0 dt + mu m g / kt)
        # (one step of slip and the spring's loading; measured 5.8e-5 J).
        bound = fmax * (v0 * dt + fmax / kt)
        expect(abs(gap[0]) < bound, "%s: the constant %.3g J is within the first step's %.3g J"
               % (tag, gap[0], bound))
        if roll != "off":
            continue  # rolling resistance takes energy of its own after t_s
        # Rolling without slip (v_x = w_y cr) conserves the angular momentum
        # about the contact point's height: m v0 cr = m v cr + I w, and
        # D = 1/2 m v0^2 k / (1 + k), k = I / (m cr^2): m v0^2 / 7 with
        # cr = r, 2e-4 more with the library's cr = r - delta/2. Less the
        # energy that stays in the stuck spring's oscillation, which is the
        # spring's at the Coulomb limit, (mu m g)^2 / (2 kt) (1.7e-5 J).
        k = inertia / (m * cr * cr)
        exact = 0.5 * m * v0**2 * k / (1 + k) - fmax**2 / (2 * kt)
        after = t > 1.2 * ts
        expect(np.abs(D[after] - exact).max() < 1e-6 * exact,
               "%s: once it rolls D = 1/2 m v0^2 k/(1+k) - (mu m g)^2/(2 kt) = %.9g J (to 1e-6; "
               "found %.9g to %.9g)" % (tag, exact, D[after].min(), D[after].max()))
        # the textbook value, m v0^2 / 7, to the lever arm's delta/r (2.7e-4)
        expect(abs(D[-1] / (m * v0**2 / 7) - 1) < 2 * delta / r,
               "%s: D = m v0^2 / 7 = %.6g J to 2 delta/r = %.1g (found %.6g)"
               % (tag, m * v0**2 / 7, 2 * delta / r, D[-1]))


# ---------------------------------------------------------------------------
# two spheres


def check_pair(runner):
    """Sphere A (radius 0.05) spins at w0 about z, B (0.03) is at rest, both
    held in place at overlap delta (fix setforce 0 0 0), normal along x.
    The contact point slides at u = cA wA + cB wB (c the lever arms
    r - delta/2) under the friction mu kn delta; both spins change so that
    u falls at the rate mu Fn k, k = cA^2 / IA + cB^2 / IB, until u = 0 at
    t_s = u0 / (mu Fn k): D = u0^2 / (2 k) in all, less the energy left in
    the stuck spring, (mu Fn)^2 / (2 kt)."""
    ra, rb, delta, kn, kt, mu, w0 = 0.05, 0.03, 1e-4, 1e6, 4e5, 0.4, 100.0
    ia, ib = sphere(ra)[1], sphere(rb)[1]
    ca, cb = ra - 0.5 * delta, rb - 0.5 * delta
    fn = kn * delta
    k = ca**2 / ia + cb**2 / ib
    u0 = ca * w0
    ts = u0 / (mu * fn * k)
    es = (mu * fn)**2 / (2 * kt)
    exact = u0**2 / (2 * k) - es
    finals = {}
    for pair, roll, ranks in (("gran", "off", 1), ("gran", "off", 2), ("gran/lean", "off", 1),
                              ("gran/lean", "off", 2), ("gran", "epsd2", 2), ("gran", "epsd", 1)):
        tag = "pair_%s_%s_%d" % (pair.replace("/", "_"), roll, ranks)
        folder, _ = run(runner, "pair.lmp", [("pair", pair), ("roll", roll)], nprocs=ranks, tag=tag)
        d = damping_checks.load_table(os.path.join(folder, "pair.txt"))
        t = np.concatenate([[0.0], d[:, 0]])
        wa = np.concatenate([[w0], d[:, 1]])
        wb = np.concatenate([[0.0], d[:, 2]])
        D = np.concatenate([[0.0], d[:, 3]])
        expect(np.all(d[:, 5] == 0.0) and np.array_equal(d[:, 3], d[:, 4]),
               "%s: all of D is between spheres (f_ID[2] = 0)" % tag)
        slip = slip_integral(t, np.abs(ca * wa + cb * wb))
        # After the spring has loaded (mu Fn / kt = 1e-4 m, 10 steps at
        # u0 = 5 m/s), D - mu Fn slip stays: measured to 1e-15 J; 1e-9 of D
        # is round-off room. Its value is -2 es (the spring took es, and
        # during the loading the force was below the limit: another es),
        # to 1 % (the loading takes a few steps; measured 0.15 %).
        sl = (t > 5e-4) & (t < 0.9 * ts)
        gap = D[sl] - mu * fn * slip[sl]
        expect(gap.max() - gap.min() < 1e-9 * D[sl][-1],
               "%s: while it slides D = mu Fn x slip distance + const (spread %.3g J of %.4g J)"
               % (tag, gap.max() - gap.min(), D[sl][-1]))
        expect(abs(gap[0] + 2 * es) < 0.01 * 2 * es,
               "%s: the constant %.4g J is -(mu Fn)^2 / kt = %.4g J to 1 %%" % (tag, gap[0], -2 * es))
        if roll != "off":
            continue  # rolling resistance acts once they roll
        after = t > 1.2 * ts
        # the spring's oscillation after sticking keeps es to the step's
        # resolution of the moment of sticking: measured 4e-6 of D
        expect(np.abs(D[after] - exact).max() < 1e-4 * exact,
               "%s: once they roll D = u0^2/(2k) - (mu Fn)^2/(2 kt) = %.7g J to 1e-4 (found %.7g)"
               % (tag, exact, D[-1]))
        finals[(pair, ranks)] = D
    for pair in ("gran", "gran/lean"):
        a, b = finals[(pair, 1)], finals[(pair, 2)]
        # two ranks: each books its own sphere's share, with the history as
        # it sees it; the same sums in another order (measured 1e-16)
        expect(np.abs(a - b).max() < 1e-12 * np.abs(a).max(),
               "%s: 1 and 2 ranks agree to 1e-12 (%.3g)" % (pair, np.abs(a - b).max() / np.abs(a).max()))
    expect(np.abs(finals[("gran", 1)] - finals[("gran/lean", 1)]).max() < 1e-12 * exact,
           "pair_style gran and gran/lean give the same D")


# ---------------------------------------------------------------------------
# a pile: the budget


def pile_budget(runner, dt, tag):
    nsteps = int(round(1.0 / dt))
    folder, proc = run(runner, "pile.lmp", [("dt", dt), ("nsteps", nsteps), ("every", nsteps // 200)],
                       tag=tag)
    lines = [l for l in proc.stdout.splitlines() if l.startswith("START ")]
    if not lines:
        raise CheckFailed("%s: no START line in the output" % tag)
    start = [float(v) for v in lines[0].split()[1:]]
    d = damping_checks.load_table(os.path.join(folder, "pile.txt"))
    e0 = start[0]
    # E: kinetic + potential + normal and tangential springs (spheres and
    # walls), compute energy/budget's scalar; D: the fix's
    return e0, d[:, 1], d[:, 9], d


def check_pile(runner):
    """288 spheres, random velocities and spins, fall into a box of five
    walls, gamman = gammat = 0: sliding is the only loss. E + D stays
    E(0); what is left is velocity Verlet's error, second order in dt."""
    e0, e, dis, d = pile_budget(runner, 1e-4, "pile_dt1")
    expect(np.array_equal(d[:, 9], d[:, 10] + d[:, 11]) or
           np.abs(d[:, 9] - d[:, 10] - d[:, 11]).max() < 1e-12 * abs(d[-1, 9]),
           "f_ID = f_ID[1] + f_ID[2]")
    expect(d[-1, 10] > 0.1 * d[-1, 9] and d[-1, 11] > 0.05 * d[-1, 9],
           "both kinds dissipate (spheres %.4g J, walls %.4g J)" % (d[-1, 10], d[-1, 11]))
    res = np.abs(e + dis - e0).max()
    # Measured: 0.041 J of D = 433 J at dt = 1e-4 (1e-4 of D). 1e-3 of D is
    # ten times that; leaving D out gives |R| = D.
    expect(res < 1e-3 * dis[-1], "E + D = E(0) to %.3g J, below 1e-3 of D = %.4g J" % (res, dis[-1]))
    expect(np.abs(e - e0).max() > 100 * 1e-3 * dis[-1],
           "without D the same check fails: |E - E(0)| reaches %.4g J" % np.abs(e - e0).max())
    # the residual is the integrator's: half the step, about a quarter
    # of it (measured in the report of the fix)
    e0b, eb, disb, _ = pile_budget(runner, 5e-5, "pile_dt2")
    resb = np.abs(eb + disb - e0b).max()
    expect(resb < res / 2.5, "at dt/2 the residual falls from %.3g to %.3g J (second order)" % (res, resb))


def check_tally(runner):
    """fix slip/work takes the power of the tangential loads from pair
    gran/lean's per-sphere tally for group all, and from its own pass over
    the contacts otherwise (another group, or pair gran). The same spheres
    under the name "every" force the contact pass: the same D, on 1 and 2
    ranks, and the budget closes with either."""
    runs = {}
    for pair, group, ranks in (("gran/lean", "all", 1), ("gran/lean", "every", 1), ("gran", "all", 1),
                               ("gran/lean", "all", 2), ("gran/lean", "every", 2)):
        tag = "tally_%s_%s_%d" % (pair.replace("/", "_"), group, ranks)
        folder, proc = run(runner, "pile.lmp", [("pair", pair), ("slipgroup", group), ("nsteps", 4000),
                                                 ("every", 20)], nprocs=ranks, tag=tag)
        d = damping_checks.load_table(os.path.join(folder, "pile.txt"))
        start = [float(v) for v in [l for l in proc.stdout.splitlines() if l.startswith("START ")][0].split()[1:]]
        runs[(pair, group, ranks)] = (d, start[0])
    scale = abs(runs[("gran/lean", "every", 1)][0][-1, 9])
    expect(scale > 10.0, "the pile dissipates by sliding (D = %.4g J)" % scale)
    for key, (d, e0k) in runs.items():
        # against the contact pass on as many ranks (two ranks sum the
        # forces of a pair across them in another order: a pile is chaotic,
        # and its paths on 1 and 2 ranks part)
        ref = runs[("gran/lean", "every", key[2])][0]
        # the same spheres' tangential loads summed per sphere instead of
        # per contact: round-off alone (the springs' energy is the same sum
        # in the same order). The forces are the same bit for bit (pair
        # gran and gran/lean), so any other difference is the tally's.
        err = np.abs(d[:, 9:12] - ref[:, 9:12]).max()
        expect(err < 1e-10 * scale, "%s: D as the contact pass's to 1e-10 of D (%.3g J of %.4g J)"
               % ("/".join(map(str, key)), err, scale))
        res = np.abs(d[:, 1] + d[:, 9] - e0k).max()
        expect(res < 1e-3 * scale, "%s: E + D = E(0) to %.3g J, below 1e-3 of D" % ("/".join(map(str, key)), res))
    for ranks in (1, 2):
        a, b = runs[("gran/lean", "all", ranks)][0], runs[("gran/lean", "every", ranks)][0]
        # the tally served: the contact pass of group all would give the
        # same bytes as that of "every"; the per-sphere order differs in the
        # last bits somewhere in 200 rows
        expect(not np.array_equal(a[:, 9:12], b[:, 9:12]), "%d rank(s): group all took the tally, not the "
               "contact pass (D differs in its last bits)" % ranks)
        expect(np.array_equal(a[:, :9], b[:, :9]), "%d rank(s): the tally does not touch the trajectory "
               "(every energy of the budget the same bytes)" % ranks)


def tagged(proc, tag):
    """The three numbers of the line `tag ...` a deck printed (f_ID and its vector)."""
    lines = [l for l in proc.stdout.splitlines() if l.startswith(tag + " ")]
    if not lines:
        raise CheckFailed("no line %s in the output" % tag)
    return np.array([float(v) for v in lines[0].split()[1:]])


def check_edits(runner):
    """Reads between runs on 2 ranks: after the pile's run (A), after
    delete_atoms of half the pile (B), after 10 more steps (C); the restart
    file written at A read back on 2 ranks, before any run (R) and after
    run 0 (S)."""
    folder, proc = run(runner, "pile.lmp", [("edit", 1), ("nsteps", 3000)], nprocs=2, tag="edits")
    a, b, c = tagged(proc, "A"), tagged(proc, "B"), tagged(proc, "C")
    last = damping_checks.load_table(os.path.join(folder, "pile.txt"))[-1, 9:12]
    expect(np.array_equal(a, last), "between runs f_ID and its vector are the last step's (%s)" % a)
    # the springs' energy is the last step's sum, not a walk over lists
    # that delete_atoms left stale (which read garbage or crashed)
    expect(np.array_equal(b, a), "after delete_atoms, before a run: the same values")
    # at the next setup the deleted spheres' springs are gone: dissipated
    expect(np.all(c >= b) and c[0] > b[0], "after delete_atoms and 10 steps D only grew (%.6g to %.6g J)"
           % (b[0], c[0]))
    rfile = os.path.join(folder, "pile.restart")
    _, proc = run(runner, "reread.lmp", [("rfile", rfile)], nprocs=2, tag="edits_reread")
    r, s = tagged(proc, "R"), tagged(proc, "S")
    expect(np.array_equal(r, a), "read_restart on 2 ranks, before any run: the values written (%s)" % r)
    # the setup sums the springs' energy again from the restored history
    expect(np.abs(s - a).max() < 1e-12 * abs(a[0]), "... and after run 0 (%s)" % s)


# ---------------------------------------------------------------------------
# refusals

INIT_DECK = """atom_style sphere
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region box block -1 1 -1 1 -1 1 units box
create_box 1 box
create_atoms 1 single 0 0 0.049 units box
set atom 1 diameter 0.1 density 2650
fix m_kn all property/global kn peratomtypepair 1 1e6
fix m_kt all property/global kt peratomtypepair 1 5e5
fix m_gn all property/global gamman peratomtypepair 1 0
fix m_gt all property/global gammat peratomtypepair 1 {gammat}
fix m_mu all property/global coefficientFriction peratomtypepair 1 0.3
fix m_ym all property/global youngsModulus peratomtype 1e7
fix m_pr all property/global poissonsRatio peratomtype 0.3
fix m_cr all property/global coefficientRestitution peratomtypepair 1 0.5
pair_style gran model {model} tangential {tangential}
pair_coeff * *
timestep 1e-5
fix floor all wall/gran model {model} tangential history primitive type 1 zplane 0.0 {shear}
{mesh}
fix integ all nve/sphere
fix slip all slip/work {args}
run 10
"""

MESH = ("fix plane all mesh/surface file {decks}/../../damping/decks/plane.stl type 1\n"
        "fix mwall all wall/gran model hooke/stiffness tangential history mesh n_meshes 1 meshes plane")

REFUSALS = [
    # name, deck fields, the message's part
    ("a bad keyword", dict(args="wals floor"), "Fix slip/work slip: unknown keyword 'wals'"),
    ("walls with no ID", dict(args="walls"), "Fix slip/work slip: walls needs at least one fix ID"),
    ("the wrong normal model", dict(model="hertz", args="walls floor"),
     "Fix slip/work slip: pair_style gran: the model must be hooke/stiffness tangential history"),
    ("no tangential history", dict(tangential="no_history", args=""),
     "Fix slip/work slip: pair_style gran: the model must be hooke/stiffness tangential history"),
    ("gammat != 0", dict(gammat="0.2", args="walls floor"),
     "Fix slip/work slip: gammat is 0.2 for types 1-1; only 0 is supported"),
    ("a mesh wall", dict(mesh=MESH, args="walls mwall"),
     "Fix slip/work slip: walls: fix 'mwall' is a mesh wall"),
    ("a moving wall", dict(shear="shear x 0.5", args="walls floor"),
     "Fix slip/work slip: walls: fix 'floor' moves (shear)"),
    ("not a wall", dict(args="walls integ"),
     "Fix slip/work slip: walls: 'integ' is not the ID of a fix wall/gran"),
    ("a good deck", dict(args="walls floor"), None),
]


def check_refusals(runner):
    os.makedirs(runner.workdir, exist_ok=True)
    for i, (name, fields, message) in enumerate(REFUSALS):
        f = dict(gammat="0", model="hooke/stiffness", tangential="history", shear="", mesh="", args="")
        f.update(fields)
        f["mesh"] = f["mesh"].format(decks=DECKS)
        deck = os.path.join(runner.workdir, "refuse_%02d.lmp" % i)
        with open(deck, "w") as out:
            out.write(INIT_DECK.format(**f))
        _, proc = runner.run(deck, expect_error=True, tag="refuse_%02d" % i)
        errors = [l for l in proc.stdout.splitlines() if l.startswith("ERROR")]
        if message is None:
            expect(proc.returncode == 0 and not errors, "%s: runs" % name)
        else:
            expect(proc.returncode != 0 and len(errors) == 1 and message in errors[0],
                   "%s: refused, one message naming the fix and argument: %s"
                   % (name, errors[0] if errors else proc.stdout[-400:]))


CHECKS = {"slide": check_slide, "pair": check_pair, "pile": check_pile, "edits": check_edits,
          "refusals": check_refusals, "tally": check_tally}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("check", choices=sorted(CHECKS) + ["all"])
    parser.add_argument("--exe", required=True, help="liggghts-pfc executable")
    parser.add_argument("--mpiexec", default=shutil.which("mpirun") or "mpirun")
    parser.add_argument("--workdir", help="folder for the runs (default: a temporary one)")
    args = parser.parse_args()
    temp = None
    if not args.workdir:
        temp = tempfile.mkdtemp(prefix="slip_checks_")
        args.workdir = temp
    runner = runner_for(args)
    names = sorted(CHECKS) if args.check == "all" else [args.check]
    failed = []
    for name in names:
        print("== " + name)
        try:
            CHECKS[name](runner)
        except CheckFailed as exc:
            print("FAIL " + str(exc))
            failed.append(name)
    if temp and not failed:
        shutil.rmtree(temp, ignore_errors=True)
    elif failed:
        print("run folders kept in " + args.workdir)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
