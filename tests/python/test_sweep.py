"""Sweeps: status, summary table round trip, varied parameters, Table 2, plots."""

import math

import numpy as np
import pytest

import synthetic
from rockshed import sweep, table2
from rockshed.report import write_sweep_outputs

BASE = {"kn": 1e7, "alpha_soil": 0.3, "mu_soil": 0.7}


def case(outdir, name, seed, **params):
    p = dict(BASE, **params)
    p["ks"] = p["kn"] / 2  # tied to kn, as a deck would do
    # Synthetic trends: a stiffer soil or more friction shortens the impact
    # (T ~ kn^-1/2), damping has no effect; packings differ by +-0.5 %.
    T = 0.04 * (p["kn"] / 1e7) ** -0.5 * (1 - 0.1 * (p["mu_soil"] - 0.7)) * (1 + 0.005 * (1 if seed == 2 else -1))
    imp = synthetic.Impact(T=T, rest=0.005, params=p)
    synthetic.make_run(outdir / name, imp, seed=seed, slab_frames=False, sensors=False)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    for seed in (1, 2):
        for kn in (5e6, 1e7, 2e7):
            case(out, f"kn{kn:.0e}_s{seed}", seed, kn=kn)
        for a in (0.2, 0.4):
            case(out, f"alpha{a}_s{seed}", seed, alpha_soil=a)
        case(out, f"mu0.3_s{seed}", seed, mu_soil=0.3)
    synthetic.make_run(out / "crashed", synthetic.Impact(T=0.01, rest=0.001), failed="lost atoms at step 1234",
                       slab_frames=False, sensors=False)
    synthetic.make_run(out / "running", synthetic.Impact(T=0.01, rest=0.001), done=False, slab_frames=False, sensors=False)
    records, trows = write_sweep_outputs(out)
    return out, records, trows


def test_status_of_every_case(swept):
    out, records, _ = swept
    status = {r.name: (r.status, r.reason) for r in records}
    assert len(records) == 14
    assert status["crashed"] == ("failed", "lost atoms at step 1234")
    assert status["running"] == ("incomplete", "no DONE file")
    assert sum(s == "done" for s, _ in status.values()) == 12
    assert (out / "kn1e+07_s1" / "summary.json").is_file()
    assert not (out / "running" / "summary.json").exists()


def test_summary_csv_round_trip(swept):
    out, records, _ = swept
    columns, rows = sweep.table_rows(records)
    rcols, rrows = sweep.read_summary_csv(out / "summary.csv")
    assert rcols == columns
    for c in ("case", "status", "reason", "seed", "param.kn", "param.mu_soil", "max_penetration_m",
              "peak_slab_force_N", "energy_balance_error", "frictionless"):
        assert c in columns
    for a, b in zip(rows, rrows):
        for c in columns:
            va, vb = a.get(c), b.get(c)
            if isinstance(va, float) and not math.isfinite(va):
                va = None
            if va == "":
                va = None
            assert va == vb or (isinstance(va, float) and vb == pytest.approx(va, rel=1e-15)), (c, va, vb)
    crashed = next(r for r in rrows if r["case"] == "crashed")
    assert crashed["status"] == "failed" and crashed["max_penetration_m"] is None


def test_varied_parameters_and_coupling(swept):
    _, records, _ = swept
    assert sweep.varied_parameters(records) == [["alpha_soil"], ["mu_soil"], ["kn", "ks"]]


