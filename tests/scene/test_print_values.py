"""fix print/values (docs/fix_print_values.md) on one falling sphere: the same
bytes as fix print of the same equal-style variables (whose ${...} is
%.15g), on 1 and 2 MPI ranks; the row at a run's setup, once per step;
file against append; the title and the format keywords; computes' and
fixes' scalars and elements; each bad argument's own message."""


import pytest

from conftest import refusal, run_deck

HEAD = """units si
atom_style sphere
atom_modify map array sort 0 0
boundary f f f
region box block -1 1 -1 1 -2 2 units box
create_box 1 box
create_atoms 1 single 0 0 0 units box
create_atoms 1 single 0.5 0 0 units box
set group all diameter 0.1 density 1000
velocity all set 0.1 0.2 0.3 units box
fix grav all gravity 9.81 vector 0 0 -1
fix integ all nve/sphere
timestep 0.001
variable t equal step*dt
variable z equal z[1]
variable vz equal vz[1]
variable third equal 1/3
compute cm all com
thermo 1000
"""


SAME = HEAD + """fix pv all print/values 7 file pv.txt v_t v_z v_vz v_third c_cm[3] title "# t z vz third zcm"
variable zcm equal c_cm[3]
print "# t z vz third zcm" file fp.txt screen no
fix fp all print 7 "${t} ${z} ${vz} ${third} ${zcm}" append fp.txt screen no title none
run 0 post no
print "${t} ${z} ${vz} ${third} ${zcm}" append fp.txt screen no
run 200 pre no post no
"""


@pytest.mark.parametrize("ranks", [1, 2])
def test_the_bytes_of_fix_print(tmp_path, ranks):
    body = SAME if ranks == 1 else "processors 2 1 1\n" + SAME
    run_deck(tmp_path, body, ranks)
    pv = (tmp_path / "pv.txt").read_bytes()
    assert pv == (tmp_path / "fp.txt").read_bytes()
    lines = pv.decode().splitlines()
    # the title, the row at the setup of run 0 (step 0), then steps 7, 14, ... 196
    assert lines[0] == "# t z vz third zcm" and len(lines) == 1 + 1 + 28
    assert lines[1].split()[0] == "0" and lines[2].split()[0] == "0.007"
    assert lines[1].split()[3] == "0.333333333333333"          # %.15g


def test_one_row_per_step_at_setups(tmp_path):
    run_deck(tmp_path, HEAD + """fix pv all print/values 5 file pv.txt v_t title none
run 0
run 0
run 10
run 3
run 2
""")
    rows = [float(l) for l in (tmp_path / "pv.txt").read_text().split()]
    # step 0 at the first setup only; 5, 10 at the ends of steps; the setup
    # of run 3 at step 10 writes nothing more; 13 is no multiple; 15
    assert rows == pytest.approx([0, 0.005, 0.01, 0.015], abs=1e-15)


def test_file_replaces_and_append_adds(tmp_path):
    (tmp_path / "old.txt").write_text("kept\n")
    (tmp_path / "new.txt").write_text("gone\n")
    run_deck(tmp_path, HEAD + """fix a all print/values 10 append old.txt v_t
fix b all print/values 10 file new.txt v_t
run 10
""")
    assert (tmp_path / "old.txt").read_text().splitlines() == ["kept", "# v_t", "0", "0.01"]
    assert (tmp_path / "new.txt").read_text().splitlines() == ["# v_t", "0", "0.01"]


def test_format_and_values_of_computes_and_fixes(tmp_path):
    run_deck(tmp_path, HEAD + """compute ke all ke
fix ps all print/values 10 file ps.txt c_ke c_cm[1] f_grav format "%.4e" title none
run 20
""")
    rows = (tmp_path / "ps.txt").read_text().splitlines()
    assert len(rows) == 3
    for row in rows:
        vals = row.split()
        assert len(vals) == 3 and all("e" in v and len(v.split("e")[0].split(".")[1]) == 4 for v in vals), row
    ke0, x0 = (float(v) for v in rows[0].split()[:2])
    m = 2 * 1000 * 4 / 3 * 3.141592653589793 * 0.05 ** 3
    assert ke0 == pytest.approx(0.5 * m * (0.01 + 0.04 + 0.09), rel=1e-4)
    assert x0 == pytest.approx(0.25, rel=1e-4)


def test_default_title_is_the_values(tmp_path):
    run_deck(tmp_path, HEAD + "fix pv all print/values 10 file pv.txt v_t c_cm[3]\nrun 0\n")
    assert (tmp_path / "pv.txt").read_text().splitlines()[0] == "# v_t c_cm[3]"


FIX = "fix pv all print/values"
BAD = [
    (f"{FIX} 10 file pv.txt", "needs N, file or append, a file name and at least one value"),
    (f"{FIX} 0 file pv.txt v_t", "N (steps between rows) must be a whole number >= 1; got '0'"),
    (f"{FIX} 10 write pv.txt v_t", "after N comes file (a new file) or append (to the end of one); got 'write'"),
    (f"{FIX} 10 file pv.txt title x", "needs at least one value"),
    (f"{FIX} 10 file pv.txt v_t colour red", "'colour' is neither a value"),
    (f"{FIX} 10 file pv.txt v_t title", "keyword title needs a value"),
    (f"{FIX} 10 file pv.txt v_t format %d", "format '%d' must hold one printf conversion of a number"),
    (f"{FIX} 10 file pv.txt v_t format %s", "format '%s' must hold one printf conversion"),
    (f'{FIX} 10 file pv.txt v_t format "%g %g"', "must hold one printf conversion"),
    (f"{FIX} 10 file pv.txt v_t format plain", "format 'plain' must hold one printf conversion"),
    (f"{FIX} 10 file nodir/pv.txt v_t", "cannot open 'nodir/pv.txt' to write"),
    (f"{FIX} 10 file pv.txt c_nope", "no compute with ID 'nope'"),
    (f"{FIX} 10 file pv.txt c_cm", "compute 'cm' has no global scalar"),
    (f"{FIX} 10 file pv.txt c_cm[4]", "compute 'cm' has no element 4 of a global vector (it has 3)"),
    (f"{FIX} 10 file pv.txt f_integ", "fix 'integ' has no global scalar"),
    (f"{FIX} 10 file pv.txt v_t[1]", "a variable takes no index"),
    (f"{FIX} 10 file pv.txt v_nope", "no variable 'nope'"),
    (f"variable pa atom x\n{FIX} 10 file pv.txt v_pa", "variable 'pa' is not equal-style"),
]


@pytest.mark.parametrize("line,message", BAD, ids=[m for _, m in BAD])
def test_bad_arguments_get_their_own_message(tmp_path, line, message):
    p = run_deck(tmp_path, HEAD + line + "\nrun 10\n", check=False)
    assert message in refusal(p, "Fix print/values pv"), p.stdout[-1500:]
