"""rockshed-post: the command line of the post-processing (docs/postprocessing.md).

Exit status: 0 success, 1 a comparison outside tolerance, 2 unusable input
(reported in one line naming the file and the problem).
"""

import argparse
import json
import re
import shutil
import sys
from pathlib import Path

from . import compare as compare_mod
from . import experiments, paths
from .energy import DEFAULT_TOLERANCE
from .errors import InputFileError
from .summary import software_versions, summarize


def _experiments_dir(args):
    return None if args.no_experiments else Path(args.experiments)


def _add_figure_options(p):
    p.add_argument("--experiments", default=str(paths.EXPERIMENTS_DIR),
                   help="folder of experimental CSV series to overlay (default: results-ref/experiments)")
    p.add_argument("--no-experiments", action="store_true", help="overlay no experimental series")
    p.add_argument("--me-kpa", type=_positive, nargs="+", default=[],
                   help="plate modulus M_E [kPa] values for the Labiouse et al. (1996) curves")


def _warn(summary):
    for w in summary.get("warnings", []):
        print(f"rockshed-post: warning: {w}", file=sys.stderr)


def cmd_summarize(args):
    summary, _ = summarize(args.rundir, args.energy_tol)
    _warn(summary)
    print(Path(args.rundir) / "summary.json")
    return 0


def cmd_figures(args):
    from .analysis import analyze
    from .figures import make_figures
    from .readers import load_run
    analysis = analyze(load_run(args.rundir), args.energy_tol)
    for p in make_figures(analysis, _experiments_dir(args), args.me_kpa):
        print(p)
    return 0


def cmd_run(args):
    from .figures import make_figures
    summary, analysis = summarize(args.rundir, args.energy_tol)
    _warn(summary)
    print(Path(args.rundir) / "summary.json")
    for p in make_figures(analysis, _experiments_dir(args), args.me_kpa):
        print(p)
    return cmd_vtk(args)


def cmd_vtk(args):
    from .vtkfiles import write_paraview_files
    written = write_paraview_files(args.rundir, paths.PACKAGE_DIR / "render_paraview.py")
    for p in written:
        print(p)
    if not written:
        print(f"rockshed-post: {args.rundir}: no VTK snapshots (vtk=0): no ParaView files", file=sys.stderr)
    return 0


def cmd_sweep(args):
    from .report import write_sweep_outputs
    from .sweep import case_warnings, warnings_text
    records, _ = write_sweep_outputs(args.outdir, args.me_kpa, args.recompute)
    counts = {}
    for r in records:
        counts[r.status] = counts.get(r.status, 0) + 1
        if r.status != "done":
            print(f"rockshed-post: {r.name}: {r.status}: {r.reason}", file=sys.stderr)
        elif case_warnings(r):
            # A finished case's warnings were printed once, by its own run, long scrolled away.
            print(f"rockshed-post: {r.name}: {len(case_warnings(r))} warning(s): {warnings_text(r)}",
                  file=sys.stderr)
    print(f"{len(records)} cases ({', '.join(f'{v} {k}' for k, v in sorted(counts.items()))}); "
          f"wrote {Path(args.outdir) / 'summary.csv'}, table2.csv, table2.md, figures/")
    return 0


def cmd_table2(args):
    """Table 2 made again from a stored summary.csv (no case folders needed)."""
    from . import table2
    from .sweep import records_from_csv
    src = Path(args.summary_csv)
    records = records_from_csv(src)
    out = Path(args.out) if args.out else src.parent
    _destination_folder(out)
    rows = table2.build(records)
    table2.write_csv(out / "table2.csv", rows)
    (out / "table2.md").write_text("# Table 2 (generated)\n\n" + table2.markdown(rows))
    print(out / "table2.md")
    print(out / "table2.csv")
    return 0


def cmd_rest(args):
    from . import rest
    results = [rest.rest_times(d) for d in args.rundirs]
    text = rest.markdown(results)
    if args.out:
        Path(args.out).write_text(text)
        print(args.out)
    else:
        print(text, end="")
    return 0