def test_table2_directions_and_sizes(swept):
    out, _, rows = swept
    got = {(r["parameter"], r["response"]): r for r in rows}
    # no gauges in these synthetic cases: six responses (penetration at the
    # end of deceleration, impact duration, at first stop, at rest,
    # acceleration, slab load)
    keys = [k for k, _ in table2.RESPONSES if k != "peak_slab_force_from_sensors_N"]
    assert keys[:2] == ["penetration_end_of_deceleration_m", "impact_duration_s"]
    expect = {
        "kn": ("down",) * 4 + ("up", "up"),
        "mu_soil": ("down",) * 4 + ("up", "up"),
        # damping has no effect here: the paired differences are exactly 0
        "alpha_soil": ("not resolved",) * 6,
    }
    for p, dirs in expect.items():
        for rkey, d in zip(keys, dirs):
            assert got[(p, rkey)]["direction"] == d, (p, rkey)
            assert got[(p, rkey)]["pairing"] == "paired by seed (2 pairs)"
        assert (p, "peak_slab_force_from_sensors_N") not in got
    # kn takes three values: its direction is the slope's (log kn: 5e6, 1e7, 2e7)
    r = got[("kn", "penetration_end_of_deceleration_m")]
    assert r["decided_by"] == "slope over 3 values (log kn, 2 packings)" and r["slope_axis"] == "log"
    # T ~ kn^-1/2, so the relative change is (kn / 5e6)^-1/2 - 1 in each
    # packing: -29 % and -50 %; its least-squares line over ln kn spans about
    # the end values' -50 %
    assert -0.6 < r["slope_relative_change"] < -0.4
    assert got[("mu_soil", "penetration_end_of_deceleration_m")]["decided_by"].startswith("end values")
    # Penetration ~ v T ~ kn^-1/2 in this synthetic model: x0.5 -> x2 gives 2^-1 - 1 = -50 %.
    r = got[("kn", "penetration_first_stop_m")]
    assert r["relative_change"] == pytest.approx(-0.5, abs=0.03)
    assert -0.7 < r["elasticity"] < -0.3
    assert r["seed_direction"] == "down" and r["comparison"] == "agrees"
    assert got[("alpha_soil", "peak_slab_force_N")]["comparison"] == "not resolved"
    md = (out / "table2.md").read_text()
    assert "↓ down: -" in md and "· not resolved" in md and "Stiffness of the soil (kn" in md
    assert "seed ↓ down: agrees" in md
    assert (out / "table2.csv").read_text().startswith(",".join(table2.FIELDS))


def test_paired_change_and_its_standard_error():
    # y = seed offset + effect: pairing cancels the offsets exactly.
    off = {11: 0.0, 13: 5.0, 17: -3.0, 19: 1.0, 23: 2.0}
    eff = {11: 1.0, 13: 1.2, 17: 0.8, 19: 1.1, 23: 0.9}
    lo = {s: 10 + o for s, o in off.items()}
    hi = {s: 10 + o + eff[s] for s, o in off.items()}
    change, se, df, n, how = table2.change_between(lo, hi)
    # by hand: differences 1.0, 1.2, 0.8, 1.1, 0.9: mean 1.0, squares of the
    # deviations 0 + 0.04 + 0.04 + 0.01 + 0.01 = 0.1, sd = sqrt(0.1 / 4) =
    # 0.158114, SE = sd / sqrt 5 = 0.0707107; t_{0.975,4} = 2.776445, so the
    # 95 % interval is 1.0 +- 0.196324, above 0
    assert change == pytest.approx(1.0) and n == 5 and df == 4 and how == "paired by seed (5 pairs)"
    assert se == pytest.approx(0.0707107, rel=1e-6)
    assert table2.t_quantile(df) * se == pytest.approx(0.196324, rel=1e-5)
    assert table2.direction_of(change, table2.t_quantile(df) * se) == "up"
    # The same values without common seeds: the offsets swamp the effect.
    hi_other = {s + 100: v for s, v in hi.items()}
    change_u, se_u, df_u, n_u, how_u = table2.change_between(lo, hi_other)
    a, b = np.array(list(lo.values())), np.array(list(hi.values()))
    assert change_u == pytest.approx(b.mean() - a.mean()) and n_u == 0 and how_u.startswith("unpaired")
    assert se_u == pytest.approx(math.sqrt(a.var(ddof=1) / 5 + b.var(ddof=1) / 5))
    # Welch-Satterthwaite with equal variances and sizes: 2 (n - 1) = 8
    assert df_u == pytest.approx(8.0, rel=0.05)
    assert table2.direction_of(change_u, table2.t_quantile(df_u) * se_u) == "not resolved"


