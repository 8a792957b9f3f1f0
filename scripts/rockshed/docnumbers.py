"""Numbers of the docs generated from results-ref/, so that a page never says
what the stored results do not (`rockshed-post docs`, docs/postprocessing.md).

A generated block of a page in docs/ (or README.md) sits between

    <!-- generated from results-ref/SOURCE (KIND): scripts/rockshed-post docs -->
    ...
    <!-- end generated -->

and is rewritten from SOURCE by KIND:

    table2      SOURCE/table2.md of a stored sweep, without its title line
    reference   the key results of a stored case, SOURCE/summary.json and
                provenance.json, in engineering units
    file        SOURCE, a Markdown file, verbatim
    sweeptimes  cases and wall times of every stored sweep under SOURCE
    cases       the headline measures, rest and gauge ratio of every case
                of a stored sweep, SOURCE/summary.csv, with the range and
                mean of the gauge ratio

`rockshed-post docs --check` only compares, and fails on a stale block; the
post-processing tests run it, so a regenerated results-ref/ that is not
carried into the docs fails the tests.
"""

import json
import re
from pathlib import Path

from . import paths
from .errors import InputFileError
from .plotting import fmt
from .sweeptable import read_table

BEGIN = re.compile(r"<!-- generated from results-ref/(?P<src>\S+) \((?P<kind>\w+)\): "
                   r"scripts/rockshed-post docs -->\n")
END = "<!-- end generated -->"


def _table2(src):
    path = src / "table2.md"
    if not path.is_file():
        raise InputFileError(path, "file not found")
    lines = path.read_text().splitlines()
    if lines and lines[0].startswith("# "):
        lines = lines[1:]
    return "\n".join(lines).strip("\n") + "\n"


def _file(src):
    if not src.is_file():
        raise InputFileError(src, "file not found")
    return src.read_text().strip("\n") + "\n"


def _kn(v):
    return "-" if v is None else f"{v / 1e3:.0f} kN"


def _ms(v):
    return "-" if v is None else f"{v * 1e3:.1f} ms"


def _mm(v):
    return "-" if v is None else f"{v * 1e3:.0f} mm"


# The numbers of a stored summary that the reference block computes with.
REFERENCE_NUMBERS = ("dt_s", "static_slab_force_N", "soil_weight_N", "peak_block_acceleration_m_s2",
                     "gravity_m_s2", "energy_input_J", "energy_dissipated_damping_J",
                     "energy_dissipated_friction_J", "wall_time_s")


