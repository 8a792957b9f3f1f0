#!/usr/bin/python3
"""Stand-in for build/liggghts-pfc in the driver tests: the command line
LIGGGHTS takes (-in DECK -var NAME VALUE ... -log FILE -echo none), no
physics. What it does is set by the environment:

  FAKE_MODE     ok (default): bed.lmp writes a settled bed of four spheres,
                drop.lmp ends with ROCKSHED-END and a drop_summary.txt;
                fail: an ERROR line (FAKE_MESSAGE if set) and exit status 1;
                sleep: starts a grandchild in a session of its own (as
                mpirun's daemons may), writes both pids to FAKE_PIDS, sleeps
  FAKE_DELAY    seconds to sleep before a bed is written (ok mode)
  FAKE_STAGE    only this deck (bed or drop) follows FAKE_MODE; the other is ok
  FAKE_SLAB     the slab load bed.lmp reports for the settled bed (default
                54.88 N of a weight of 54.9 N; nan: an unsettled bed)
"""

import os
import subprocess
import sys
import time
from pathlib import Path


def main(argv):
    if "-h" in argv:
        print("Large-scale Atomic/Molecular Massively Parallel Simulator - LIGGGHTS-PUBLIC 3.8.0 (stand-in)")
        return 0
    deck = Path(argv[argv.index("-in") + 1]).stem
    var = {argv[i + 1]: argv[i + 2] for i, a in enumerate(argv) if a == "-var"}
    mode = os.environ.get("FAKE_MODE", "ok")
    if os.environ.get("FAKE_STAGE", deck) != deck:
        mode = "ok"
    print(f"LIGGGHTS (stand-in) {deck}", flush=True)
    if mode == "fail":
        print(os.environ.get("FAKE_MESSAGE") or "ERROR: stand-in failure (fake_liggghts.py)", flush=True)
        return 1
    if mode == "sleep":
        grandchild = subprocess.Popen(["sleep", "120"], start_new_session=True)
        Path(os.environ["FAKE_PIDS"]).write_text(f"{os.getpid()} {grandchild.pid}\n")
        time.sleep(120)
        return 0
    out = Path(var["out"])
    if deck == "bed":
        time.sleep(float(os.environ.get("FAKE_DELAY", "0")))
        rows = [(1, 1, -0.1, -0.1, 0.05, 0.05, 1.4), (2, 1, 0.1, -0.1, 0.05, 0.05, 1.4),
                (3, 1, -0.1, 0.1, 0.05, 0.05, 1.4), (4, 1, 0.1, 0.1, 0.05, 0.05, 1.4)]
        (out / "bed_atoms.txt").write_text(
            "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n4\nITEM: BOX BOUNDS ff ff ff\n"
            "-0.4 0.4\n-0.4 0.4\n0 1\nITEM: ATOMS id type x y z radius mass\n"
            + "".join(" ".join(str(v) for v in r) + "\n" for r in rows))
        (out / "bed_summary.txt").write_text("ROCKSHED-BED: particles 4 mass 5.6 weight 54.9 slab "
                                             f"{os.environ.get('FAKE_SLAB', '54.88')} step 100 dt 1e-05\n")
        (out / "bed.restart").write_bytes(os.urandom(4096))
    else:
        (out / "drop_summary.txt").write_text("dt_s 1e-05\nout_every_steps 10\nreason t_max\n"
                                              "end_time_s 0.001\nend_step 100\n")
        print("ROCKSHED-END", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