def test_students_t_not_twice_the_standard_error():
    # by hand: differences 0.6, 2.6, -0.4, 1.6, 1.1: mean 1.1, deviations
    # -0.5, 1.5, -1.5, 0.5, 0, squares 5, sd = sqrt(5 / 4) = 1.118034, SE =
    # 0.5: 2.2 SE, above the old 2 SE but within t_{0.975,4} SE = 1.388 of 0
    d = [0.6, 2.6, -0.4, 1.6, 1.1]
    change, se, df, n, _ = table2.change_between({k: 0.0 for k in range(5)}, dict(enumerate(d)))
    assert (change, se, df) == (pytest.approx(1.1), pytest.approx(0.5), 4)
    assert table2.t_quantile(4) == pytest.approx(2.776445, rel=1e-6)
    assert table2.direction_of(change, table2.t_quantile(df) * se) == "not resolved"
    # three packings: t_{0.975,2} = 4.302653
    assert table2.t_quantile(2) == pytest.approx(4.302653, rel=1e-6)
    assert table2.direction_of(-1.0, 0.99) == "down" and table2.direction_of(-1.0, 1.01) == "not resolved"
    assert table2.direction_of(5.0, float("nan")) == "not resolved"
    change, se, df, n, how = table2.change_between({1: 1.0}, {1: 2.0})
    assert change == 1.0 and math.isnan(se) and math.isnan(df) and "no standard error" in how
    assert math.isnan(table2.t_quantile(df))


def test_slope_over_all_values_per_packing():
    # Relative change exactly linear in x for each packing: y = y0 (1 + b (x - 0.1)),
    # b = -1.0, -0.8, -0.9 on three packings (y0 differ: the packing's own
    # y(x_lo) is its reference). Change over the range 0.4 b: -0.40, -0.32,
    # -0.36; by hand mean -0.36, sd 0.04, SE 0.04 / sqrt 3 = 0.0230940,
    # half-width t_{0.975,2} SE = 4.302653 x 0.0230940 = 0.0993655.
    xs = [0.1, 0.2, 0.3, 0.4, 0.5]
    assert table2.slope_axis(xs) == "linear"
    y0, b = {1: 0.2, 2: 0.25, 3: 0.3}, {1: -1.0, 2: -0.8, 3: -0.9}
    by_x = {x: {s: y0[s] * (1 + b[s] * (x - 0.1)) for s in y0} for x in xs}
    slopes = table2.packing_slopes(by_x, "linear")
    assert slopes == pytest.approx([-0.40, -0.32, -0.36])
    mean, se, hw = table2.mean_interval(slopes)
    assert (mean, se, hw) == (pytest.approx(-0.36), pytest.approx(0.0230940, rel=1e-5),
                              pytest.approx(0.0993655, rel=1e-5))
    assert table2.direction_of(mean, hw) == "down"
    # A stiffness by factors of 2: against ln x, relative change c ln(x / x_lo),
    # over the range c ln 8 = 2.0794415 c.
    ks = [5e6, 1e7, 2e7, 4e7]
    assert table2.slope_axis(ks) == "log" and table2.slope_axis([1, 4, 7, 10]) == "linear"
    by_k = {k: {1: 0.2 * (1 + 0.1 * math.log(k / 5e6)), 2: 0.3 * (1 - 0.1 * math.log(k / 5e6))} for k in ks}
    assert table2.packing_slopes(by_k, "log") == pytest.approx([0.20794415, -0.20794415])
    # opposite slopes: mean 0, not resolved
    m, _, hw = table2.mean_interval(table2.packing_slopes(by_k, "log"))
    assert m == pytest.approx(0.0, abs=1e-12) and table2.direction_of(m, hw) == "not resolved"
    # a packing missing at x_lo or with fewer than three values has no slope
    by_x[0.1].pop(3)
    by_x[0.3].pop(2), by_x[0.4].pop(2), by_x[0.5].pop(2)
    assert table2.packing_slopes(by_x, "linear") == pytest.approx([-0.40])


