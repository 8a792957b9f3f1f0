"""fix halt (docs/fix_halt.md) on one sphere moving at a constant speed, so
that the step where a condition first holds is known exactly: z = z0 + v t.
The step the run stops at, with repeat and across runs; that the script goes
on after `error continue` and stops after `error hard`; that a run cut by
the fix and continued gives the trajectory of an uninterrupted one bit for
bit (with fix damping/local and gravity, whose state spans runs); that a fix
defined after it sees the halt step as the run's last; the count kept in a
restart file; 2 MPI ranks; each bad argument's own message."""

import re

import pytest

from conftest import refusal, run_deck

# z = 0.001 * step: the sphere starts at z = 0 and moves at 0.1 m/s, dt = 0.01 s
HEAD = """units si
atom_style sphere
atom_modify map array sort 0 0
boundary f f f
region box block -1 1 -1 1 -1 2 units box
create_box 1 box
create_atoms 1 single 0 0 0 units box
set atom 1 diameter 0.1 density 1000
velocity all set 0 0 0.1 units box
fix integ all nve/sphere
timestep 0.01
variable z equal z[1]
thermo_style custom step atoms
thermo 1000
"""


def _values(out, tag):
    """The numbers of the script's `print "tag a b c"` line."""
    line = next(l for l in out.splitlines() if l.startswith(tag + " "))
    return [float(v) for v in line.split()[1:]]


def test_stops_at_the_first_check_where_the_condition_holds(tmp_path):
    # z > 0.0345 from step 35 on (z = 0.035); checks every 4 steps: 36
    p = run_deck(tmp_path, HEAD + """fix h all halt 4 v_z > 0.0345 error continue
run 100
print "END $(step) $(f_h) $(f_h[2]) $(f_h[3])"
""")
    step, halted, count, value = _values(p.stdout, "END")
    assert (step, halted, count) == (36, 1, 1)
    assert value == pytest.approx(0.036, abs=1e-15)
    assert "Fix halt h: v_z > 0.0345 at step 36 (value " in p.stdout
    # the run's own lines report the steps it made
    assert re.search(r"Loop time of \S+ on 1 procs for 36 steps", p.stdout), p.stdout[-2000:]


def test_the_halt_step_prints_thermo_and_its_computes_are_current(tmp_path):
    # thermo every 1000 steps: the halt at 36 prints one anyway, as a run's
    # last step does, so a compute in it may be read between runs
    p = run_deck(tmp_path, HEAD.replace("thermo_style custom step atoms", "compute kk all ke\n"
                                        "thermo_style custom step atoms c_kk") + """fix h all halt 4 v_z > 0.0345 error continue message no
run 100
print "KE $(c_kk)"
""")
    assert re.search(r"^\s+36\s+1\s+\S+\s*$", p.stdout, re.M), p.stdout[-1500:]
    m = 4 / 3 * 3.141592653589793 * 0.05 ** 3 * 1000
    assert _values(p.stdout, "KE")[0] == pytest.approx(0.5 * m * 0.1 ** 2, rel=1e-12)


def test_repeat_needs_consecutive_checks(tmp_path):
    # holds from step 35 on; checks at 36, 40, 44: the third is 44
    p = run_deck(tmp_path, HEAD + """fix h all halt 4 v_z > 0.0345 repeat 3 error continue message no
run 100
print "END $(step) $(f_h[2])"
""")
    assert _values(p.stdout, "END") == [44, 3]
    assert "Fix halt" not in p.stdout            # message no


def test_repeat_restarts_its_count_when_the_condition_fails(tmp_path):
    # |z - 0.02| < 0.0035 holds at steps 17..23 only: checks 20 (count 1),
    # 24 fails; never 2 in a row with N = 4 ... but 2 in a row with N = 2 (18, 20)
    p = run_deck(tmp_path, HEAD + """variable near equal abs(v_z-0.02)
fix a all halt 4 v_near < 0.0035 repeat 2 error continue message no
run 60
print "A $(step) $(f_a) $(f_a[2])"
unfix a
fix b all halt 2 v_near < 0.0035 repeat 2 error continue message no
velocity all set 0 0 -0.1 units box
run 60
print "B $(step) $(f_b) $(z[1])"
""")
    assert _values(p.stdout, "A") == [60, 0, 0]
    # back down from z = 0.06: z(60 + k) = 0.06 - 0.001 k, inside (0.0165, 0.0235)
    # at k = 37..43; checks at even steps 98, 100: stops at 100
    step, halted, z = _values(p.stdout, "B")
    assert (step, halted) == (100, 1)
    assert z == pytest.approx(0.02, abs=1e-12)