def _reference(src):
    sj, pj = src / "summary.json", src / "provenance.json"
    for p in (sj, pj):
        if not p.is_file():
            raise InputFileError(p, "file not found")
    from .summary import upgrade
    s, prov = upgrade(json.loads(sj.read_text())), json.loads(pj.read_text())
    for p, d in ((sj, s), (pj, prov)):
        if not isinstance(d, dict):
            raise InputFileError(p, "not a JSON object")
    number = lambda k: isinstance(s.get(k), (int, float)) and not isinstance(s.get(k), bool)  # noqa: E731
    needed = [k for k in REFERENCE_NUMBERS if not number(k)]
    needed += [] if number("rest_time_s" if s.get("came_to_rest") else "end_time_s") else \
        ["rest_time_s" if s.get("came_to_rest") else "end_time_s"]
    if needed:
        raise InputFileError(sj, "not the summary of a finished case: no number for " + ", ".join(needed)
                             + " (store it again with scripts/rockshed-post reference)")
    if s["soil_weight_N"] == 0 or s["gravity_m_s2"] == 0:
        raise InputFileError(sj, "soil_weight_N and gravity_m_s2 must not be 0")
    g = s.get
    rest = (f"at rest at {g('rest_time_s'):.2f} s" if g("came_to_rest") else
            f"not at rest at t_max (ended at {g('end_time_s'):.2f} s)")
    # the residual of the budget: friction alone when the tangential springs
    # are measured (energy_tangential = 1), else friction and those springs
    measured = (s.get("parameters") or {}).get("energy_tangential", 1) == 1
    residual = "friction" if measured else "friction and tangential springs"
    rows = [
        ("command", f"`{prov.get('run_command')}` ({prov.get('liggghts_version')}, {prov.get('np')} rank(s), "
                    f"commit {str(prov.get('run_git_commit'))[:7]})"),
        ("packing", f"seed {fmt(g('seed'))}, {fmt(g('particles'))} spheres"),
        ("time step", f"{g('dt_s'):.3g} s"),
        ("static slab load / soil weight", f"{g('static_slab_force_N') / g('soil_weight_N'):.4f}"),
        ("peak slab load (DEM total)", f"{_kn(g('peak_slab_force_N'))} at {_ms(g('time_of_peak_slab_force_s'))}"),
        ("peak slab load (gauges P3-P7, rings)", _kn(g("peak_slab_force_from_sensors_N"))),
        ("peak contact force on the block", f"{_kn(g('peak_block_force_N'))} at {_ms(g('time_of_peak_block_force_s'))}"),
        ("peak deceleration", f"{g('peak_block_acceleration_m_s2'):.0f} m/s² "
                              f"({g('peak_block_acceleration_m_s2') / g('gravity_m_s2'):.0f} g)"),
        ("penetration at the end of deceleration", f"{_mm(g('penetration_end_of_deceleration_m'))} at "
                                                   f"{_ms(g('time_of_end_of_deceleration_s'))} (by "
                                                   f"{g('end_of_deceleration_by')})"),
        ("impact duration, first contact to the end of deceleration", _ms(g("impact_duration_s"))),
        ("penetration at the first stop", f"{_mm(g('penetration_first_stop_m'))} at "
                                          f"{_ms(g('time_of_first_stop_s'))}"),
        ("rebound after it", _mm(g("rebound_m"))),
        ("largest penetration", _mm(g("max_penetration_m"))),
        ("penetration at the end", f"{_mm(g('final_penetration_m'))}, {rest}"),
        ("block's sink rate at rest", "-" if g("block_sink_rate_at_rest_m_s") is None else
         f"{g('block_sink_rate_at_rest_m_s') * 1e3:.2f} mm/s"),
        ("energy put in", f"{g('energy_input_J') / 1e3:.2f} kJ: {g('energy_dissipated_damping_J') / 1e3:.2f} kJ "
                          f"damping, {g('energy_dissipated_friction_J') / 1e3:.2f} kJ {residual}"),
        ("wall time of the case (with its bed, if it was built)", f"{g('wall_time_s'):.0f} s"),
    ]
    out = ["| quantity | value |", "|---|---|"]
    out += [f"| {k} | {v} |" for k, v in rows]
    return "\n".join(out) + "\n"


def _sweeptimes(src):
    """Cases, finished cases and wall times of every stored sweep under SOURCE
    (results-ref/sweeps), from their sweep.log: case times from the 'done'
    lines, the sweep's from its '# sweep ended after' line."""
    rows = ["| sweep | cases | done | sum of case wall times [s] | sweep wall time [s] |", "|---|---|---|---|---|"]
    for d in sorted(p for p in src.iterdir() if (p / "sweep.log").is_file()):
        log = (d / "sweep.log").read_text().splitlines()
        names = {c.name for c in read_table(d / "table.txt")}
        # a resumed sweep's log holds the runs before: each case of the table
        # counts once, with its last time (a case since dropped not at all)
        last = {}
        for m in (re.match(r"done\s+(\S+) \((\d+) s\)", l) for l in log):
            if m and m.group(1) in names:
                last[m.group(1)] = int(m.group(2))
        ended = [int(m.group(1)) for m in (re.match(r"# sweep ended after (\d+) s", l) for l in log) if m]
        rows.append(f"| {d.name} | {len(names)} | {len(last)} | {sum(last.values())} | "
                    f"{ended[-1] if ended else '-'} |")
    return "\n".join(rows) + "\n"