def test_seed_directions_and_comparison():
    assert table2.seed_direction("alpha_soil", "peak_slab_force_from_sensors_N") == "down"
    assert table2.seed_direction("kn_drop", "final_penetration_m") == "down"
    assert table2.seed_direction("mu_soil", "peak_block_acceleration_m_s2") == "up"
    assert table2.seed_direction("h", "peak_slab_force_N") is None
    assert table2.compare_with_seed("up", "down") == "disagrees"
    assert table2.compare_with_seed("not resolved", "down") == "not resolved"
    assert table2.compare_with_seed("up", None) == "no seed direction"


def test_penetration_at_rest_only_from_cases_that_rested(tmp_path):
    for seed, reason in ((1, "rest"), (2, "rest"), (3, "t_max")):
        for kn in (5e6, 2e7):
            imp = synthetic.Impact(T=0.04 * (kn / 1e7) ** -0.5 * (1 + 0.01 * seed), rest=0.005,
                                   params=dict(BASE, kn=kn, ks=kn / 2))
            synthetic.make_run(tmp_path / f"kn{kn:g}_s{seed}", imp, seed=seed, slab_frames=False, sensors=False,
                               end_reason=reason)
    rows = table2.build(sweep.collect(tmp_path))
    got = {r["response"]: r for r in rows}
    assert got["penetration_first_stop_m"]["n_pairs"] == 3
    assert got["final_penetration_m"]["n_pairs"] == 2


def test_sweep_figures(swept):
    out, _, _ = swept
    for name in ("influence_kn.png", "influence_mu_soil.png", "influence_alpha_soil.png",
                 "peak_force_vs_drop_height.png"):
        assert (out / "figures" / name).read_bytes()[:4] == b"\x89PNG", name


def test_case_that_cannot_be_read_is_an_error_row(tmp_path):
    synthetic.make_run(tmp_path / "ok", synthetic.Impact(T=0.01, rest=0.001), slab_frames=False, sensors=False)
    synthetic.make_run(tmp_path / "broken", synthetic.Impact(T=0.01, rest=0.001), slab_frames=False, sensors=False)
    (tmp_path / "broken" / "raw" / "timeseries.txt").write_text("")
    records = sweep.collect(tmp_path)
    bad = next(r for r in records if r.name == "broken")
    assert bad.status == "error" and "timeseries.txt: empty file" in bad.reason


