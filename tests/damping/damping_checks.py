#!/usr/bin/python3
"""Checks of fix damping/local against exact results.

One check per CTest test:

    damping_checks.py CHECK --exe build/liggghts-pfc [--stock /usr/bin/liggghts]
                      [--scalar-exe EXE] [--mpiexec mpirun] [--workdir DIR] [--regenerate]

Each check runs small decks from decks/ with the project's executable and
compares what they print with a closed-form result (free fall, linear
oscillator, sliding spin, state edited between runs, a deleted sphere), with
another run that must agree (fix order, restart, MPI ranks, stock LIGGGHTS,
the build without AVX2 variants), with the errors it must give (bad input,
refusals at a run), or with stored reference data
(reference/, rewritten by --regenerate). Tolerances are stated where they are
used, with the reason for their size.
"""

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DECKS = os.path.join(HERE, "decks")
REFERENCE = os.path.join(HERE, "reference")

G = 9.81
RHO = 2500.0
R = 0.05
MASS = 4.0 / 3.0 * math.pi * R**3 * RHO
INERTIA = 0.4 * MASS * R**2

# Round-off: a few hundred to a few thousand steps of double arithmetic on
# numbers of order 1-10 accumulate errors of order 1e-13.
ROUNDOFF = 1e-11


class CheckFailed(Exception):
    pass


def expect(condition, message):
    if not condition:
        raise CheckFailed(message)
    print("ok   " + message)