def cmd_report(args):
    from .report import is_run_folder, run_report, sweep_report
    d = Path(args.dir)
    if not d.is_dir():
        raise InputFileError(d, "not a directory")
    if is_run_folder(d):
        out = run_report(d, _experiments_dir(args), args.me_kpa, args.refresh, args.html)
    else:
        out = sweep_report(d, args.me_kpa, args.refresh, args.html, _experiments_dir(args))
    for p in out:
        print(p)
    return 0


def cmd_compare(args):
    sp, rp, checks = compare_mod.compare(args.summary, args.reference)
    print(compare_mod.format_report(sp, rp, checks, args.all))
    return 0 if all(c.ok for c in checks) else 1


def cmd_check_experiments(args):
    d = Path(args.dir)
    files = experiments.csv_files(d)
    if not files:
        print(f"{d}: nothing checked: no *.csv file there (format: results-ref/experiments/README.md)")
        return 0
    bad = 0
    for f in files:
        try:
            series = experiments.read_experiments(f)
        except InputFileError as e:
            print(f"rockshed-post: error: {e}", file=sys.stderr)
            bad += 1
            continue
        print(f"{f}: ok, {len(series)} series: " + ", ".join(f"{s.test_id}/{s.quantity}/{s.kind}" for s in series))
    return 2 if bad else 0


def cmd_reference(args):
    """Store a run's summary as a regression reference with its provenance."""
    from .readers import run_status
    rundir = Path(args.rundir)
    if not rundir.is_dir():
        raise InputFileError(rundir, "not a directory")
    # a reference is a finished case: one that holds FAILED or no DONE would
    # make every later comparison against numbers of a case cut short
    status, reason = run_status(rundir)
    if status != "done":
        raise InputFileError(rundir, f"not a finished case ({status}: {reason}); a reference must hold DONE "
                             "and no FAILED: run the case to its end first")
    src = rundir / "summary.json"
    if not src.is_file():
        summarize(rundir, args.energy_tol)
    dest = Path(args.dest) if args.dest else paths.RESULTS_REF_DIR / args.name
    _destination_folder(dest)
    (dest / "summary.json").write_text(_portable(src.read_text(), rundir, "RUNDIR"))
    summary = json.loads(src.read_text())
    # a drop keeps its provenance in metadata.json; a plate test
    # (scripts/run_platetest.sh) writes it into its summary.json itself
    drop = (rundir / "metadata.json").is_file()
    meta = json.loads((rundir / "metadata.json").read_text()) if drop else summary
    prov = {
        "run_command": meta.get("command"),
        "run_git_commit": meta.get("git_commit"),
        "liggghts_version": meta.get("liggghts_version"),
        "np": meta.get("np"),
        "postprocessing_command": f"scripts/rockshed-post summarize {rundir.name}" if drop else None,
        "postprocessing_git_commit": paths.git_commit(),
        "postprocessing_versions": software_versions(),
        "case": summary.get("case"),
        "parameters": summary.get("parameters"),
    }
    (dest / "provenance.json").write_text(_portable(json.dumps(prov, indent=2) + "\n", rundir, "RUNDIR"))
    if not drop:
        # a plate test is small: its held levels (the curve's data) and its
        # load-settlement figure go with it
        for rel in ("raw/platetest_levels.txt", "figures/load_settlement.png"):
            if (rundir / rel).is_file():
                (dest / rel).parent.mkdir(exist_ok=True)
                shutil.copyfile(rundir / rel, dest / rel)
    print(dest)
    return 0


def cmd_docs(args):
    """Rewrite (or check) the docs' blocks generated from results-ref/."""
    from . import docnumbers
    try:
        stale = docnumbers.update(check=args.check)
    except ValueError as e:
        print(f"rockshed-post: error: {e}", file=sys.stderr)
        return 2
    for s in stale:
        print(f"{'stale' if args.check else 'updated'}: {s}")
    if args.check and stale:
        print("rockshed-post: the docs are not those of results-ref/: run scripts/rockshed-post docs",
              file=sys.stderr)
        return 1
    return 0