def test_empty_sweep_folder_is_an_error(tmp_path, capsys):
    from rockshed.cli import main
    assert main(["sweep", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path) in err and "no case folders" in err


WARNED = "kn2e+07_s2"


@pytest.fixture(scope="module")
def warned_sweep(tmp_path_factory):
    """Four cases with gauges and a slab frame, so none warns, but one whose
    drop ended at t_max (a warning)."""
    out = tmp_path_factory.mktemp("warned")
    for seed in (1, 2):
        for kn in (5e6, 2e7):
            name = f"kn{kn:.0e}_s{seed}"
            imp = synthetic.Impact(T=0.04 * (kn / 1e7) ** -0.5, rest=0.005, params=dict(BASE, kn=kn, ks=kn / 2))
            synthetic.make_run(out / name, imp, seed=seed, frame_every=10 ** 6,
                               end_reason="t_max" if name == WARNED else "rest")
    synthetic.make_run(out / "crashed", synthetic.Impact(T=0.01, rest=0.001), failed="lost atoms",
                       slab_frames=False, sensors=False)
    records, trows = write_sweep_outputs(out)
    return out, records, trows


def test_case_warnings_reach_summary_csv(warned_sweep):
    out, records, _ = warned_sweep
    assert [r.name for r in records if sweep.case_warnings(r)] == [WARNED]
    columns, rows = sweep.read_summary_csv(out / "summary.csv")
    assert columns[:6] == ["case", "status", "reason", "n_warnings", "warnings", "seed"]
    got = {r["case"]: r for r in rows}
    assert got[WARNED]["n_warnings"] == 1 and "t_max" in got[WARNED]["warnings"]
    assert got["kn5e+06_s1"]["n_warnings"] == 0 and got["kn5e+06_s1"]["warnings"] is None
    # a case without summary has no count, not zero warnings
    assert got["crashed"]["n_warnings"] is None
    rec = next(r for r in records if r.name == WARNED)
    rec.summary["warnings"].append("second\nline")
    assert sweep.warnings_text(rec).endswith(" | second line")


def test_case_warnings_on_the_sweep_terminal(warned_sweep, capsys):
    from rockshed.cli import main
    out, _, _ = warned_sweep
    assert main(["sweep", str(out)]) == 0
    lines = [l for l in capsys.readouterr().err.splitlines() if "warning" in l]
    assert len(lines) == 1
    assert lines[0].startswith(f"rockshed-post: {WARNED}: 1 warning(s): the drop reached t_max")


def test_case_warnings_under_table2(warned_sweep):
    out, _, trows = warned_sweep
    assert trows and all(r["cases_with_warnings"] == WARNED for r in trows)
    assert f"Cases with warnings (1; texts in summary.csv, column warnings): {WARNED}." in (out / "table2.md").read_text()
    assert (out / "table2.csv").read_text().splitlines()[1].endswith("," + WARNED)


def test_peak_force_plot_draws_every_finished_case(tmp_path, monkeypatch):
    from rockshed import sweep_plots
    # h = 7 is the only height at alpha_soil = 0.5: a group with a single h.
    for name, h, alpha in (("h4", 4.0, 0.3), ("h10", 10.0, 0.3), ("h4_s2", 4.0, 0.3), ("h7", 7.0, 0.5)):
        imp = synthetic.Impact(h=h, T=0.02, rest=0.002, params={"h": h, "alpha_soil": alpha})
        synthetic.make_run(tmp_path / name, imp, seed=2 if name.endswith("s2") else 1,
                           slab_frames=False, sensors=False)
    synthetic.make_run(tmp_path / "crashed", synthetic.Impact(h=7.0, T=0.01, rest=0.001), failed="deck error",
                       slab_frames=False, sensors=False)
    records = sweep.collect(tmp_path)
    expected = sum(1 for r in sweep.done(records) if r.summary.get("drop_height_m") is not None)
    assert expected == 4
    drawn = {}
    real_finish = sweep_plots.finish

    def finish(fig, path, title, caption):
        drawn[path.name] = fig
        return real_finish(fig, path, title, caption)

    monkeypatch.setattr(sweep_plots, "finish", finish)
    sweep_plots.sweep_figures(records, tmp_path / "figures")
    ax = drawn["peak_force_vs_drop_height.png"].axes[0]
    for what in ("block", "slab"):
        lines = [l for l in ax.get_lines() if l.get_label().startswith(f"simulated peak {what} force")]
        assert sum(len(l.get_xdata()) for l in lines) == expected, what
    assert sorted(x for l in ax.get_lines() if "block" in l.get_label() for x in l.get_xdata()) == [4, 4, 7, 10]


@pytest.mark.parametrize("param,sentinel,base,given", [("mu_soil_drop", -1, ("mu_soil", 0.7), 0.3),
                                                        ("kn_drop", 0, ("kn", 1e7), 2e7)])
def test_sentinel_is_tabulated_as_the_value_it_stands_for(tmp_path, param, sentinel, base, given):
    # issue 28, case 2: a sweep of mu_soil_drop -1 (the bed's 0.7) and 0.3 is a
    # fall in friction, headed 0.3 -> 0.7 and compared as such, not "-1 -> 0.3"
    for seed in (1, 2):
        for value in (sentinel, given):
            p = dict(BASE, ks=BASE["kn"] / 2, **{base[0]: base[1], param: value})
            x = base[1] if value == sentinel else value
            T = 0.04 * (1 + 0.1 * (x - base[1]) / base[1]) * (1 + 0.005 * seed)
            synthetic.make_run(tmp_path / f"{param}{value:g}_s{seed}", synthetic.Impact(T=T, rest=0.005, params=p),
                               seed=seed, slab_frames=False, sensors=False)
    records = sweep.collect(tmp_path)
    assert sweep.varied_parameters(records) == [[param]]
    rows = table2.build(records)
    row = next(r for r in rows if r["response"] == "penetration_first_stop_m")
    assert (row["x_min"], row["x_max"]) == tuple(sorted((base[1], given)))
    md = table2.markdown(rows)
    lo, hi = sorted((base[1], given))
    assert f"({param} {lo:g} → {hi:g})" in md
    assert f"{sentinel:g} →" not in md
    cols, trows = sweep.table_rows(records)
    assert sorted({r[f"param.{param}"] for r in trows}) == sorted((base[1], given))


def test_sentinel_everywhere_is_not_a_parameter_of_its_own(tmp_path):
    # mu_soil varies, mu_soil_drop is -1 (the bed's) in every case: one class
    for mu in (0.3, 0.7):
        p = dict(BASE, ks=BASE["kn"] / 2, mu_soil=mu, mu_soil_drop=-1)
        synthetic.make_run(tmp_path / f"mu{mu}", synthetic.Impact(T=0.04 * (1 + mu), rest=0.005, params=p),
                           seed=1, slab_frames=False, sensors=False)
    assert sweep.varied_parameters(sweep.collect(tmp_path)) == [["mu_soil"]]


def test_a_case_of_the_table_that_never_started_is_listed(tmp_path, capsys):
    # issue 28, case 15: reference-sweep and report of a half-finished sweep
    # left out, without a word, a case of the table that never started
    from rockshed.cli import main
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "table.txt").write_text("case kn\nlow 5e6\nhigh 2e7\nnever 4e7\n")
    case(out, "low", 1, kn=5e6)
    case(out, "high", 1, kn=2e7)
    (out / "sweep.log").write_text("# command: sweep.sh t OUTDIR\n")
    records = sweep.collect(out)
    assert [(r.name, r.status) for r in records][-1] == ("never", "not started")
    assert main(["sweep", str(out)]) == 0
    err = capsys.readouterr().err
    assert "rockshed-post: never: not started: no folder: the case of table.txt never started" in err, err
    assert "never,not started," in (out / "summary.csv").read_text()
    dest = tmp_path / "ref"
    assert main(["reference-sweep", str(out), "x", "--dest", str(dest)]) == 0
    err = capsys.readouterr().err
    assert "1 case(s) of" in err and "not done" in err and "never" in err, err
    import json
    assert json.loads((dest / "provenance.json").read_text())["cases_not_done"] == ["never"]