class Runner:
    def __init__(self, args):
        self.exe = os.path.abspath(args.exe)
        self.stock = args.stock
        self.scalar_exe = args.scalar_exe
        self.mpiexec = args.mpiexec
        self.workdir = args.workdir
        self.count = 0

    def run(self, deck, variables=(), nprocs=1, exe=None, expect_error=False, tag=None,
            timeout=600):
        """Run a deck in a fresh folder; return (folder, completed process)."""
        self.count += 1
        folder = os.path.join(self.workdir, tag or "run%02d" % self.count)
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(folder)
        cmd = []
        if nprocs > 1:
            cmd += [self.mpiexec, "--allow-run-as-root", "-np", str(nprocs)]
        # Line buffering keeps LIGGGHTS' messages when a rank aborts.
        cmd += ["stdbuf", "-oL", "-eL", exe or self.exe, "-in", deck, "-log", "log.lammps",
                "-var", "decks", DECKS]
        for name, value in variables:
            cmd += ["-var", name, str(value)]
        try:
            proc = subprocess.run(cmd, cwd=folder, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, universal_newlines=True,
                                  errors="replace", timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            out = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else exc.stdout
            tail = "\n".join((out or "").splitlines()[-15:])
            raise CheckFailed("%s did not finish within %d s (a rank waiting in a collective "
                              "the others never enter?):\n%s" % (deck, timeout, tail))
        with open(os.path.join(folder, "output.txt"), "w") as out:
            out.write(" ".join(cmd) + "\n" + proc.stdout)
        if not expect_error and proc.returncode != 0:
            tail = "\n".join(proc.stdout.splitlines()[-15:])
            raise CheckFailed("%s exited with status %d:\n%s" % (deck, proc.returncode, tail))
        return folder, proc


def load_table(path):
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.size == 0:
        raise CheckFailed("%s holds no data" % path)
    return data


def result_line(proc):
    """Values printed by a deck's `print "RESULT ..."` line."""
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            return np.array([float(v) for v in line.split()[1:]])
    raise CheckFailed("no RESULT line in the output")


def load_atoms(folder, name):
    """Per-atom state written by write_dump, sorted by id."""
    path = os.path.join(folder, name)
    with open(path) as dump:
        lines = dump.read().splitlines()
    start = lines.index(next(l for l in lines if l.startswith("ITEM: ATOMS"))) + 1
    atoms = np.array([[float(v) for v in l.split()] for l in lines[start:]])
    return atoms[np.argsort(atoms[:, 0])]


# ---------------------------------------------------------------------------
# free fall


def check_free_fall(runner):
    a = 0.3
    deck = os.path.join(DECKS, "free_fall.lmp")
    folder, _ = runner.run(deck, [("a1", a), ("out", "free_fall.txt")], tag="free_fall")
    d = load_table(os.path.join(folder, "free_fall.txt"))
    t, z, vz, e, e1, e2 = d[:, 0], d[:, 1:5], d[:, 5:9], d[:, 9], d[:, 10], d[:, 11]

    expected = {
        0: (-1.0, -G * (1 - a), "falling, damped: a = -g(1-alpha)"),
        1: (5.0, -G * (1 + a), "thrown upwards, damped: a = -g(1+alpha)"),
        2: (-1.0, -G, "type with alpha = 0 untouched: a = -g"),
        3: (-1.0, -G, "atom outside the group untouched: a = -g"),
    }
    for i, (v0, acc, what) in expected.items():
        err_v = np.max(np.abs(vz[:, i] - (v0 + acc * t)))
        # All four start at z = 0; the first output row is after one step.
        err_z = np.max(np.abs(z[:, i] - (v0 * t + 0.5 * acc * t**2)))
        expect(err_v < ROUNDOFF and err_z < ROUNDOFF,
               "%s (max error: velocity %.1e m/s, position %.1e m)" % (what, err_v, err_z))
    expect(np.all(vz[:, 1] > 0), "the thrown sphere still rises at the end (the check spans no apex)")

    # Damping does work alpha m g |dz| on each damped, moving sphere of type 1.
    lost = a * MASS * G * (np.abs(z[:, 0]) + np.abs(z[:, 1]))
    err = np.max(np.abs(e - lost))
    expect(err < ROUNDOFF * MASS * G * 10, "f_ID = alpha m g |dz| summed (max error %.1e J)" % err)
    expect(np.max(np.abs(e1 - e)) < ROUNDOFF and np.max(np.abs(e2)) == 0.0,
           "per-type energies: all of it on type 1, exactly 0 on type 2")


# ---------------------------------------------------------------------------
# linear oscillator


def extremes(t, x):
    """Times and values of the local extremes of a sampled signal, refined by
    a parabola through the three samples around each one."""
    out = []
    for i in range(1, len(x) - 1):
        if (x[i] - x[i - 1]) * (x[i + 1] - x[i]) < 0:
            y0, y1, y2 = x[i - 1], x[i], x[i + 1]
            denom = y0 - 2 * y1 + y2
            s = 0.5 * (y0 - y2) / denom
            out.append((t[i] + s * (t[1] - t[0]), y1 - 0.25 * (y0 - y2) * s))
    return np.array(out)


def check_oscillator(runner):
    deck = os.path.join(DECKS, "oscillator.lmp")
    ratios = {}
    for a in (0.3, 0.6):
        for k in (1e4, 4e4):
            folder, _ = runner.run(deck, [("a", a), ("k", k), ("out", "osc.txt")],
                                   tag="oscillator_a%g_k%g" % (a, k))
            d = load_table(os.path.join(folder, "osc.txt"))
            t, z, vz, e = d[:, 0], d[:, 1], d[:, 2], d[:, 3]
            zeq = R - MASS * G / k
            ext = extremes(t, z - zeq)
            amp = np.abs(ext[:6, 1])
            expect(len(amp) == 6, "a=%g k=%g: 6 turning points observed" % (a, k))
            r = amp[1:] / amp[:-1]
            exact = math.sqrt((1 - a) / (1 + a))
            # The discrete scheme switches the damping at the half step where v
            # changes sign, half a step away from the true turning point; the
            # energy error this makes is of order alpha (omega dt)^2 per half
            # cycle, about 1e-5 here. 2e-4 leaves a margin of 10.
            err = np.max(np.abs(r - exact))
            expect(err < 2e-4, "a=%g k=%g: amplitude ratio per half cycle %s = "
                   "sqrt((1-a)/(1+a)) = %.6f (max error %.1e)"
                   % (a, k, np.array2string(r, precision=6), exact, err))
            ratios[(a, k)] = r

            # Energy: f_ID is the mechanical energy lost. Velocity Verlet does
            # not conserve energy exactly: its error oscillates with an
            # amplitude of order (omega dt)^2 of the oscillation energy
            # (measured 8e-7 at k = 1e4 and 3e-6 at 4e4, i.e. x4 for omega x2).
            # Released from rest at z0 (the first output row is one step later).
            z0 = zeq + 0.5 * MASS * G / k
            emech = 0.5 * MASS * vz**2 + MASS * G * z + 0.5 * k * (R - z) ** 2
            lost = MASS * G * z0 + 0.5 * k * (R - z0) ** 2 - emech
            eosc = 0.5 * k * (z0 - zeq) ** 2
            err = np.max(np.abs(lost - e)) / eosc
            expect(err < 1e-5, "a=%g k=%g: f_ID = mechanical energy lost (max error %.1e of "
                   "the initial oscillation energy)" % (a, k, err))
    for a in (0.3, 0.6):
        diff = np.max(np.abs(ratios[(a, 1e4)] - ratios[(a, 4e4)]))
        expect(diff < 2e-4, "a=%g: the ratio does not depend on the frequency (stiffness x4: "
               "max difference %.1e)" % (a, diff))


# ---------------------------------------------------------------------------
# rotation


def sliding_phase(runner, a, b, tag):
    deck = os.path.join(DECKS, "rotation.lmp")
    folder, _ = runner.run(deck, [("a", a), ("b", b), ("out", "rot.txt")], tag=tag)
    d = load_table(os.path.join(folder, "rot.txt"))
    t = d[:, 0]
    # Well inside the sliding phase: after the tangential spring has reached
    # the Coulomb limit (a few steps) and before the sphere starts to roll
    # (t > 0.11 s for every case here).
    w = (t >= 0.01) & (t <= 0.08)
    return {"t": t[w], "vy": d[w, 2], "omega": d[w, 3], "e": d[w, 4], "e_force": d[w, 5],
            "e_moment": d[w, 6], "z": d[w, 1]}


def slope(x, y, what):
    p = np.polyfit(x, y, 1)
    resid = np.max(np.abs(np.polyval(p, x) - y))
    expect(resid < 1e-9 * max(1.0, np.max(np.abs(y))), "%s varies linearly in time (residual %.1e)"
           % (what, resid))
    return p[0]


def check_rotation(runner):
    mu, kn = 0.5, 1e5
    free = sliding_phase(runner, 0.0, 0.0, "rotation_undamped")
    damped = sliding_phase(runner, 0.3, 0.1, "rotation_a0.3_b0.1")
    default = sliding_phase(runner, 0.3, -1, "rotation_a0.3_default")

    # Undamped: Coulomb force mu N at the contact, lever arm = LIGGGHTS'
    # contact radius R - delta/2, N = m g at the static overlap delta = m g / kn.
    delta = MASS * G / kn
    dw0 = -mu * MASS * G * (R - 0.5 * delta) / INERTIA
    dv0 = -mu * G
    s_w = slope(free["t"], free["omega"], "undamped spin")
    s_v = slope(free["t"], free["vy"], "undamped sideways velocity")
    expect(abs(s_w / dw0 - 1) < 1e-9, "undamped spin-down = -mu N (R - delta/2) / I = %.6f rad/s^2 "
           "(got %.6f)" % (dw0, s_w))
    expect(abs(s_v / dv0 - 1) < 1e-9, "undamped sideways acceleration = -mu g (got %.6f)" % s_v)

    # Damped: the moment opposes the spin (factor 1 + b); the force drives the
    # motion it is aligned with (factor 1 - a).
    for case, a, b, name in ((damped, 0.3, 0.1, "rotation 0.1"), (default, 0.3, 0.3, "no keyword")):
        sw = slope(case["t"], case["omega"], "damped spin (%s)" % name)
        sv = slope(case["t"], case["vy"], "damped sideways velocity (%s)" % name)
        expect(abs(sw / s_w - (1 + b)) < 1e-9, "%s: spin-down x (1 + b) = %.2f (got %.12f)"
               % (name, 1 + b, sw / s_w))
        expect(abs(sv / s_v - (1 - a)) < 1e-9, "%s: sideways acceleration x (1 - a) = %.2f "
               "(got %.12f)" % (name, 1 - a, sv / s_v))

        # Energy by part: with constant forces the damping takes a fixed share
        # of the kinetic-energy change, b/(1+b) of the rotational loss and
        # a/(1-a) of the translational gain.
        d_rot = 0.5 * INERTIA * (case["omega"][0] ** 2 - case["omega"][-1] ** 2)
        d_tr = 0.5 * MASS * (case["vy"][-1] ** 2 - case["vy"][0] ** 2)
        em = case["e_moment"][-1] - case["e_moment"][0]
        ef = case["e_force"][-1] - case["e_force"][0]
        expect(abs(em / (b / (1 + b) * d_rot) - 1) < 1e-9,
               "%s: energy dissipated by moments = b/(1+b) of the rotational loss (%.9f J)"
               % (name, em))
        expect(abs(ef / (a / (1 - a) * d_tr) - 1) < 1e-9,
               "%s: energy dissipated by forces = a/(1-a) of the translational gain (%.9f J)"
               % (name, ef))


# ---------------------------------------------------------------------------
# fix order


def check_order(runner):
    deck = os.path.join(DECKS, "free_fall.lmp")
    f1, _ = runner.run(deck, [("order", 1), ("out", "ff.txt")], tag="order_free_fall_before")
    f2, _ = runner.run(deck, [("order", 2), ("out", "ff.txt")], tag="order_free_fall_after")
    d1 = load_table(os.path.join(f1, "ff.txt"))
    d2 = load_table(os.path.join(f2, "ff.txt"))
    expect(np.array_equal(d1, d2), "free fall: damping before or after fix gravity, same "
           "trajectory and energy to the last digit")

    deck = os.path.join(DECKS, "pile.lmp")
    p1, r1 = runner.run(deck, [("order", 1), ("nsteps", 1000)], tag="order_pile_before")
    p2, r2 = runner.run(deck, [("order", 2), ("nsteps", 1000)], tag="order_pile_after")
    a1, a2 = load_atoms(p1, "pile.atoms"), load_atoms(p2, "pile.atoms")
    expect(np.array_equal(a1, a2), "pile with five walls: damping before or after the walls "
           "and gravity, same positions, velocities and spins to the last digit")
    expect(np.array_equal(result_line(r1), result_line(r2)), "pile: same f_ID and energies")
    p0, r0 = runner.run(deck, [("order", 0), ("nsteps", 1000)], tag="order_pile_none")
    diff = np.max(np.abs(load_atoms(p0, "pile.atoms")[:, 2:5] - a1[:, 2:5]))
    expect(diff > 1e-3, "control: without damping the pile ends elsewhere (by %.3f m)" % diff)


# ---------------------------------------------------------------------------
# restart


def check_restart(runner):
    # Frictionless: LIGGGHTS 3.8 itself does not continue a run with tangential
    # history bit for bit (measured: kinetic energy differs by 1e-5 100 steps
    # after `run N` + `run N` without any damping), so friction would hide what
    # this check looks for.
    deck = os.path.join(DECKS, "pile.lmp")
    common = [("mu", 0), ("order", 1)]
    full, rfull = runner.run(deck, common + [("nsteps", 2000), ("out", "full")], tag="restart_full")
    part, _ = runner.run(deck, common + [("nsteps", 1000), ("save", 1), ("rfile", "pile.restart")],
                         tag="restart_first")
    rfile = os.path.join(part, "pile.restart")
    second, rsecond = runner.run(deck, common + [("nsteps", 1000), ("start", "read"),
                                                ("rfile", rfile), ("out", "second")],
                                 tag="restart_second")
    a_full = load_atoms(full, "full.atoms")
    a_second = load_atoms(second, "second.atoms")
    # Forces after read_restart are summed in another order (new neighbour
    # lists), so agreement is to round-off amplified over 1000 steps of a
    # collisional pile, not bit for bit.
    diff = np.max(np.abs(a_full[:, 2:] - a_second[:, 2:]))
    expect(diff < 1e-9, "N + restart + N steps = 2N steps: positions, velocities, spins "
           "(max difference %.1e)" % diff)
    e_full, e_second = result_line(rfull), result_line(rsecond)
    expect(abs(e_full[0] - e_second[0]) < 1e-9 * e_full[0],
           "same f_ID across the restart (%.12g J and %.12g J)" % (e_full[0], e_second[0]))

    # Negative control: without the kept state the first half step after the
    # restart damps with the sign of the on-step velocity instead of the
    # half-step one, and the run drifts away. This proves the check can see
    # forgotten state.
    forgot, _ = runner.run(deck, common + [("nsteps", 1000), ("start", "read"), ("rfile", rfile),
                                           ("forget", 1), ("out", "forgot")],
                           tag="restart_forget")
    drift = np.max(np.abs(a_full[:, 2:] - load_atoms(forgot, "forgot.atoms")[:, 2:]))
    expect(drift > 1e3 * max(diff, 1e-12), "control: forgetting the kept state at the restart is "
           "detected (difference %.1e)" % drift)


# ---------------------------------------------------------------------------
# MPI


def check_mpi(runner):
    deck = os.path.join(DECKS, "pile.lmp")
    one, r1 = runner.run(deck, [("nsteps", 1500), ("out", "np1")], tag="mpi_np1")
    two, r2 = runner.run(deck, [("nsteps", 1500), ("out", "np2")], nprocs=2, tag="mpi_np2")
    log = open(os.path.join(two, "log.lammps")).read()
    m = re.search(r"Nlocal:\s+(\S+) ave (\S+) max (\S+) min", log)
    expect(m is not None and float(m.group(3)) > 0, "2 ranks: atoms on both subdomains "
           "(Nlocal min %s, max %s)" % (m.group(3), m.group(2)) if m else "Nlocal line in log")
    v1, v2 = result_line(r1), result_line(r2)
    rel = np.max(np.abs(v1 - v2) / np.abs(v1))
    # Ghost atoms change the order of force sums: round-off, amplified by
    # collisions over 1500 steps.
    expect(rel < 1e-8, "1 and 2 ranks: same f_ID, kinetic and rotational energy (max relative "
           "difference %.1e; f_ID = %.9g J)" % (rel, v1[0]))
    # create_atoms numbers the atoms by rank, so match them by position.
    a1, a2 = load_atoms(one, "np1.atoms"), load_atoms(two, "np2.atoms")
    dist = np.linalg.norm(a1[:, None, 2:5] - a2[None, :, 2:5], axis=2)
    match = np.argmin(dist, axis=1)
    expect(len(set(match)) == len(a1), "1 and 2 ranks: every atom has its counterpart")
    diff = np.max(np.abs(a1[:, 1:] - a2[match, 1:]))
    expect(diff < 1e-8, "1 and 2 ranks: same final types, positions, velocities and spins (max "
           "difference %.1e)" % diff)


# ---------------------------------------------------------------------------
# stock LIGGGHTS


def thermo_lines(folder):
    """Thermo rows of a log: lines that start with a step number."""
    rows = []
    for line in open(os.path.join(folder, "log.lammps")):
        if re.match(r"^\s+\d+\s+\d+\s", line):
            rows.append(line.split())
    return rows


def check_stock(runner):
    if not runner.stock or not os.path.exists(runner.stock):
        raise CheckFailed("stock liggghts executable not found (--stock %s)" % runner.stock)
    deck = os.path.join(DECKS, "pile.lmp")
    ours, r_ours = runner.run(deck, [("order", 0), ("nsteps", 1000)], tag="stock_ours")
    stock, r_stock = runner.run(deck, [("order", 0), ("nsteps", 1000)], exe=runner.stock,
                                tag="stock_liggghts")
    expect(thermo_lines(ours) == thermo_lines(stock) and len(thermo_lines(ours)) > 5,
           "deck without our styles: same thermo output as %s" % runner.stock)
    expect(np.array_equal(load_atoms(ours, "pile.atoms"), load_atoms(stock, "pile.atoms")),
           "deck without our styles: same final state, bit for bit")
    expect(np.array_equal(result_line(r_ours), result_line(r_stock)), "same RESULT line")


# ---------------------------------------------------------------------------
# bad input

BAD_DECK = """atom_style {style}
units si
boundary f f f
region box block -1 1 -1 1 -1 1 units box
create_box 2 box
fix damp all damping/local {args}
"""

BAD_CASES = [
    # name, atom_style, arguments, message that must appear
    ("no coefficients", "sphere", "",
     "Fix damping/local damp: 2 force coefficients expected (types 1 to 2), got 0"),
    ("too few", "sphere", "0.3", "2 force coefficients expected (types 1 to 2), got 1"),
    ("too many", "sphere", "0.3 0.05 0.1",
     "unexpected argument '0.1' after 2 force coefficients (one per type)"),
    ("misspelt keyword", "sphere", "0.3 0.05 rotaton 0.1 0.1",
     "unexpected argument 'rotaton' after 2 force coefficients"),
    ("not a number", "sphere", "0.3 abc",
     "force coefficient of type 2 is 'abc', not a number in [0, 1]"),
    ("number with junk", "sphere", "0.3x 0.1",
     "force coefficient of type 1 is '0.3x', not a number in [0, 1]"),
    ("above range", "sphere", "0.3 1.5",
     "force coefficient of type 2 is '1.5', not a number in [0, 1]"),
    ("below range", "sphere", "-0.1 0.3",
     "force coefficient of type 1 is '-0.1', not a number in [0, 1]"),
    ("nan", "sphere", "nan 0.3", "force coefficient of type 1 is 'nan', not a number in [0, 1]"),
    ("rotation count", "sphere", "0.3 0.05 rotation 0.1",
     "2 rotation coefficients expected (types 1 to 2), got 1"),
    ("rotation too many", "sphere", "0.3 0.05 rotation 0.1 0.1 0.1",
     "unexpected argument '0.1' after 2 rotation coefficients"),
    ("rotation twice", "sphere", "0.3 0.05 rotation 0.1 rotation 0.1",
     "keyword 'rotation' given twice"),
    ("rotation not a number", "sphere", "0.3 0.05 rotation x 0.1",
     "rotation coefficient of type 1 is 'x', not a number in [0, 1]"),
    ("rotation range", "sphere", "0.3 0.05 rotation 0.1 2",
     "rotation coefficient of type 2 is '2', not a number in [0, 1]"),
    ("types out of range", "sphere", "types 3 0.3", "types is '3', not an integer in [1, 2]"),
    ("types and too many", "sphere", "types 1 0.3 0.05",
     "unexpected argument '0.05' after 1 force coefficients"),
    ("types and too few", "sphere", "types 1",
     "1 force coefficients expected (types 1 to 1), got 0"),
    ("no rotational state", "atomic", "0.3 0.05",
     "Fix damping/local requires atom attributes radius, rmass, omega and torque"),
]


def check_bad_input(runner):
    seen = set()
    for i, (name, style, args, message) in enumerate(BAD_CASES):
        deck = os.path.join(runner.workdir, "bad_%02d.lmp" % i)
        os.makedirs(runner.workdir, exist_ok=True)
        with open(deck, "w") as out:
            out.write(BAD_DECK.format(style=style, args=args))
        nprocs = 2 if i == 0 else 1
        folder, proc = runner.run(deck, nprocs=nprocs, expect_error=True, tag="bad_%02d" % i)
        errors = [l for l in proc.stdout.splitlines() if l.startswith("ERROR")]
        expect(proc.returncode == 1 and len(errors) == 1 and message in errors[0],
               "%s (%s%s): exit status 1, one message: %s"
               % (name, "fix damping/local " + args if args else "no arguments",
                  ", 2 ranks" if nprocs == 2 else "", errors[0] if errors else proc.stdout[-300:]))
        seen.add(errors[0] if errors else "")
    expect(len(seen) == len(BAD_CASES), "each bad input has its own message")


# ---------------------------------------------------------------------------
# stored reference (LAMMPS unittest style)


def check_reference(runner, regenerate=False):
    """A frictional pile with both types, walls and rotation, compared with
    stored numbers. The epsilon allows for another compiler's round-off, far
    below any change of the model."""
    deck = os.path.join(DECKS, "pile.lmp")
    folder, proc = runner.run(deck, [("nsteps", 2000)], tag="reference")
    values = result_line(proc)
    atoms = load_atoms(folder, "pile.atoms")
    current = {
        "deck": "decks/pile.lmp with default variables (2000 steps)",
        "epsilon_relative": 1e-7,
        "f_damp_J": values[0],
        "ke_J": values[1],
        "erotate_J": values[2],
        "mean_z_m": float(np.mean(atoms[:, 4])),
        "max_z_m": float(np.max(atoms[:, 4])),
    }
    path = os.path.join(REFERENCE, "pile.json")
    if regenerate:
        os.makedirs(REFERENCE, exist_ok=True)
        with open(path, "w") as out:
            json.dump(current, out, indent=2)
            out.write("\n")
        print("wrote " + path)
        return
    ref = json.load(open(path))
    eps = ref["epsilon_relative"]
    for key in ("f_damp_J", "ke_J", "erotate_J", "mean_z_m", "max_z_m"):
        rel = abs(current[key] - ref[key]) / abs(ref[key])
        expect(rel < eps, "%s = %.12g, reference %.12g (relative difference %.1e < %g)"
               % (key, current[key], ref[key], rel, eps))


# ---------------------------------------------------------------------------
# extremes


def check_extremes(runner):
    deck = os.path.join(DECKS, "pile.lmp")
    none, r_none = runner.run(deck, [("order", 0), ("nsteps", 1000)], tag="extremes_no_fix")
    a_none = load_atoms(none, "pile.atoms")
    zero, r_zero = runner.run(deck, [("a1", 0), ("a2", 0), ("b1", 0), ("b2", 0), ("nsteps", 1000)],
                              tag="extremes_alpha0")
    expect(np.array_equal(load_atoms(zero, "pile.atoms"), a_none) and result_line(r_zero)[0] == 0.0,
           "alpha = 0 for every type: the same trajectory as without the fix, bit for bit, and "
           "f_ID = 0 exactly")
    empty, r_empty = runner.run(deck, [("dgroup", "empty"), ("nsteps", 1000)], tag="extremes_empty")
    expect(np.array_equal(load_atoms(empty, "pile.atoms"), a_none) and result_line(r_empty)[0] == 0.0,
           "an empty group: the same trajectory as without the fix, and f_ID = 0 exactly")
    one, r_one = runner.run(deck, [("a1", 1), ("a2", 1), ("b1", 1), ("b2", 1), ("nsteps", 1000)],
                            tag="extremes_alpha1")
    a_one, v_one = load_atoms(one, "pile.atoms"), result_line(r_one)
    expect(np.all(np.isfinite(a_one)) and np.all(np.isfinite(v_one)) and v_one[0] > 0,
           "alpha = 1: finite state, f_ID = %.6g J > 0" % v_one[0])
    expect(v_one[1] < result_line(r_none)[1],
           "alpha = 1: less kinetic energy than without damping (%.4g J against %.4g J)"
           % (v_one[1], result_line(r_none)[1]))


# ---------------------------------------------------------------------------
# state edited between runs


def two_runs(runner, edit, v0, n1, tag):
    deck = os.path.join(DECKS, "edits.lmp")
    _, proc = runner.run(deck, [("edit", edit), ("v0", v0), ("n1", n1)], tag=tag)
    first = [l for l in proc.stdout.splitlines() if l.startswith("FIRST ")]
    if not first:
        raise CheckFailed("no FIRST line in the output of %s" % tag)
    return np.array([float(v) for v in first[0].split()[1:]]), result_line(proc)


def check_edits(runner):
    """An edit of an atom's state between two runs: the second run damps that
    atom with the signs of its velocity now, not with the signs kept from the
    first run (a falling sphere thrown upwards must be held back by (1 + a));
    without an edit the kept signs continue the first run exactly."""
    a, dt, mg = 0.3, 1e-3, MASS * G
    for edit, name in ((1, "velocity all set 0 0 5"), (2, "set atom 1 vz 5")):
        (vz1, z1, e1), (vz2, z2, e2) = two_runs(runner, edit, -1.0, 100, "edits_%d" % edit)
        exact = 5.0 - (1 + a) * G * dt
        expect(abs(vz2 - exact) < ROUNDOFF, "falling 100 steps, then %s, 1 step: vz = 5 - (1+a) "
               "g dt = %.9f (got %.9f)" % (name, exact, vz2))
        # Thrown upwards: the damping holds it back over the whole step.
        expect(abs((e2 - e1) - a * mg * (z2 - z1)) < ROUNDOFF * mg,
               "%s: f_ID grows by a m g dz over the step (%.3e J)" % (name, e2 - e1))

    # Thrown upwards, 50 steps: the half-step velocity of the last step is > 0
    # and the on-step one < 0 (apex in the last half step), so kept and fresh
    # signs differ. An edit that leaves v alone still makes a fresh start.
    v0, n1 = 0.634, 50
    (vz1, _, _), (vz_none, _, _) = two_runs(runner, 0, v0, n1, "edits_none")
    expect(vz1 < 0 < vz1 + (1 + a) * G * dt / 2, "control: apex in the last half step of the "
           "first run (on-step vz = %.6f)" % vz1)
    _, proc = runner.run(os.path.join(DECKS, "edits.lmp"),
                         [("v0", v0), ("n1", n1 + 1), ("n2", 0)], tag="edits_one_run")
    one = [float(v) for v in proc.stdout.split("FIRST ")[1].split()[:1]][0]
    expect(vz_none == one, "no edit: %d + 1 steps = %d steps in one run, bit for bit (vz = %.17g)"
           % (n1, n1 + 1, vz_none))
    # Deleting another atom (and renumbering: the sphere's id goes 2 -> 1) is
    # no edit of this one: it keeps the sign of its last half step.
    (_, _, _), (vz_del, _, _) = two_runs(runner, 5, v0, n1, "edits_5")
    expect(vz_del == one, "delete_atoms of a twin sphere at the apex, 1 step: the kept sign, "
           "%d + 1 steps = %d steps in one run bit for bit (vz = %.17g)" % (n1, n1 + 1, vz_del))
    for edit, name in ((3, "displace_atoms all move 1 0 0"), (4, "set atom 1 omegax 5")):
        (vz1, _, _), (vz2, _, _) = two_runs(runner, edit, v0, n1, "edits_%d" % edit)
        exact = vz1 - (1 - a) * G * dt
        expect(abs(vz2 - exact) < ROUNDOFF, "apex, then %s, 1 step: falling from the start, vz = "
               "vz0 - (1-a) g dt = %.9f (got %.9f; the kept sign would give %.9f)"
               % (name, exact, vz2, vz_none))


# ---------------------------------------------------------------------------
# runs in chunks without a setup


def check_chunks(runner):
    """`run N pre no` (how the drop deck runs, in chunks) has no setup: the
    forces of the last step stay in atom->f, already damped. A run 0 before
    it (its setup forces, undamped) and the chunks after a run that made
    steps must give the uninterrupted run: a sphere falling at v0 < 0 under
    (1 - a) m g, and f_ID = a m g |dz|, exactly."""
    a, dt, n, mg = 0.3, 1e-3, 200, MASS * G
    deck = os.path.join(DECKS, "chunks.lmp")
    res = {}
    for mode, name in ((0, "one run"), (1, "run 0, then 4 chunks with pre no"),
                       (2, "run 50, then 3 chunks with pre no")):
        _, proc = runner.run(deck, [("a", a), ("mode", mode), ("n", n), ("m", 50)],
                             tag="chunks_%d" % mode)
        vz, z, e = res[mode] = result_line(proc)
        exact = -1.0 - (1 - a) * G * n * dt
        expect(abs(vz - exact) < ROUNDOFF, "%s: vz = v0 - (1-a) g t = %.9f (got %.9f)"
               % (name, exact, vz))
        expect(abs(e - a * mg * abs(z)) < ROUNDOFF * mg, "%s: f_ID = a m g |dz| = %.9f J (got %.9f)"
               % (name, a * mg * abs(z), e))
    expect(res[1][0] == res[0][0] and res[2][0] == res[0][0], "chunks and one run: the same vz "
           "bit for bit (%.17g)" % res[0][0])


# ---------------------------------------------------------------------------
# deletion by an earlier fix


def check_deletion(runner):
    """fix massflow/mesh (defined before the damping) deletes a sphere in its
    pre_exchange: the energy the sphere dissipated stays, under its type, and
    the others' energies stay exact."""
    a, dt, mg = 0.3, 1e-3, MASS * G
    folder, _ = runner.run(os.path.join(DECKS, "deletion.lmp"), [("a", a)], tag="deletion")
    d = load_table(os.path.join(folder, "deletion.txt"))
    n, zB, vB, zC, e, e1, e2 = (d[:, k] for k in range(1, 8))
    kept = np.where(n == 3)[0]
    expect(len(kept) > 10 and np.all(n[kept[-1] + 1:] == 2) and kept[-1] + 50 < len(n),
           "sphere A deleted at t = %.3f s, %d rows before the end" % (d[kept[-1] + 1, 0],
                                                                     len(n) - kept[-1] - 1))
    err = np.max(np.abs(e2 - a * mg * np.abs(zC)))
    expect(err < ROUNDOFF * mg, "type 2 (C, not deleted): f_ID[2] = a m g |dz| at every row, "
           "also after the deletion (max error %.1e J)" % err)
    last = kept[-1]
    # A fell with B; its energy is B's at its last row, plus the half step it
    # made after it (a m g dt/4 |v + v_half|) before it was deleted.
    eA = a * mg * (abs(zB[last]) + dt / 4 * abs(2 * vB[last] - (1 - a) * G * dt / 2))
    before = np.max(np.abs(e1[:last + 1] - 2 * a * mg * np.abs(zB[:last + 1])))
    after = np.max(np.abs(e1[last + 1:] - a * mg * np.abs(zB[last + 1:]) - eA))
    expect(before < ROUNDOFF * mg and after < ROUNDOFF * mg,
           "type 1: f_ID[1] = B's a m g |dz| plus A's, frozen at its deletion (%.6f J; max "
           "error %.1e J before, %.1e J after)" % (eA, before, after))
    expect(np.max(np.abs(e - e1 - e2)) < ROUNDOFF * mg, "f_ID = f_ID[1] + f_ID[2]")


# ---------------------------------------------------------------------------
# delete_atoms between runs, and an atom lost through the box


def check_deleted(runner):
    """f_ID read between runs around a delete_atoms of the left half of a row
    of falling spheres (on two ranks: every atom of rank 0): each evaluation is
    a collective of all ranks, the job runs on, and the deleted spheres keep
    what they dissipated. Issue 26: one rank entered MPI_Allreduce alone."""
    deck = os.path.join(DECKS, "deleted.lmp")
    res = {}
    for nprocs in (1, 2):
        _, proc = runner.run(deck, nprocs=nprocs, tag="deleted_np%d" % nprocs, timeout=120)
        lines = dict((l.split()[0], [float(v) for v in l.split()[1:]])
                     for l in proc.stdout.splitlines() if l.split()[:1] in (["BEFORE"], ["AFTER"],
                                                                            ["END"]))
        if sorted(lines) != ["AFTER", "BEFORE", "END"]:
            raise CheckFailed("%d ranks: BEFORE, AFTER and END lines expected, got %s"
                              % (nprocs, sorted(lines)))
        before, after, (end, n) = lines["BEFORE"][0], lines["AFTER"][0], lines["END"]
        expect(n == 4 and after == before and end > after,
               "%d rank%s: the job runs on after delete_atoms (4 spheres left); f_ID %.12g J "
               "before the deletion, %.12g J after it, %.12g J 10 steps later"
               % (nprocs, "s" if nprocs > 1 else "", before, after, end))
        res[nprocs] = (before, after, end)
    rel = max(abs(a - b) / a for a, b in zip(res[1], res[2]))
    expect(rel < 1e-12, "1 and 2 ranks: the same f_ID before, after and 10 steps after the "
           "deletion (max relative difference %.1e)" % rel)


def check_lost(runner):
    """A sphere that leaves through the floor of the box with `thermo_modify
    lost ignore` keeps what it dissipated: f_ID never decreases. Issue 26: it
    dropped by the lost sphere's share."""
    a, mg = 0.3, MASS * G
    for nprocs in (1, 2):
        folder, _ = runner.run(os.path.join(DECKS, "lost.lmp"), [("a", a)], nprocs=nprocs,
                               tag="lost_np%d" % nprocs)
        d = load_table(os.path.join(folder, "lost.txt"))
        n, e, e1 = d[:, 1], d[:, 2], d[:, 3]
        gone = np.where(n == 1)[0]
        expect(len(gone) > 50 and gone[0] > 50 and np.all(n[:gone[0]] == 2),
               "%d rank%s: sphere 1 lost at t = %.3f s, %d rows before the end"
               % (nprocs, "s" if nprocs > 1 else "", d[gone[0], 0], len(gone)))
        step = np.diff(e)
        expect(np.all(step > 0) and np.array_equal(e, e1),
               "%d rank%s: f_ID grows at every step, also across the loss (smallest step %.3e "
               "J, %.3e J across it; f_ID = f_ID[1])" % (nprocs, "s" if nprocs > 1 else "",
                                                        np.min(step), step[gone[0] - 1]))
        # Both fall freely until then: each dissipates a m g |dz| per step, the
        # same amount, so the step before the loss is twice what one sphere does.
        expect(step[gone[0]] < step[gone[0] - 2] and step[gone[0]] > 0.4 * step[gone[0] - 2],
               "%d rank%s: after the loss f_ID grows by the remaining sphere's share only"
               % (nprocs, "s" if nprocs > 1 else ""))


# ---------------------------------------------------------------------------
# what the fix refuses at a run

INIT_DECK = """atom_style sphere
atom_modify map array
units si
newton off
communicate single vel yes
boundary f f f
region box block -1 1 -1 1 -1 1 units box
create_box 1 box
create_atoms 1 single -0.5 0 0 units box
create_atoms 1 single 0.5 0 0 units box
create_atoms 1 single 0.6 0 0 units box
set atom * diameter 0.1 density 2500
group g1 id 1
group g2 id 2 3
variable ntypes equal 1
variable kn equal 1e5
variable kt equal 1e5
variable mu equal 0.5
include {decks}/elastic_gran.lmp
neigh_modify delay 0
timestep 1e-4
fix grav all gravity 9.81 vector 0 0 -1
{fixes}
run 10
"""

INIT_CASES = [
    # name, fixes, message that must appear (None: must run, without warning)
    ("atoms not integrated", "fix integ g1 nve/sphere\nfix damp all damping/local 0.3",
     "Fix damping/local damp: 2 atoms of group all are not integrated by fix nve/sphere"),
    ("rigid body", "fix integ g1 nve/sphere\nfix rb g2 rigid single\nfix damp all damping/local 0.3",
     "Fix damping/local damp: 2 atoms of group all are also integrated by fix rb (rigid)"),
    ("two fixes on the same atoms",
     "fix integ all nve/sphere\nfix d1 all damping/local 0.3\nfix d2 g1 damping/local 0.5",
     "Fix damping/local d2: 1 atoms of its group g1 are also in group all of fix damping/local "
     "d1; only one fix damping/local per atom is allowed"),
    ("two fixes on disjoint groups",
     "fix integ all nve/sphere\nfix d1 g2 damping/local 0.3\nfix d2 g1 damping/local 0.5", None),
    # a shaped block of the drop: the soil damped, the body moved by fix rigid
    # and damped by damping/rigid, which acts after it on other atoms
    ("beside a damped rigid body",
     "fix integ g1 nve/sphere\nfix damp g1 damping/local 0.3\nfix rb g2 rigid single\n"
     "fix dr g2 damping/rigid rb 0.05", None),
]


def check_refusals(runner):
    os.makedirs(runner.workdir, exist_ok=True)
    for i, (name, fixes, message) in enumerate(INIT_CASES):
        deck = os.path.join(runner.workdir, "init_%02d.lmp" % i)
        with open(deck, "w") as out:
            out.write(INIT_DECK.format(decks=DECKS, fixes=fixes))
        nprocs = 2 if i == 0 else 1
        _, proc = runner.run(deck, nprocs=nprocs, expect_error=True, tag="init_%02d" % i)
        errors = [l for l in proc.stdout.splitlines() if l.startswith("ERROR")]
        warnings = [l for l in proc.stdout.splitlines() if "WARNING: Fix damping/local" in l]
        if message is None:
            expect(proc.returncode == 0 and not errors and not warnings,
                   "%s: runs, with no warning from the fix%s" % (name, "" if not warnings else
                                                               ": " + warnings[0]))
        else:
            expect(proc.returncode == 1 and len(errors) == 1 and message in errors[0],
                   "%s%s: refused at the run, one message: %s"
                   % (name, ", 2 ranks" if nprocs == 2 else "",
                      errors[0] if errors else proc.stdout[-300:]))


# ---------------------------------------------------------------------------
# AVX2 and plain variants of the kernels


def check_clones(runner):
    """The default build (AVX2 variants of the kernels picked at load time on
    a processor that has AVX2) and a build without them give the same run,
    bit for bit: the vectorised loops do the same operations per component."""
    if not runner.scalar_exe or not os.path.exists(runner.scalar_exe):
        raise CheckFailed("build without target clones not found (--scalar-exe %s)"
                          % runner.scalar_exe)
    avx2 = " avx2" in open("/proc/cpuinfo").read()
    print("     processor %s AVX2" % ("has" if avx2 else "has no"))
    deck = os.path.join(DECKS, "pile.lmp")
    default, r_default = runner.run(deck, [("nsteps", 1000)], tag="clones_default")
    scalar, r_scalar = runner.run(deck, [("nsteps", 1000)], exe=runner.scalar_exe,
                                  tag="clones_off")
    expect(np.array_equal(load_atoms(default, "pile.atoms"), load_atoms(scalar, "pile.atoms")),
           "pile, 1000 steps: default build and -DROCKSHED_TARGET_CLONES=OFF, same final state "
           "bit for bit")
    expect(np.array_equal(result_line(r_default), result_line(r_scalar)),
           "same f_ID, kinetic and rotational energy to the last digit (f_ID = %.17g J)"
           % result_line(r_default)[0])


CHECKS = {
    "free_fall": check_free_fall,
    "oscillator": check_oscillator,
    "rotation": check_rotation,
    "order": check_order,
    "restart": check_restart,
    "mpi": check_mpi,
    "stock": check_stock,
    "bad_input": check_bad_input,
    "reference": check_reference,
    "extremes": check_extremes,
    "edits": check_edits,
    "chunks": check_chunks,
    "deletion": check_deletion,
    "deleted": check_deleted,
    "lost": check_lost,
    "refusals": check_refusals,
    "clones": check_clones,
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("check", choices=sorted(CHECKS) + ["all"])
    parser.add_argument("--exe", required=True, help="liggghts-pfc executable")
    parser.add_argument("--stock", default=shutil.which("liggghts"),
                        help="stock liggghts executable (check 'stock')")
    parser.add_argument("--scalar-exe", help="liggghts-pfc built with -DROCKSHED_TARGET_CLONES=OFF "
                        "(check 'clones')")
    parser.add_argument("--mpiexec", default=shutil.which("mpirun") or "mpirun")
    parser.add_argument("--workdir", help="folder for the runs (default: a temporary one)")
    parser.add_argument("--regenerate", action="store_true",
                        help="rewrite the stored reference data instead of comparing")
    args = parser.parse_args()
    temp = None
    if not args.workdir:
        temp = tempfile.mkdtemp(prefix="damping_checks_")
        args.workdir = temp
    runner = Runner(args)
    names = sorted(CHECKS) if args.check == "all" else [args.check]
    failed = []
    for name in names:
        print("== " + name)
        try:
            if name == "reference":
                check_reference(runner, args.regenerate)
            else:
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
