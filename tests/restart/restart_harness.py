#!/usr/bin/python3
"""The restart and MPI harness of the stateful styles of plugin/ (issue 29).

    restart_harness.py CASE --exe build/liggghts-pfc [--mpiexec mpirun] [--workdir DIR]
    ctest --test-dir build -L restart --output-on-failure      (every case, about 2 minutes)

One CTest test per case, restart.CASE. Every case runs decks/pile.lmp (175
spheres of two types, read from pile.data, which this script writes, falling
into a box of five primitive walls) with one style, decks/style_<style>.lmp,
whose values the deck prints at every step (the rows), and N = 1000:

  straight R     2N steps in one run on R = 1 and 2 ranks, `restart N`
                 writing files during the run (at N and 2N)
  chunks R       N steps, write_restart, N steps, in one process
  plain          straight 1 without restart files
  between R>R'   chunks R's file read on R' ranks, N steps: 1>1, 2>2, 1>2
  mid R>R'       straight R's file of step N (written during the run) read
                 on R' ranks, N steps: 1>1, 2>2, 1>2

and compares the rows after step N and the atoms' final state (positions,
velocities, spins, by atom ID), each quantity relative to its largest
magnitude in the reference. The numbers quoted are what the harness prints
on this build:

  - chunks R against straight R (N + restart + N against 2N straight):
    TOL_SAME. Both build the neighbour lists at step N (LIGGGHTS, as LAMMPS,
    builds them at a step where it writes a restart file, so that the atoms
    are in the box); they agree bit for bit in the atoms (the rows' sums over
    ranks to 1e-14). Except with rolling_friction epsd2: at the setup of a
    run LIGGGHTS 3.8 applies the torque kept in the contact history plus one
    more increment dt kr w, which it does not keep, so the first half kick of
    a second run differs (stock liggghts alike); there chunks R is the
    reference and the difference is printed;
  - plain against straight 1: TOL_SAME without friction (the build at N
    sums the forces in another order: 2e-12 of the velocities). With
    friction the sliding contacts amplify that round-off to 0.1 of the
    velocities at 2N: printed, not compared. This is
    the "LIGGGHTS 3.8 does not continue tangential history bit for bit" of
    tests/damping/damping_checks.py check_restart, which runs frictionless
    for that reason: a run continued over a restart agrees with a run that
    builds its lists at the same step;
  - R>R against chunks R: TOL_SAME. The file holds every double bit for
    bit; found bit for bit in the atoms on one and two ranks. 1e-9 leaves
    room for force sums in another order after read_restart, round-off that
    the frictionless pile amplifies by about 1e5 over N steps; a lost state
    gives 1e-3 to 1 (the controls);
  - 1>2 against chunks 1: TOL_RANKS, the second half's sums over two ranks
    (ghost atoms) in another order (1e-13 to 4e-11);
  - straight 1 against straight 2: TOL_MPI (2N steps of that round-off: up
    to 5e-9; damping.mpi checks the same on its own pile);
  - with friction a file written during a run does not continue as chunks
    does, stock LIGGGHTS alike: it holds the contact history of step N - 1
    beside the atoms of step N (check_mid_with_friction). The frictionless
    cases check the styles' state in such files.

Each case has a negative control that shows the comparison sees a lost
state: a style defined anew under another ID takes nothing from the file;
walls under other IDs take no contact history; damping/local with the step
counter moved forgets its sign words. energy/budget keeps no state of its
own (terms computed from the atoms and the contact history): its continued
runs must agree all the same, which is what shows forgotten state elsewhere. Mutants of issue 29
tried by hand: fix rolling/work restoring its sum as 12345 fails
restart.rolling_work; a damping/local restart wrong on rank 1 fails
restart.damping_local (and the other cases with the fix). Issue 26: fix
slip/work forgetting its sums on reading fails restart.slip_work
(between 1>1), restoring them on every rank fails it (between 2>2).
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

# the checks' one way of saying ok or failing, shared with the damping checks
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "damping"))
from damping_checks import CheckFailed, expect  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DECKS = os.path.join(HERE, "decks")

N = 1000
TOL_SAME = 1e-9
TOL_RANKS = 1e-8
TOL_MPI = 1e-6
TOL_STALE = 1e-3

# Per case: the style deck; the contact law (sliding friction mu, rolling
# model roll); other deck switches (vars); stale_rows: compare the first row
# after a file written during a run with friction (check_mid_with_friction);
# still: columns of the rows that do not change, and why; the controls (what
# is lost, deck switches of the continued run, the file it reads, its ranks).
CASES = {
    # frictionless: every difference is this fix's
    "damping_local": dict(style="damping_local", mu=0, roll="off", vars=[], still=[5],
                          why_still="f_ID[4], the moments' work: no torques without friction",
                          controls=[("another ID", [("sid", "fresh")], "between", 1),
                                    ("step counter moved (sign words forgotten), 2 ranks",
                                     [("forget", 1)], "between", 2)]),
    # with friction: tangential springs, sliding, spins
    "damping_local_friction": dict(style="damping_local", mu=0.5, roll="off", stale_rows=True, vars=[],
                                   controls=[("step counter moved (sign words forgotten), 2 ranks",
                                              [("forget", 1)], "between", 2)]),
    "rolling_work": dict(style="rolling_work", mu=0.5, roll="epsd2", stale_rows=True, vars=[],
                         controls=[("another ID", [("sid", "fresh")], "between", 2)]),
    # its sums and E_t(t0) in the file; the springs' energy from the history
    "slip_work": dict(style="slip_work", mu=0.5, roll="off", stale_rows=True, vars=[],
                      controls=[("another ID", [("sid", "fresh")], "between", 2)]),
    # fix wall/gran/lean's walls (their shear springs, in the energy budget's
    # rows), sliding on the slab and on each other
    "wall_gran_lean": dict(style="energy_budget", mu=0.5, roll="off", stale_rows=False,
                           vars=[("wallstyle", "wall/gran/lean")], still=[15, 16],
                           why_still="c_ID[14..15], the rolling springs: no rolling resistance",
                           controls=[("walls under other IDs (no contact history taken)",
                                      [("wp", "v")], "between", 2)]),
    "energy_budget": dict(style="energy_budget", mu=0.5, roll="epsd2", stale_rows=False, vars=[],
                          controls=[("walls under other IDs (no contact history taken)",
                                     [("wp", "v")], "between", 2)]),
}


def write_pile(path):
    """175 spheres on a jittered lattice in a 0.6 m box, types 1 (0.09 m) and
    2 (0.08 m), moving down and spinning; atom IDs in a data file, so that
    they do not depend on the rank count (create_atoms numbers by rank)."""
    rng = np.random.RandomState(20261221)
    grid = np.arange(-0.22, 0.23, 0.11)
    pts = np.array([(x, y, z) for x in grid for y in grid for z in np.arange(0.06, 0.75, 0.11)])
    pts += rng.uniform(-0.008, 0.008, pts.shape)
    n = len(pts)
    types = np.where(rng.uniform(size=n) < 0.3, 2, 1)
    v = rng.uniform(-0.3, 0.3, (n, 3)) - [0.0, 0.0, 0.5]
    w = rng.uniform(-5.0, 5.0, (n, 3))
    with open(path, "w") as out:
        out.write("# restart harness pile\n\n%d atoms\n2 atom types\n\n-0.3 0.3 xlo xhi\n"
                  "-0.3 0.3 ylo yhi\n-0.05 1.2 zlo zhi\n\nAtoms\n\n" % n)
        for i in range(n):
            out.write("%d %d %.17g 2650 %.17g %.17g %.17g\n"
                      % (i + 1, types[i], 0.09 if types[i] == 1 else 0.08, *pts[i]))
        out.write("\nVelocities\n\n")
        for i in range(n):
            out.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % (i + 1, *v[i], *w[i]))


class Runner:
    def __init__(self, args, case):
        self.exe = os.path.abspath(args.exe)
        self.mpiexec = args.mpiexec
        self.workdir = args.workdir
        self.case = case
        os.makedirs(self.workdir, exist_ok=True)
        self.data = os.path.join(self.workdir, "pile.data")
        write_pile(self.data)

    def run(self, tag, nprocs, variables, timeout=300):
        """Run the pile deck in workdir/tag; returns the folder."""
        folder = os.path.join(self.workdir, tag)
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(folder)
        cmd = []
        if nprocs > 1:
            cmd += [self.mpiexec, "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs)]
        cmd += ["stdbuf", "-oL", "-eL", self.exe, "-in", os.path.join(DECKS, "pile.lmp"),
                "-log", "log.lammps", "-var", "decks", DECKS, "-var", "data", self.data,
                "-var", "style", self.case["style"]]
        law = [("mu", self.case["mu"]), ("roll", self.case["roll"])]
        for name, value in law + list(self.case["vars"]) + list(variables):
            cmd += ["-var", name, str(value)]
        try:
            proc = subprocess.run(cmd, cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  universal_newlines=True, errors="replace", timeout=timeout)
        except subprocess.TimeoutExpired:
            raise CheckFailed("%s: no end within %d s" % (tag, timeout))
        with open(os.path.join(folder, "output.txt"), "w") as out:
            out.write(" ".join(cmd) + "\n" + proc.stdout)
        if proc.returncode != 0:
            tail = "\n".join(proc.stdout.splitlines()[-15:])
            raise CheckFailed("%s exited with status %d:\n%s" % (tag, proc.returncode, tail))
        if nprocs > 1 and "on %d procs" % nprocs not in proc.stdout:
            raise CheckFailed("%s: not run on %d ranks" % (tag, nprocs))
        return folder

    def result(self, folder):
        """(rows, atoms): the style's rows, step first; the atoms' state by ID."""
        rows = np.loadtxt(os.path.join(folder, "pile.rows"), comments="#", ndmin=2)
        atoms = np.loadtxt(os.path.join(folder, "pile.atoms"), skiprows=9, ndmin=2)
        return rows, atoms[np.argsort(atoms[:, 0])]


def differences(ref, other, first_step):
    """Largest differences, each relative to the largest magnitude of its
    quantity in ref: the rows after first_step, column by column, and the
    atoms' positions, velocities and spins. Rows on other steps, or other
    atoms, are a difference of inf."""
    (rr, ra), (orow, oa) = ref, other
    rr = rr[rr[:, 0] > first_step]
    orow = orow[orow[:, 0] > first_step]
    out = {}
    if rr.shape != orow.shape or not np.array_equal(rr[:, 0], orow[:, 0]):
        out["rows"] = np.inf
    else:
        scale = np.maximum(np.max(np.abs(rr[:, 1:]), axis=0), 1e-300)
        out["rows"] = float(np.max(np.abs(rr[:, 1:] - orow[:, 1:]) / scale))
    if ra.shape != oa.shape or not np.array_equal(ra[:, :2], oa[:, :2]):
        out["atoms"] = np.inf
    else:
        for name, cols in (("x", slice(2, 5)), ("v", slice(5, 8)), ("omega", slice(8, 11))):
            scale = max(np.max(np.abs(ra[:, cols])), 1e-300)
            out[name] = float(np.max(np.abs(ra[:, cols] - oa[:, cols])) / scale)
    return out


def show(d):
    return ", ".join("%s %.1e" % (k, v) for k, v in d.items())


def agree(d, tol):
    return all(v <= tol for v in d.values())


def check_case(runner, case):
    res = {}
    folders = {}
    for r in (1, 2):
        folders["straight%d" % r] = runner.run("straight_np%d" % r, r, [("nsteps", 2 * N), ("mid", N)])
        folders["chunks%d" % r] = runner.run("chunks_np%d" % r, r, [("nsteps", 2 * N), ("chunks", 2)])
    folders["plain"] = runner.run("plain_np1", 1, [("nsteps", 2 * N)])
    for k, f in folders.items():
        res[k] = runner.result(f)
    files = {}
    for r in (1, 2):
        files["between", r] = os.path.join(folders["chunks%d" % r], "pile.between.restart")
        files["mid", r] = os.path.join(folders["straight%d" % r], "pile.mid.%d.restart" % N)
    for (kind, r), path in files.items():
        if not os.path.exists(path):
            raise CheckFailed("%s: no restart file %s" % (kind, path))

    def cont(kind, wrote, read, extra=(), tag=None):
        tag = tag or "%s_np%d_np%d" % (kind, wrote, read)
        f = runner.run(tag, read, [("start", 0), ("rfile", files[kind, wrote]), ("nsteps", N)] + list(extra))
        return runner.result(f)

    # a value that never changes would agree whatever the file held
    rows = res["chunks1"][0]
    rows = rows[rows[:, 0] > N]
    still = [k for k in range(1, rows.shape[1]) if np.ptp(rows[:, k]) == 0]
    expect(still == list(case.get("still", [])), "the style's %d values change over the second half%s"
           % (rows.shape[1] - 1, " but for column %s (%s)" % (still, case["why_still"]) if still else ""))

    d = differences(res["straight1"], res["plain"], 0)
    if case["mu"] == 0:
        expect(agree(d, TOL_SAME), "restart files written during a run change nothing but round-off: "
               "straight 1 rank = the same run without them within %g (%s)" % (TOL_SAME, show(d)))
    else:
        print("info straight 1 rank without restart files (no neighbour list build at N): %s "
              "(round-off, amplified by the sliding contacts)" % show(d))
    d = differences(res["straight1"], res["straight2"], 0)
    expect(agree(d, TOL_MPI), "straight 2N steps, 1 and 2 ranks agree within %g (%s)" % (TOL_MPI, show(d)))
    for r in (1, 2):
        d = differences(res["straight%d" % r], res["chunks%d" % r], 0)
        ranks = "%d rank%s" % (r, "s" if r > 1 else "")
        if case["roll"] == "off":
            expect(agree(d, TOL_SAME), "%s: N + write_restart + N steps = 2N straight (restart N) within "
                   "%g (%s)" % (ranks, TOL_SAME, show(d)))
        else:
            print("info %s: N + write_restart + N steps against 2N straight: %s (LIGGGHTS' epsd2 "
                  "torque at a run's setup)" % (ranks, show(d)))

    worst = 0.0
    mids = {}
    for kind in ("between", "mid"):
        what = {"between": "written between runs", "mid": "written during the run (restart N)"}[kind]
        for wrote, read in ((1, 1), (2, 2), (1, 2)):
            got = cont(kind, wrote, read)
            if kind == "mid" and case["mu"] > 0:
                mids[wrote, read] = got
                continue
            d = differences(res["chunks%d" % wrote], got, N)
            tol = TOL_SAME if wrote == read else TOL_RANKS
            expect(agree(d, tol), "file %s on %d rank%s, read on %d, N steps: = chunks on %d within %g (%s)"
                   % (what, wrote, "s" if wrote > 1 else "", read, wrote, tol, show(d)))
            worst = max(worst, max(d.values()))
    if mids:
        check_mid_with_friction(case, res, mids)

    for name, extra, kind, ranks in case["controls"]:
        got = cont(kind, 1 if ranks == 1 else 2, ranks, extra, tag="control_" + extra[0][0])
        d = differences(res["chunks%d" % ranks], got, N)
        if extra[0][0] == "forget":  # its steps are others: the atoms only
            d = {k: v for k, v in d.items() if k != "rows"}
        expect(max(d.values()) > 100 * max(TOL_SAME, worst),
               "control: %s: detected (%s)" % (name, show(d)))


def check_mid_with_friction(case, res, mids):
    """With friction a file written during a run cannot continue as chunks
    does: LIGGGHTS 3.8 writes then the contact history of the step before
    (stock liggghts alike: the pair history in a file of step N written
    during a run is bit for bit that of a file written after N - 1 steps)
    beside the positions and velocities of step N (found by dumping the
    pair history after reading each kind of file). So these files are
    compared with one another (another rank count reads the same file as one
    rank does; a file of two ranks continues as one of one rank), and where
    the style's values are sums (f_ID of damping/local, rolling/work) their
    first row after N with chunks, within TOL_STALE: one step of stale
    springs (measured 1e-5) against a lost sum (1)."""
    ref = mids[1, 1]
    d = differences(res["chunks1"], ref, N)
    print("info file written during the run on 1 rank, read on 1, N steps, against chunks on 1: %s "
          "(LIGGGHTS' contact history of step N - 1 in the file)" % show(d))
    if case["stale_rows"]:
        first = lambda r: r[0][r[0][:, 0] == N + 1, 1:]
        scale = np.maximum(np.max(np.abs(res["chunks1"][0][:, 1:]), axis=0), 1e-300)
        err = float(np.max(np.abs(first(ref) - first(res["chunks1"])) / scale)) if len(first(ref)) else np.inf
        expect(err < TOL_STALE, "file written during the run: the style's sums at step %d = chunks' within "
               "%g (%.1e)" % (N + 1, TOL_STALE, err))
    d = differences(ref, mids[1, 2], N)
    expect(agree(d, TOL_RANKS), "file written during the run on 1 rank, read on 2, N steps: = read on 1 "
           "within %g (%s)" % (TOL_RANKS, show(d)))
    d = differences(ref, mids[2, 2], N)
    expect(agree(d, TOL_MPI), "file written during the run on 2 ranks, read on 2, N steps: = the file "
           "of 1 rank read on 1 within %g (%s)" % (TOL_MPI, show(d)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("case", choices=sorted(CASES))
    parser.add_argument("--exe", required=True, help="liggghts-pfc executable")
    parser.add_argument("--mpiexec", default=shutil.which("mpirun") or "mpirun")
    parser.add_argument("--workdir", help="folder for the runs (default: a temporary one)")
    args = parser.parse_args()
    temp = None
    if not args.workdir:
        temp = args.workdir = tempfile.mkdtemp(prefix="restart_harness_")
    case = CASES[args.case]
    print("== %s (style deck style_%s.lmp, mu %g, rolling friction %s%s)"
          % (args.case, case["style"], case["mu"], case["roll"], "".join(" %s=%s" % v for v in case["vars"])))
    try:
        check_case(Runner(args, case), case)
    except CheckFailed as exc:
        print("FAIL " + str(exc))
        print("run folders kept in " + args.workdir)
        return 1
    if temp:
        shutil.rmtree(temp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
