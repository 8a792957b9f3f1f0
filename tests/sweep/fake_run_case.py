#!/usr/bin/python3
"""Stand-in for scripts/run_case.sh in the sweep machinery tests: same
command line and status files, no LIGGGHTS. It writes a synthetic run folder
(tests/python/synthetic.py) whose impact depends on h.

  fake_run_case.py --check NAME=VALUE ...   refuses names outside KNOWN
  fake_run_case.py OUTDIR NAME=VALUE ...    sleeps `sleep` s, fails if fail=1;
                                            fail=2, 3: as on a full disk (an empty FAILED)

It writes OUTDIR/interval.txt (start and end, seconds since the epoch), from
which the tests tell whether cases ran at the same time."""

import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import synthetic  # noqa: E402

# render: sweep_case.sh passes render=0 (no ParaView pictures) unless the table sets it
KNOWN = {"h", "kn", "mu_soil", "alpha_soil", "seed", "np", "sleep", "fail", "render"}


def parse(words):
    values = {}
    for w in words:
        name, _, text = w.partition("=")
        if name not in KNOWN:
            sys.exit("unknown parameter '%s' (known: %s)" % (name, " ".join(sorted(KNOWN))))
        try:
            values[name] = float(text)
        except ValueError:
            sys.exit("parameter '%s': '%s' is not a number" % (name, text))
    return values


def main():
    if sys.argv[1] == "--check":
        parse(sys.argv[2:])
        return 0
    outdir, values = sys.argv[1], parse(sys.argv[2:])
    start = time.time()
    time.sleep(values.get("sleep", 0.0))
    with open(os.path.join(outdir, "interval.txt"), "w") as out:
        out.write("%.6f %.6f\n" % (start, time.time()))
    if values.get("fail") == 1:
        with open(os.path.join(outdir, "FAILED"), "w") as out:
            out.write("deliberate failure (fail=1)\n")
        return 1
    if values.get("fail") in (2, 3):
        # a full disk: FAILED created but empty; with fail=2 run_case.sh's
        # words still reached run_case.log, with fail=3 nothing did
        open(os.path.join(outdir, "FAILED"), "w").close()
        if values.get("fail") == 2:
            print(f"run_case.sh: FAILED: No space left on device ({outdir}/raw/timeseries.txt) while running "
                  "the drop", file=sys.stderr)
            print(f"run_case.sh: could not write {outdir}/FAILED: No space left on device", file=sys.stderr)
        return 1
    params = {k: v for k, v in values.items() if k not in ("sleep", "fail", "np")}
    synthetic.make_run(outdir, synthetic.Impact(h=values.get("h", 10.0), params=params),
                       seed=int(values.get("seed", 1)), done=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
