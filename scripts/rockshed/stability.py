"""Stability table of a sweep of extreme cases (tests/benchmarks/extremes,
docs/speed-accuracy.md "Stability"): for every case what it was given, how
it ended (finished, refused, stopped with which diagnosis) and, when it ran,
whether its energy budget closed and its numbers are finite."""

import csv
import math
from pathlib import Path

from .plotting import fmt
from .sweep import collect
from .sweeptable import read_table

COLUMNS = ("case", "arguments", "outcome", "diagnosis", "particles", "dt_over_critical", "end",
           "peak_slab_force_N", "max_penetration_m", "energy_balance_error", "energy_balance_definition",
           "energy_residual_drawdown_rel", "energy_balance_ok", "all_finite", "wall_time_drop_s")


def _finite(summary):
    return all(math.isfinite(v) for v in summary.values() if isinstance(v, float))


def stability_rows(outdir):
    outdir = Path(outdir)
    table = outdir / "table.txt"
    args = {c.name: " ".join(c.arguments()) for c in read_table(table)} if table.is_file() else {}
    rows = []
    for r in collect(outdir):
        if r.name not in args and args:
            continue  # not a case of this table (e.g. the bed cache)
        row = {"case": r.name, "arguments": args.get(r.name, "")}
        if r.status == "done":
            s, meta = r.summary, r.metadata or {}
            ok = bool(s.get("energy_balance_ok")) and _finite(s)
            row.update(outcome="ran, budget closes" if ok else "ran, BUDGET DOES NOT CLOSE",
                       diagnosis="; ".join(s.get("warnings", [])),
                       particles=s.get("particles"),
                       dt_over_critical=(meta["dt_s"] / meta["dt_critical_s"]
                                         if meta.get("dt_critical_s") else None),
                       end=(meta.get("end") or {}).get("reason"),
                       peak_slab_force_N=s.get("peak_slab_force_N"),
                       max_penetration_m=s.get("max_penetration_m"),
                       energy_balance_error=s.get("energy_balance_error"),
                       energy_balance_definition=s.get("energy_balance_definition"),
                       energy_residual_drawdown_rel=s.get("energy_residual_drawdown_rel"),
                       energy_balance_ok=s.get("energy_balance_ok"),
                       all_finite=_finite(s),
                       wall_time_drop_s=meta.get("wall_time_drop_s"))
        else:
            # the reason, without the log lines run_case.sh appends to it
            reason = r.reason.splitlines()[0].split(" --- last lines of")[0] if r.reason else ""
            refused = "must be" in reason or "refused" in reason or "stable limit" in reason
            row.update(outcome="refused" if refused else ("stopped" if r.status == "failed" else r.status),
                       diagnosis=reason)
        rows.append(row)
    return rows


def _fmt(v):
    return "" if v is None else fmt(v)


def write_outputs(outdir):
    outdir = Path(outdir)
    rows = stability_rows(outdir)
    with open(outdir / "stability.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r.get(k)) for k in COLUMNS})
    shown = ("case", "arguments", "outcome", "particles", "dt_over_critical", "end", "peak_slab_force_N",
             "max_penetration_m", "energy_balance_error", "energy_residual_drawdown_rel", "diagnosis")
    lines = ["| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(k)).replace("|", "/") for k in shown) + " |")
    (outdir / "stability.md").write_text("\n".join(lines) + "\n")
    return rows, [outdir / "stability.csv", outdir / "stability.md"]
