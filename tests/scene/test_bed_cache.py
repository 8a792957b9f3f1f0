"""The settled bed is built once per soil and reused, also by cases that run
at the same time."""

import json
import os
import shutil
import subprocess

import pytest

from conftest import LMP, REPO, RUN_CASE, TINY_BED, run_case


def test_second_case_reuses_the_bed(tiny, cache, tmp_path):
    key = tiny.meta["bed"]["key"]
    bed = cache / key
    restart = bed / "bed.restart"
    before = (restart.stat().st_mtime_ns, restart.stat().st_size)
    out = tmp_path / "again"
    p = run_case(out, TINY_BED + ["block_radius=0.15", "block_mass=36", "h=0.5", "t_max=0.01"], cache)
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["bed"]["key"] == key and meta["bed"]["reused"] is True
    # progress on stdout, diagnostics on stderr (issue 16)
    assert "reusing the settled bed" in p.stdout and "building" not in p.stdout + p.stderr
    assert (restart.stat().st_mtime_ns, restart.stat().st_size) == before
    assert meta["particles"] == tiny.meta["particles"]
    # a drop parameter does not change the bed key, a soil parameter does
    from rockshed import params as P
    base = P.case_parameters(P.parse_assignments(TINY_BED))
    v = dict(base, h=7.0, alpha_soil=0.4, mu_block=0.1, dt_fraction=0.2)
    assert P.bed_key(v, meta["liggghts_version"]) == P.bed_key(base, meta["liggghts_version"])
    for name, value in (("mu_soil", 0.5), ("kn", 2e7), ("seed", 15485863), ("r_max", 0.07),
                        ("dt_fraction_settle", 0.2), ("settle_v_trim", 0.02), ("alpha_settle", 0.2)):
        assert P.bed_key(dict(base, **{name: value}), "x") != P.bed_key(base, "x"), name


