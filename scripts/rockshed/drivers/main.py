"""rockshed-run COMMAND [ARGS]: the drivers behind the shell commands.

  case ARGS           scripts/run_case.sh ARGS
  calibration ARGS    scripts/run_calibration.sh ARGS
  calibrations ARGS   scripts/run_calibrations.sh ARGS
  platetest ARGS      scripts/run_platetest.sh ARGS
  sweep ARGS          scripts/sweep.sh ARGS
  sweep-case ARGS     scripts/sweep_case.sh ARGS
  study ARGS          scripts/run_study.sh ARGS
  render ARGS         scripts/render_case.sh ARGS
  fit-calibration ARGS  the fit of a finished triaxial test (rockshed.calibration)
  block-shape ARGS    a block's body file, or its first-touch height (rockshed.block_shapes;
                      inputs/drop.lmp runs 'block-shape touch')

Each takes --help. Exit statuses are those of the shell commands.
"""

import importlib
import sys

COMMANDS = {  # command -> (module, function)
    "case": ("rockshed.drivers.case", "main"),
    "calibration": ("rockshed.drivers.calibration", "main_one"),
    "calibrations": ("rockshed.drivers.calibration", "main_table"),
    "platetest": ("rockshed.drivers.platetest", "main"),
    "sweep": ("rockshed.drivers.sweep", "main_sweep"),
    "sweep-case": ("rockshed.drivers.sweep", "main_case"),
    "study": ("rockshed.drivers.sweep", "main_study"),
    "render": ("rockshed.drivers.render", "main"),
    "fit-calibration": ("rockshed.calibration", "main"),
    "block-shape": ("rockshed.block_shapes", "main"),
}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] in (["-h"], ["--help"], ["help"]):
        sys.stdout.write(__doc__)
        return 0
    if not argv:
        sys.stderr.write(__doc__)
        return 2
    if argv[0] not in COMMANDS:
        print(f"rockshed-run: unknown command '{argv[0]}' (commands: {', '.join(COMMANDS)}; --help)",
              file=sys.stderr)
        return 2
    module, function = COMMANDS[argv[0]]
    return getattr(importlib.import_module(module), function)(argv[1:])