def test_a_varied_choice_groups_the_cases(tmp_path):
    """Issue 28 (unclear): with rolling_model a sweep column, the cases of
    each model are a group of their own in Table 2, never pooled."""
    for model in ("epsd2", "epsd"):
        for seed in (1, 2):
            for kn in (5e6, 2e7):
                p = dict(BASE, kn=kn, ks=kn / 2, rolling_model=model, mu_roll=0.1)
                stiff = 1.0 if model == "epsd2" else 1.5
                imp = synthetic.Impact(T=0.04 * (kn / 1e7) ** -0.5 * stiff * (1 + 0.005 * seed), rest=0.005,
                                       params=p)
                synthetic.make_run(tmp_path / f"{model}_kn{kn:g}_s{seed}", imp, seed=seed, slab_frames=False,
                                   sensors=False)
    records = sweep.collect(tmp_path)
    assert sweep.varied_choices(records) == ["rolling_model"]
    rows = [r for r in table2.build(records) if r["response"] == "peak_slab_force_N"]
    assert sorted(r["group"] for r in rows) == ["rolling_model = epsd", "rolling_model = epsd2"], rows
    assert all(r["parameter"] == "kn" and r["n_pairs"] == 2 for r in rows), rows


def test_stored_tables_are_those_of_their_summary_csv(tmp_path):
    """results-ref/sweeps/*/table2.md and .csv are what `rockshed-post
    table2` makes of the summary.csv beside them (a Table 2 changed without
    regenerating the stored ones fails here)."""
    from rockshed import cli, paths
    dirs = sorted(d for d in (paths.RESULTS_REF_DIR / "sweeps").iterdir() if (d / "summary.csv").is_file())
    assert len(dirs) >= 7
    for d in dirs:
        out = tmp_path / d.name
        assert cli.main(["table2", str(d / "summary.csv"), "--out", str(out)]) == 0
        for name in ("table2.md", "table2.csv"):
            assert (out / name).read_text() == (d / name).read_text(), (d.name, name)