def test_fix_modify_repeat_sets_k_and_keeps_the_count(tmp_path):
    # holds from step 35 on; checks every 4 steps: 36 (1), 40 (2) in the
    # first run of 41 steps; K raised to 4 between the runs: 44 (3), 48 (4)
    p = run_deck(tmp_path, HEAD + """fix h all halt 4 v_z > 0.0345 repeat 10 error continue message no
run 41
print "A $(step) $(f_h[2])"
fix_modify h repeat 4
run 100
print "B $(step) $(f_h) $(f_h[2])"
""")
    assert _values(p.stdout, "A") == [41, 2]
    assert _values(p.stdout, "B") == [48, 1, 4]


@pytest.mark.parametrize("line,message", [
    ("fix_modify h repeat 0", "fix_modify h repeat: K (consecutive checks) must be a whole number >= 1; got '0'"),
    ("fix_modify h repeat", "fix_modify h repeat: K (consecutive checks) must be a whole number >= 1; got ''"),
    ("fix_modify h often 2", "fix_modify h: unknown keyword 'often' (fix halt takes repeat K)"),
])
def test_fix_modify_refuses_what_it_does_not_take(tmp_path, line, message):
    p = run_deck(tmp_path, HEAD + "fix h all halt 4 v_z > 1 error continue\n" + line + "\nrun 10\n", check=False)
    assert p.returncode != 0 and message in p.stdout, p.stdout[-1500:]


def test_the_script_goes_on_and_later_runs_run_to_their_end(tmp_path):
    p = run_deck(tmp_path, HEAD + """fix h all halt 5 v_z > 0.0505 error continue message no
run 30
print "R1 $(step) $(f_h)"
run 100
print "R2 $(step) $(f_h)"
run 7
print "R3 $(step) $(f_h) $(f_h[2])"
unfix h
run 20
print "R4 $(step)"
""")
    assert _values(p.stdout, "R1") == [30, 0]          # z = 0.03: not yet
    assert _values(p.stdout, "R2") == [55, 1]          # z > 0.0505 from step 51; check at 55
    # still true at every later check: the next check (60) stops again; run 7 ends at 60 < 62
    assert _values(p.stdout, "R3") == [60, 1, 2]
    assert _values(p.stdout, "R4") == [80]


def test_error_hard_stops_liggghts_with_the_condition(tmp_path):
    p = run_deck(tmp_path, HEAD + """fix h all halt 10 v_z >= 0.0195
run 100
print "NOT REACHED"
""", check=False)
    assert p.returncode != 0
    assert "ERROR: Fix halt h: v_z >= 0.0195 at step 20 (value " in p.stdout
    assert "NOT REACHED" not in p.stdout


def test_a_fix_defined_after_it_ends_its_run_there(tmp_path):
    # sample/hold samples every 50 steps and at a run's last step: the halt
    # at 36 is the last step, so its sample is that of step 36
    p = run_deck(tmp_path, HEAD + """fix h all halt 4 v_z > 0.0345 error continue message no
fix s all sample/hold 50 v_z
run 100
print "END $(step) $(f_s[1])"
""")
    step, sampled = _values(p.stdout, "END")
    assert step == 36
    assert sampled == pytest.approx(0.036, abs=1e-15)


DAMPED = HEAD.replace("fix integ all nve/sphere", "fix grav all gravity 9.81 vector 0 0 -1\n"
                      "fix dmp all damping/local 0.3\nfix integ all nve/sphere") + """
velocity all set 0.3 -0.2 2.0 units box
"""


def test_a_cut_run_continued_is_the_uninterrupted_run(tmp_path):
    # the sphere goes up and falls back (damped); the run is cut at the apex
    # and continued, against one run of the same steps. Runs in a row with
    # pre no, as the drop deck makes them (a fix acts from the next run with
    # a setup, here run 0).
    out = "print \"X $(step) $(x[1]) $(y[1]) $(z[1]) $(vx[1]) $(vy[1]) $(vz[1]) $(f_dmp)\""
    straight = run_deck(tmp_path, DAMPED + "run 0 post no\nrun 80 pre no post no\n" + out + "\n", name="a.lmp")
    cut = run_deck(tmp_path, DAMPED + """variable armed equal 1
variable falling equal (vz[1]<0)*v_armed
fix h all halt 1 v_falling != 0 error continue message no
run 0 post no
run 80 pre no post no
print "CUT $(step)"
variable armed equal 0
run $(80-step) pre no post no
""" + out + "\n", name="b.lmp")
    cut_at = _values(cut.stdout, "CUT")[0]
    assert 10 < cut_at < 70, cut_at
    # $(...) prints 20 significant digits: the same text is the same double
    a = next(l for l in straight.stdout.splitlines() if l.startswith("X "))
    b = next(l for l in cut.stdout.splitlines() if l.startswith("X "))
    assert a.split()[:8] == b.split()[:8]
    # the damping work, a sum over steps, to round-off
    assert float(b.split()[8]) == pytest.approx(float(a.split()[8]), rel=1e-14)