def cmd_speed_accuracy(args):
    from .speed_accuracy import write_outputs
    _, notes, written = write_outputs(args.outdir, stored=args.stored)
    for n in notes:
        print(f"rockshed-post: not used: {n}", file=sys.stderr)
    for p in written:
        print(p)
    return 0


def cmd_sink_step(args):
    from .sink_step import write_outputs
    for p in write_outputs(args.outdir):
        print(p)
    return 0


def _study(name, make):
    """A study table's command: the path MAKE() returns, or its error in
    one line (exit 2)."""
    try:
        print(make())
    except (OSError, ValueError, KeyError) as e:
        print(f"rockshed-post {name}: {e}", file=sys.stderr)
        return 2
    return 0


def cmd_rolling(args):
    from .rolling import study
    return _study("rolling", lambda: study(args.sweepdir, args.calibration, args.out))


def cmd_soils(args):
    from .soil_study import study
    return _study("soils", lambda: study(args.sweepdir, args.plates, args.out))


def cmd_shapes(args):
    from .shape_study import study
    return _study("shapes", lambda: study(args.sweepdir, args.out))


def cmd_stability(args):
    from .stability import write_outputs
    rows, written = write_outputs(args.outdir)
    for r in rows:
        print(f"{r['case']}: {r['outcome']}" + (f": {r['diagnosis']}" if r.get("diagnosis") else ""))
    for p in written:
        print(p)
    return 0


def cmd_sweep_cases(args):
    """Print the cases of a sweep table for scripts/sweep.sh: one line each,
    the case name, a tab, then its NAME=VALUE arguments separated by spaces.
    With --status OUTDIR: the name, its status in OUTDIR (todo, done, or
    changed: done with other parameters than the row's) and the detail,
    separated by tabs."""
    from .sweeptable import case_status, read_table, select_cases, table_changes
    if args.changes_from is not None:
        for line in table_changes(read_table(args.changes_from), read_table(args.table)):
            print(line)
        return 0
    for case in select_cases(args.table, args.index):
        if args.status is None:
            print(case.name + "\t" + " ".join(case.arguments()))
        else:
            status, detail = case_status(args.status, case, args.extra)
            print(f"{case.name}\t{status}\t{detail}")
    return 0


def _destination_folder(dest):
    """DEST made a folder (with its parents), or InputFileError naming it."""
    if dest.exists() and not dest.is_dir():
        raise InputFileError(dest, "exists and is not a folder (--dest must name a folder, new or one to "
                             "update); nothing was written")
    try:
        dest.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputFileError(dest, f"cannot create the folder ({e.strerror})") from None


def _portable(text, folder, name):
    """Text of a stored result without the paths of the machine it ran on:
    the repository's own paths relative to its root, the run or sweep folder
    as NAME (results-ref/ is read on other machines, and no doc names a
    folder of this one)."""
    text = text.replace(str(Path(folder).resolve()), name)
    text = text.replace(str(Path(folder)), name)
    text = text.replace(str(paths.REPO_ROOT) + "/", "")
    # a checkout elsewhere (another clone or worktree ran it): its own paths
    return re.sub(r"(?<![\w.])/[^\s\"']*?/(?=(?:scripts|inputs|tests|build)/)", "", text)