def _cases(src):
    """One row per case of a stored sweep (SOURCE/summary.csv): the headline
    measures, the first stop, the rest, the peak slab loads and their ratio
    (gauge integral / DEM total), the wall time; then the ratio's range and
    mean over the cases, at the peak and static."""
    from .sweep import read_summary_csv
    _, rows = read_summary_csv(src / "summary.csv")
    num = lambda r, k: r.get(k) if isinstance(r.get(k), (int, float)) and not isinstance(r.get(k), bool) \
        else None  # noqa: E731
    out = ["| case | h [m] | seed | spheres | impact duration (end of deceleration by) | speed then "
           "| penetration at the end of deceleration | first stop after contact | at rest at "
           "| penetration at rest | peak slab load: gauges / DEM total | static: gauges / DEM total "
           "| case wall time |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    peak, static = [], []
    for r in rows:
        if r.get("status") != "done":
            out.append(f"| {r['case']} | {r.get('status')}: {r.get('reason')} |" + " |" * 11)
            continue
        tc = num(r, "time_of_first_contact_s")
        first = num(r, "time_of_first_stop_s")
        fp, fd = num(r, "peak_slab_force_from_sensors_N"), num(r, "peak_slab_force_N")
        sp, sd = num(r, "static_slab_force_from_sensors_N"), num(r, "static_slab_force_N")
        rp = fp / fd if fp is not None and fd else None
        rs = sp / sd if sp is not None and sd else None
        peak += [rp] if rp is not None else []
        static += [rs] if rs is not None else []
        v = num(r, "velocity_end_of_deceleration_m_s")
        rest = f"{num(r, 'rest_time_s'):.2f} s" if r.get("came_to_rest") is True else "not at rest"
        out.append(" | ".join([
            f"| {r['case']}", fmt(num(r, "drop_height_m")), fmt(num(r, "seed")), fmt(num(r, "particles")),
            f"{_ms(num(r, 'impact_duration_s'))} ({r.get('end_of_deceleration_by')})",
            "-" if v is None else f"{-v + 0.0:.2f} m/s down", _mm(num(r, "penetration_end_of_deceleration_m")),
            "-" if first is None or tc is None else (f"{first - tc:.2f} s" if first - tc >= 1
                                                     else _ms(first - tc)), rest,
            _mm(num(r, "final_penetration_m")) if r.get("came_to_rest") is True else "-",
            "-" if rp is None else f"{_kn(fp)} / {_kn(fd)} = {rp:.2f}",
            "-" if rs is None else f"{rs:.3f}",
            "-" if num(r, "wall_time_s") is None else f"{num(r, 'wall_time_s'):.0f} s"]) + " |")
    if peak:
        out += ["", f"Gauge integral / DEM total at the peak over the {len(peak)} cases: {min(peak):.2f} to "
                f"{max(peak):.2f}, mean {sum(peak) / len(peak):.2f}"
                + (f"; static: {min(static):.3f} to {max(static):.3f}." if static else ".")]
    return "\n".join(out) + "\n"


KINDS = {"table2": _table2, "reference": _reference, "file": _file, "sweeptimes": _sweeptimes, "cases": _cases}


def render(text, root=None):
    """(new text, [sources of the blocks that changed]) of a page."""
    root = Path(root) if root else paths.RESULTS_REF_DIR
    out, changed, pos = [], [], 0
    for m in BEGIN.finditer(text):
        if m.start() < pos:
            continue
        end = text.find(END, m.end())
        if end < 0:
            raise ValueError(f"generated block from results-ref/{m['src']} has no '{END}'")
        if m["kind"] not in KINDS:
            raise ValueError(f"generated block from results-ref/{m['src']}: unknown kind '{m['kind']}' "
                             f"(known: {', '.join(KINDS)})")
        body = KINDS[m["kind"]](root / m["src"])
        out.append(text[pos:m.end()])
        out.append(body)
        if text[m.end():end] != body:
            changed.append(m["src"])
        pos = end
    out.append(text[pos:])
    return "".join(out), changed


def pages(repo=None):
    repo = Path(repo) if repo else paths.REPO_ROOT
    return sorted((repo / "docs").glob("*.md")) + [repo / "README.md"]


def update(check=False, repo=None):
    """Rewrite (or, with check, only compare) every page; returns the stale
    blocks as 'page: source' strings."""
    repo = Path(repo) if repo else paths.REPO_ROOT
    stale = []
    for page in pages(repo):
        text = page.read_text()
        new, changed = render(text, repo / "results-ref")
        stale += [f"{page.relative_to(repo)}: results-ref/{c}" for c in changed]
        if changed and not check:
            page.write_text(new)
    return stale