def test_parallel_cases_build_one_bed(tmp_path):
    """Two cases on a new soil started together: one builds, the other waits
    for the lock and reuses; one bed in the cache."""
    cache = tmp_path / "beds"
    env = dict(os.environ, ROCKSHED_BED_CACHE=str(cache), LIGGGHTS_PFC=str(LMP))
    args = ["L=0.6", "seed=49979687", "block_radius=0.12", "block_mass=18", "t_max=0.005"]
    procs = [subprocess.Popen([str(RUN_CASE), str(tmp_path / f"c{k}"), *args, f"h={k + 1}"], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for k in range(2)]
    errs = [p.communicate(timeout=600)[0] for p in procs]   # progress: stdout
    assert [p.returncode for p in procs] == [0, 0], errs
    assert sum("building the settled bed" in e for e in errs) == 1, errs
    assert sum("reusing the settled bed" in e for e in errs) == 1, errs
    assert all("waiting" not in e or "being built by another case" in e for e in errs)
    beds = [d for d in cache.iterdir() if d.is_dir()]
    assert len(beds) == 1 and (beds[0] / "bed.restart").is_file(), beds
    keys = {json.loads((tmp_path / f"c{k}" / "metadata.json").read_text())["bed"]["key"] for k in range(2)}
    assert keys == {beds[0].name}


def test_key_follows_the_bed_deck_and_what_it_includes(tmp_path):
    """The key changes with the content of bed.lmp, of every file it
    includes (also one included later, at any depth) and of the damping
    fix's source; not with defaults.lmp's text (its [bed] values are in the
    key as values). An include the key cannot follow is refused. No
    LIGGGHTS run: a copy of inputs/ and plugin/."""
    from rockshed import params as P
    inputs, plugin = tmp_path / "inputs", tmp_path / "plugin"
    shutil.copytree(REPO / "inputs", inputs)
    shutil.copytree(REPO / "plugin", plugin)
    values = P.case_parameters(P.parse_assignments([]))

    def key():
        return P.bed_key(values, "v", inputs=inputs, plugin=plugin)

    k0 = key()
    assert k0 == P.bed_key(values, "v"), "the copy must give the repository's key"
    files = P.bed_deck_files(inputs)
    assert files[0] == "bed.lmp" and "lib/settle.lmp" in files and "defaults.lmp" not in files
    for rel in files + [f"../plugin/{r}" for r in P.PLUGIN_SOURCES]:
        path = inputs / rel
        text = path.read_text()
        path.write_text(text + "# a change\n")
        assert key() != k0, rel
        path.write_text(text)
    assert key() == k0
    # defaults.lmp: only through the parameter values
    d = inputs / "defaults.lmp"
    d.write_text(d.read_text().replace("end of the drop at the latest", "end of the drop"))
    assert key() == k0
    # a file included from an included file (depth 2) is followed
    (inputs / "lib" / "extra.lmp").write_text("variable extra equal 1\n")
    settle = inputs / "lib" / "settle.lmp"
    settle.write_text("include ${inputs}/lib/extra.lmp\n" + settle.read_text())
    assert "lib/extra.lmp" in P.bed_deck_files(inputs)
    k1 = key()
    (inputs / "lib" / "extra.lmp").write_text("variable extra equal 2\n")
    assert key() != k1
    # an include that does not go through ${inputs} cannot be followed
    settle.write_text("include lib/other.lmp\n" + settle.read_text())
    with pytest.raises(P.ParameterError, match="settle.lmp:1: include"):
        key()


def _copy_bed(tiny, cache, tmp_path):
    """A private cache holding a copy of the tiny case's bed."""
    import shutil
    key = tiny.meta["bed"]["key"]
    mine = tmp_path / "beds"
    shutil.copytree(cache / key, mine / key)
    return mine, key


def test_a_damaged_cached_bed_is_never_used(tiny, cache, tmp_path):
    """An empty bed.json was reused (a traceback after the whole drop), a
    truncated bed.restart gave "Did not assign all atoms correctly" and
    stayed cached (issue 15). Checked before every reuse now."""
    import shutil
    from rockshed.drivers import bedcache as RC
    mine, key = _copy_bed(tiny, cache, tmp_path)
    bed = mine / key
    assert RC.check_bed(bed, key) is None
    restart = bed / "bed.restart"
    data = restart.read_bytes()
    restart.write_bytes(data[: len(data) // 2])
    assert "truncated" in RC.check_bed(bed, key)
    restart.write_bytes(data[:-1] + bytes([data[-1] ^ 1]))
    assert "checksum" in RC.check_bed(bed, key)
    restart.write_bytes(data)
    assert "for key" in RC.check_bed(bed, "0" * 20)
    (bed / "bed.json").write_text("")
    assert "not valid JSON" in RC.check_bed(bed, key)
    # a run on it says so, naming the cache, moves it aside and builds the bed again
    out = tmp_path / "case"
    p = run_case(out, TINY_BED + ["block_radius=0.15", "block_mass=36", "h=0.5", "t_max=0.005"], mine)
    assert f"the cached bed {bed} is unusable (bed.json is not valid JSON" in p.stderr, p.stderr
    assert "building the settled bed" in p.stdout
    assert (mine / "failed" / key / "bed.json").read_text() == ""
    assert RC.check_bed(bed, key) is None
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["bed"]["reused"] is False and meta["particles"] == tiny.meta["particles"]
    shutil.rmtree(mine)


def test_frictionless_bed_settles_with_its_own_damping_and_criterion(tmp_path):
    """mu_soil=0: alpha_settle and settle_v take the values of
    alpha_settle_frictionless and settle_v_frictionless unless they are given
    (docs/scene.md "Friction 0"), in params.py and in the decks alike (the
    choice is made twice: case_parameters and an if of defaults.lmp). The two
    are not in the key, so the key of every bed with friction is what it was
    before them. One LIGGGHTS run of a deck that only reads defaults.lmp."""
    from rockshed import params as P
    d = P.read_defaults()
    fa, fv = d["alpha_settle_frictionless"]["default"], d["settle_v_frictionless"]["default"]
    cases = {   # arguments: (alpha_settle, settle_v) the bed settles with
        (): (d["alpha_settle"]["default"], d["settle_v"]["default"]),
        ("mu_soil=0",): (fa, fv),
        ("mu_soil=0.0", "mu_slab=0"): (fa, fv),
        ("mu_soil=0", "alpha_settle=0.2"): (0.2, fv),
        ("mu_soil=0", "settle_v=5e-4", "alpha_settle_frictionless=0.05"): (0.05, 5e-4),
        ("mu_soil=0.5", "alpha_settle_frictionless=0.05", "settle_v_frictionless=0.02"):
            (d["alpha_settle"]["default"], d["settle_v"]["default"]),
    }
    deck = tmp_path / "values.lmp"
    deck.write_text("include ${inputs}/defaults.lmp\nprint \"VALUES ${alpha_settle} ${settle_v}\"\n")
    for args, want in cases.items():
        values = P.case_parameters(P.parse_assignments(list(args)))
        assert (values["alpha_settle"], values["settle_v"]) == want, args
        words = [w for a in args for w in ("-var", *a.split("=", 1))]
        p = subprocess.run([str(LMP), "-in", str(deck), "-var", "inputs", str(REPO / "inputs"),
                            "-log", "none", *words], capture_output=True, text=True, timeout=60)
        line = next(s for s in p.stdout.splitlines() if s.startswith("VALUES"))
        assert tuple(float(t) for t in line.split()[1:]) == want, (args, line)
    # the key: the frictionless names are never in it, their values only as
    # alpha_settle and settle_v of a frictionless bed
    base = P.case_parameters(P.parse_assignments([]))
    assert not set(P.FRICTIONLESS.values()) & set(P.bed_parameters(base))
    odd = P.case_parameters(P.parse_assignments(["alpha_settle_frictionless=0.5", "settle_v_frictionless=0.02"]))
    assert P.bed_key(odd, "x") == P.bed_key(base, "x")
    mu0 = P.case_parameters(P.parse_assignments(["mu_soil=0"]))
    mu0_other = P.case_parameters(P.parse_assignments(["mu_soil=0", "alpha_settle_frictionless=0.05"]))
    assert P.bed_key(mu0_other, "x") != P.bed_key(mu0, "x")
    # a frictionless value given with friction is said to do nothing
    _, warnings = P.check_together(odd, P.parse_assignments(["alpha_settle_frictionless=0.5"]))
    assert any("does nothing" in w for w in warnings), warnings


def test_a_frictionless_tiny_bed_settles_within_half_of_settle_tmax(tmp_path):
    """The frictionless protocol end to end on the tiny bed (about 15 s):
    the bed is built with alpha_settle_frictionless and settle_v_frictionless
    (recorded in bed.json) and both settlings end within half of settle_tmax
    (the full bed: 5.2 to 5.4 s and 3.1 to 3.7 s, results-ref/bed-protocol/
    frictionless_settle.txt)."""
    import re
    from rockshed import params as P
    d = P.read_defaults()
    out, cache = tmp_path / "mu0", tmp_path / "beds"
    run_case(out, TINY_BED + ["mu_soil=0", "mu_slab=0", "mu_block=0", "block_radius=0.15", "block_mass=36",
                              "h=0.2", "t_max=0.005", "vtk=0"], cache)
    key = json.loads((out / "metadata.json").read_text())["bed"]["key"]
    bed = json.loads((cache / key / "bed.json").read_text())["parameters"]
    assert bed["alpha_settle"] == d["alpha_settle_frictionless"]["default"]
    assert bed["settle_v"] == d["settle_v_frictionless"]["default"]
    assert not set(P.FRICTIONLESS.values()) & set(bed)
    times = [float(t) for t in re.findall(r"ROCKSHED-SETTLED: step \d+, \d+ steps = ([0-9.eE+-]+) s",
                                           (cache / key / "screen.bed.txt").read_text())]
    assert len(times) == 2 and max(times) < 0.5 * d["settle_tmax"]["default"], times