def cmd_reference_sweep(args):
    """Store a finished sweep's tables as results-ref/sweeps/NAME with the
    command, commit, versions and wall times that made them."""
    outdir = Path(args.outdir)
    for name in ("summary.csv", "table.txt", "sweep.log"):
        if not (outdir / name).is_file():
            raise InputFileError(outdir / name, "missing: is this a folder written by scripts/sweep.sh?")
    dest = Path(args.dest) if args.dest else paths.RESULTS_REF_DIR / "sweeps" / args.name
    _destination_folder(dest)
    for name in ("summary.csv", "table.txt", "table2.md", "table2.csv", "sweep.log"):
        if (outdir / name).is_file():
            (dest / name).write_text(_portable((outdir / name).read_text(), outdir, "OUTDIR"))
    cases = {}
    for meta_path in sorted(outdir.glob("*/metadata.json")):
        meta = json.loads(meta_path.read_text())
        cases[meta_path.parent.name] = {
            "command": meta.get("command"), "git_commit": meta.get("git_commit"),
            "liggghts_version": meta.get("liggghts_version"), "np": meta.get("np"),
            "wall_time_s": meta.get("wall_time_s"), "done": (meta_path.parent / "DONE").exists()}
    from .sweeptable import read_table
    # a case of the table that is not done (never started, failed, cut short)
    # is said and recorded, not left out without a word
    not_done = [c.name for c in read_table(outdir / "table.txt") if not (outdir / c.name / "DONE").is_file()]
    if not_done:
        print(f"rockshed-post: warning: {len(not_done)} case(s) of {outdir / 'table.txt'} not done (recorded in "
              f"provenance.json, cases_not_done): {' '.join(not_done)}", file=sys.stderr)
    log = (outdir / "sweep.log").read_text().splitlines()
    prov = {
        "cases_not_done": not_done,
        "sweep_command": next((l[len("# command: "):] for l in log if l.startswith("# command: ")), None),
        "sweep_git_commit": next((l[len("# commit: "):] for l in log if l.startswith("# commit: ")), None),
        "postprocessing_git_commit": paths.git_commit(),
        "postprocessing_versions": software_versions(),
        "cases": cases,
    }
    (dest / "provenance.json").write_text(_portable(json.dumps(prov, indent=2) + "\n", outdir, "OUTDIR"))
    print(dest)
    return 0


def cmd_labiouse(args):
    from . import labiouse
    written, unmatched = labiouse.run(args.sweepdir, args.platetest, args.out, args.modulus, args.plate_diameter,
                                      args.plate_bed_p)
    if unmatched:
        print(f"rockshed-post: warning: {len(unmatched)} case(s) left out, no plate test of their bed: "
              f"{' '.join(unmatched)}", file=sys.stderr)
    for p in written:
        print(p)
    return 0


def _positive(text):
    """A finite number > 0 (--me-kpa)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"'{text}': must be a finite number > 0")
    return v


def _tolerance(text):
    """--energy-tol: a finite number in (0, 1]."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not (0 < v <= 1):
        raise argparse.ArgumentTypeError(f"'{text}': the tolerance must be a number in (0, 1] "
                                         "(a fraction of the energy put in)")
    return v


EPILOG = """Examples:
  scripts/rockshed-post run runs/reference           # summary.json and figures/ of a case (seconds)
  scripts/rockshed-post sweep runs/validation        # summary.csv, Table 2, plots of a sweep
  scripts/rockshed-post report runs/validation --html
  scripts/rockshed-post compare runs/reference results-ref/h10-reference
  scripts/rockshed-post SUBCOMMAND --help            # the options of one subcommand

Every subcommand takes seconds (a sweep's: a few seconds per case without a
summary.json). Results go to stdout, errors and warnings to stderr.
Exit status: 0 success, 1 a comparison outside tolerance, 2 unusable input.
Definitions: docs/postprocessing.md."""