def test_the_count_is_kept_in_a_restart_file(tmp_path):
    # repeat 3, checks every 5 from step 35 on (z > 0.0345): 35, 40 held when
    # the restart is written at 40; the continued run stops at 45, as one run would
    run_deck(tmp_path, HEAD + """fix h all halt 5 v_z > 0.0345 repeat 3 error continue message no
run 40
print "W $(f_h[2])"
write_restart s.restart
""", name="w.lmp")
    p = run_deck(tmp_path, """units si
atom_style sphere
atom_modify map array sort 0 0
read_restart s.restart
fix integ all nve/sphere
variable z equal z[1]
fix h all halt 5 v_z > 0.0345 repeat 3 error continue message no
run 100
print "END $(step)"
""", name="r.lmp")
    assert _values(p.stdout, "END") == [45]


def test_two_ranks_stop_at_the_same_step(tmp_path):
    # a sphere on each side of x = 0 (one per rank on a 2 x 1 x 1 grid); the
    # condition is on the one of rank 1
    body = HEAD.replace("create_atoms 1 single 0 0 0 units box",
                        "create_atoms 1 single -0.5 0 0 units box\ncreate_atoms 1 single 0.5 0 0 units box")
    body = body.replace("set atom 1 diameter", "set group all diameter").replace("variable z equal z[1]",
                                                                                 "variable z equal z[2]")
    p = run_deck(tmp_path, "processors 2 1 1\n" + body + """fix h all halt 4 v_z > 0.0345 error continue message no
run 100
print "END $(step) $(f_h) $(z[1])"
""", ranks=2)
    step, halted, z1 = _values(p.stdout, "END")
    assert (step, halted) == (36, 1)
    assert z1 == pytest.approx(0.036, abs=1e-15)


FIX = "fix h all halt"
BAD = [
    (f"{FIX} 10 v_z >", "needs N, a variable, an operator and a value"),
    (f"{FIX} 0 v_z > 1", "N (steps between checks) must be a whole number >= 1; got '0'"),
    (f"{FIX} 2.5 v_z > 1", "got '2.5'"),
    (f"{FIX} 10 z > 1", "must be an equal-style variable, v_name; got 'z'"),
    (f"{FIX} 10 tlimit > 1", "attribute 'tlimit' of LAMMPS' fix halt is not offered here"),
    (f"{FIX} 10 v_z => 1", "operator must be one of < <= > >= == != ; got '=>'"),
    (f"{FIX} 10 v_z > one", "must be a finite number; got 'one'"),
    (f"{FIX} 10 v_z > inf", "must be a finite number; got 'inf'"),
    (f"{FIX} 10 v_z > 1 repeat 0", "repeat K (consecutive checks) must be a whole number >= 1; got '0'"),
    (f"{FIX} 10 v_z > 1 repeat", "keyword repeat needs a value"),
    (f"{FIX} 10 v_z > 1 error soft", "error soft (LAMMPS: skip the later runs too) is not offered"),
    (f"{FIX} 10 v_z > 1 error maybe", "error must be hard or continue; got 'maybe'"),
    (f"{FIX} 10 v_z > 1 message 1", "message must be yes or no; got '1'"),
    (f"{FIX} 10 v_z > 1 path x", "unknown keyword 'path' (allowed: repeat, error, message)"),
    (f"{FIX} 10 v_nope > 1", "no variable 'nope'"),
    (f"variable a atom x\n{FIX} 10 v_a > 1", "variable 'a' is not equal-style"),
]


@pytest.mark.parametrize("line,message", BAD, ids=[m for _, m in BAD])
def test_bad_arguments_get_their_own_message(tmp_path, line, message):
    p = run_deck(tmp_path, HEAD + line + "\nrun 10\n", check=False)
    assert message in refusal(p, "Fix halt h"), p.stdout[-1500:]
