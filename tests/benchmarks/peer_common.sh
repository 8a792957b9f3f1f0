# Sourced by the peer benchmarks (lammps_peer/run.sh, yade_peer/run.sh):
# what both do on our side of the comparison. Needs, set by the caller:
# repo, work, py, lig (our liggghts-pfc), t_max, dt.

# The commit and whether the tree differs from it, for the output's header.
peer_commit() {
  echo "$(git -C "$repo" rev-parse HEAD) ($(if [ -n "$(git -C "$repo" status --porcelain --untracked-files=no)" ]; then echo "tree modified"; else echo "tree clean"; fi))"
}

# Our drop's LIGGGHTS under /usr/bin/time, so that its CPU (user) time is
# measured too: $timed, a launcher for LIGGGHTS_PFC (the -h probe of
# run_case.sh untimed).
timed="$work/timed_lig.sh"
cat > "$timed" <<WRAP
#!/bin/sh
case " \$* " in *" -h "*) exec "$lig" "\$@";; esac
exec /usr/bin/time -o "\$TIME_OUT" -f "%e %U" "$lig" "\$@"
WRAP
chmod +x "$timed"

# The cached reference bed (built into the cache if it lacks it) and, from
# it, the peers' data files: $work/bed.data (soil type 1, block type 2) and
# $work/bed4.data (the decks' four types). Sets bed_key and bed_dir.
peer_bed() {
  echo "== the bed (the cached reference bed, or built into the cache)"
  rm -rf "$work/bed_only"
  TIME_OUT="$work/bed_only.time" LIGGGHTS_PFC="$timed" "$repo/scripts/run_case.sh" "$work/bed_only" \
    h=10 t_max=0.001 vtk=0 render=0 > "$work/bed_only.log" 2>&1 || { cat "$work/bed_only.log" >&2; exit 1; }
  local res
  res=$("$py" -c "import json,sys; b=json.load(open(sys.argv[1]))['bed']; print(b['key'], b['path'])" "$work/bed_only/metadata.json")
  read -r bed_key bed_dir <<< "$res"
  echo "   bed $bed_key: $bed_dir/bed_atoms.txt"
  "$py" "$repo/tests/benchmarks/lammps_peer/bed_to_data.py" "$bed_dir/bed_atoms.txt" "$work/bed.data" | sed 's/^/   /'
  "$py" "$repo/tests/benchmarks/lammps_peer/bed_to_data.py" "$bed_dir/bed_atoms.txt" "$work/bed4.data" --types 4 > /dev/null
}

# ours_run OUT [ARGS]: our drop (h = 10 m, no pictures, t_max, dt, the
# impact's step to the end, then ARGS); prints wall_time_drop_s, CPU user s,
# the block's z at t_max and that time. Stops the benchmark if the drop
# fails or ends before t_max.
ours_run() {
  local out=$1; shift
  rm -rf "$out"
  TIME_OUT="$out.time" LIGGGHTS_PFC="$timed" "$repo/scripts/run_case.sh" "$out" h=10 render=0 \
    t_max="$t_max" dt="$dt" dt_fraction_sink=0 "$@" \
    > "$out.log" 2>&1 || { cat "$out.log" >&2; exit 1; }
  "$py" - "$out" "$(cut -d' ' -f2 "$out.time")" <<'PY'
import json, sys
out, cpu = sys.argv[1], sys.argv[2]
m = json.load(open(f"{out}/metadata.json"))
if m["end"]["reason"] != "t_max":
    sys.exit(f"run.sh: {out}: the drop ended by {m['end']['reason']}, not t_max")
last = None
for line in open(f"{out}/raw/timeseries.txt"):
    if line.strip() and not line.startswith("#"):
        last = line.split()
print(m["wall_time_drop_s"], cpu, last[1], last[0])
PY
}
