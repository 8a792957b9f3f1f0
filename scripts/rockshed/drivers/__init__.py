"""The drivers: the commands that run LIGGGHTS and supervise it
(scripts/rockshed-run, called by the shell commands of scripts/).

Above the post-processing (they call it), which is above the readers; no
module of the post-processing imports a driver.

  process      LIGGGHTS (or any child) in a process group of its own, the
               progress lines relayed, INT/TERM/HUP ending the whole tree
  folders      the rules for output folders: what is never deleted, locks,
               FAILED and DONE
  bedcache     the settled-bed cache: lock per key, check, build, bed.json
  metadata     metadata.json, the slab files, the end line of a case
  case         one drop case, arguments to DONE       (run_case.sh)
  calibration  one triaxial test, a table of them     (run_calibration.sh, run_calibrations.sh)
  sweep        one case of a sweep, a sweep, the study (sweep_case.sh, sweep.sh, run_study.sh)
  render       ParaView pictures of a run under Xvfb  (render_case.sh)
  main         the command line: rockshed-run COMMAND ARGS

One case, in the order it runs: case.main -> params (the arguments) ->
case.take_folder (folders) -> bedcache.SettledBed.obtain (process) ->
case.run_drop (process) -> metadata.write_metadata -> the post-processing
(rockshed.cli run) -> render.render_case -> folders.write_done ->
metadata.end_line.
"""