def build_parser():
    ap = argparse.ArgumentParser(prog="rockshed-post", description=__doc__.splitlines()[0],
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="SUBCOMMAND")

    def energy_opt(p):
        p.add_argument("--energy-tol", type=_tolerance, default=DEFAULT_TOLERANCE,
                       help="relative energy-balance tolerance, in (0, 1] (default %(default)s)")

    p = sub.add_parser("summarize", help="write RUNDIR/summary.json")
    p.add_argument("rundir")
    energy_opt(p)
    p.set_defaults(func=cmd_summarize)

    p = sub.add_parser("figures", help="write RUNDIR/figures/*.png")
    p.add_argument("rundir")
    energy_opt(p)
    _add_figure_options(p)
    p.set_defaults(func=cmd_figures)

    p = sub.add_parser("run", help="summarize and figures (called at the end of scripts/run_case.sh)")
    p.add_argument("rundir")
    energy_opt(p)
    _add_figure_options(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("vtk", help="RUNDIR/raw/vtk/particles.pvd, contacts.pvd, XML files, walls "
                       "(docs/paraview.md)")
    p.add_argument("rundir")
    p.set_defaults(func=cmd_vtk)

    p = sub.add_parser("sweep", help="OUTDIR/summary.csv, table2.csv/.md, figures/ from case folders")
    p.add_argument("outdir")
    p.add_argument("--me-kpa", type=_positive, nargs="+", default=[], help="plate modulus M_E [kPa] values")
    p.add_argument("--recompute", action="store_true", help="recompute summary.json of every finished case")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("rest", help="when each run would have been at rest: the block alone, and with the soil's "
                       "kinetic energy below each rest_ke_soil (docs/scene.md 'End of the drop')")
    p.add_argument("rundirs", nargs="+", help="run folders (run with a small rest_ke_soil to see every threshold)")
    p.add_argument("--out", help="write the Markdown table here instead of stdout")
    p.set_defaults(func=cmd_rest)
    p = sub.add_parser("table2", help="table2.csv/.md again from a stored summary.csv (results-ref/sweeps/NAME/)")
    p.add_argument("summary_csv", help="a sweep's summary.csv")
    p.add_argument("--out", help="folder of table2.csv and table2.md (default: the CSV's folder)")
    p.set_defaults(func=cmd_table2)
    p = sub.add_parser("report", help="DIR/report.md (and .html) of a run folder or a sweep folder")
    p.add_argument("dir")
    p.add_argument("--html", action="store_true", help="also write report.html")
    p.add_argument("--refresh", action="store_true", help="recompute summaries and figures first")
    _add_figure_options(p)
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("compare", help="compare a summary.json with a reference summary")
    p.add_argument("summary", help="summary.json or a run folder")
    p.add_argument("reference", help="reference summary.json or its folder, e.g. "
                   "results-ref/h10-reference (found from any folder)")
    p.add_argument("--all", action="store_true", help="list every key, not only those outside tolerance")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("check-experiments", help="validate experimental CSV files (a folder or one file)")
    p.add_argument("dir", nargs="?", default=str(paths.EXPERIMENTS_DIR),
                   help="a folder of *.csv files or one CSV file (default: results-ref/experiments)")
    p.set_defaults(func=cmd_check_experiments)

    p = sub.add_parser("reference-sweep",
                       help="store a sweep's tables as results-ref/sweeps/NAME with provenance")
    p.add_argument("outdir")
    p.add_argument("name")
    p.add_argument("--dest", help="folder to write instead of results-ref/sweeps/NAME")
    p.set_defaults(func=cmd_reference_sweep)

    p = sub.add_parser("speed-accuracy", help="cost and error table and plot of the speed/accuracy "
                       "benchmark folder OUTDIR (tests/benchmarks/speed_accuracy)")
    p.add_argument("outdir")
    p.add_argument("--stored", action="store_true", help="OUTDIR is a stored benchmark (results-ref/speed-accuracy): "
                   "its cases from speed_accuracy.json and summary.csv, no case folders")
    p.set_defaults(func=cmd_speed_accuracy)

    p = sub.add_parser("sink-step", help="paired differences and cost of the sink's step benchmark "
                       "folder OUTDIR (tests/benchmarks/sink_step)")
    p.add_argument("outdir")
    p.set_defaults(func=cmd_sink_step)

    p = sub.add_parser("stability", help="stability table (outcome, diagnosis, energy budget) of a "
                       "sweep of extreme cases OUTDIR (tests/benchmarks/extremes)")
    p.add_argument("outdir")
    p.set_defaults(func=cmd_stability)

    p = sub.add_parser("sweep-cases", help="list the cases of a sweep table (read by scripts/sweep.sh)")
    p.add_argument("table")
    p.add_argument("--status", metavar="OUTDIR",
                   help="print each case's status in the sweep folder OUTDIR (todo, done, changed)")
    p.add_argument("--index", type=int, help="only case number INDEX (1-based)")
    p.add_argument("--extra", nargs="*", default=[], metavar="NAME=VALUE",
                   help="words the sweep adds to every row (np=N), compared too")
    p.add_argument("--changes-from", metavar="OLD",
                   help="print what differs from the table OLD (a sweep's snapshot), by case name")
    p.set_defaults(func=cmd_sweep_cases)

    p = sub.add_parser("rolling", help="table and penetration figure of the rolling-resistance sweep "
                       "(inputs/sweeps/rolling.txt)")
    p.add_argument("sweepdir")
    p.add_argument("--calibration", default=None, help="folder of scripts/run_calibrations.sh over "
                   "inputs/calibration/cushion.txt (friction angles, E)")
    p.add_argument("--out", default=None, help="where rolling.md/.csv/_penetration.png go (default SWEEPDIR)")
    p.set_defaults(func=cmd_rolling)

    p = sub.add_parser("soils", help="table of the soils side by side (inputs/sweeps/gravel.txt, "
                       "gravel_candidates.txt) and the tests of docs/scene.md \"Soils\"")
    p.add_argument("sweepdir")
    p.add_argument("--plates", default=None, help="folder of plate tests (scripts/run_platetest.sh) of the "
                   "sweep's beds: each case against Labiouse et al. (1996) with its own bed's M_E1")
    p.add_argument("--out", default=None, help="where soils.md/.csv go (default SWEEPDIR)")
    p.set_defaults(func=cmd_soils)

    p = sub.add_parser("shapes", help="table and figure of the block-shape sweep (inputs/sweeps/shapes.txt): "
                       "sphere and cube, face, edge and corner first, by impact angle")
    p.add_argument("sweepdir")
    p.add_argument("--out", default=None, help="where shapes.md/.csv/_penetration.png go (default SWEEPDIR)")
    p.set_defaults(func=cmd_shapes)

    p = sub.add_parser("labiouse", help="every drop of a sweep against Labiouse et al. (1996) with the "
                       "plate modulus of its own bed (docs/validation.md)")
    p.add_argument("sweepdir", help="a sweep folder with summary.csv (inputs/sweeps/labiouse.txt), or its "
                   "stored copy results-ref/sweeps/labiouse")
    p.add_argument("--platetest", required=True, metavar="DIR",
                   help="a folder of scripts/run_platetest.sh OUTDIRs (or their stored copies) on the sweep's beds")
    p.add_argument("--modulus", choices=("ME1", "ME2"), default="ME1",
                   help="the plate modulus the formula takes: first (ME1, default) or second loading")
    p.add_argument("--plate-diameter", type=_positive, default=0.3, metavar="M",
                   help="the plate tests used, by plate diameter in m (default 0.3, the standard's)")
    p.add_argument("--plate-bed-p", type=float, default=0.0, metavar="PA",
                   help="the plate tests used, by the stress they were pressed in at first (plate_bed_p; "
                   "default 0, the command's default test)")
    p.add_argument("--out", default=None, help="where labiouse.md/.csv/.png go (default SWEEPDIR/validation)")
    p.set_defaults(func=cmd_labiouse)

    p = sub.add_parser("docs", help="rewrite the docs' numbers generated from results-ref/ "
                       "(blocks marked '<!-- generated from results-ref/...')")
    p.add_argument("--check", action="store_true", help="only compare; exit 1 if a block is stale")
    p.set_defaults(func=cmd_docs)

    p = sub.add_parser("reference", help="store RUNDIR's summary as results-ref/NAME with provenance")
    p.add_argument("rundir")
    p.add_argument("name")
    p.add_argument("--dest", help="folder to write instead of results-ref/NAME")
    energy_opt(p)
    p.set_defaults(func=cmd_reference)
    return ap


def main(argv=None):
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv in (["help"], []):
        # the usual words for "what can this do?": the help, not an error
        parser.print_help()
        return 0 if argv else 2
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except InputFileError as e:
        print(f"rockshed-post: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        # a full disk, a read-only or vanished folder: said as such, in one line
        where = f"{e.filename}: " if e.filename else ""
        print(f"rockshed-post: error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except UnicodeDecodeError as e:
        print(f"rockshed-post: error: a file is not UTF-8 text (byte 0x{e.object[e.start]:02x} at "
              f"offset {e.start})", file=sys.stderr)
        return 2
