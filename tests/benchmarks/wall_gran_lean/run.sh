#!/usr/bin/env bash
# Benchmark (not a test): fix wall/gran/lean (the default, lean_wall=1)
# against LIGGGHTS' own fix wall/gran (lean_wall=0) for the five walls of
# the reference drop (h = 10 m, the reference bed, t_max = CG_TMAX, default
# outputs, no snapshots, one core). Both are counted in instructions
# (callgrind, the whole LIGGGHTS process, deterministic on a shared machine)
# in one run of this script, on this tree; reported: the whole process, the
# time loop (Verlet::run), the walls' force pass (FixWallGran::post_force,
# inclusive: the stored forces reset, the stock per-contact code or the lean
# kernel) and their
# neighbour lists (FixWallGran::pre_force), and whether the two runs wrote
# the same bytes.
# Usage: tests/benchmarks/wall_gran_lean/run.sh [WORK_DIR]
# Default: /tmp/wall_gran_lean. Needs valgrind and a build (README.md).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
work=${1:-/tmp/wall_gran_lean}
cg_tmax=${CG_TMAX:-0.1}
lmp=${LIGGGHTS_PFC:-$repo/build/liggghts-pfc}
mkdir -p "$work"
work=$(cd "$work" && pwd)
export ROCKSHED_BED_CACHE="$work/beds" ROCKSHED_QUIET=1

wrap="$work/callgrind_lmp.sh"
cat > "$wrap" <<WRAP
#!/bin/sh
case " \$* " in *" -h "*) exec "\$INNER_LMP" "\$@";; esac
case " \$* " in *drop.lmp*) exec valgrind --tool=callgrind --callgrind-out-file="\$CG_OUT" "\$INNER_LMP" "\$@";; esac
exec "\$INNER_LMP" "\$@"
WRAP
chmod +x "$wrap"

inclusive() {  # inclusive FILE PATTERN: the first function matching PATTERN, its inclusive count
  callgrind_annotate --inclusive=yes --threshold=100 "$1" 2>/dev/null |
    awk -v pat="$2" 'index($0, pat) && !seen {gsub(",","",$1); print $1; seen=1} END {if (!seen) print 0}'
}

count() {  # count LEAN: the reference drop under callgrind with lean_wall=LEAN
  local out="$work/lean$1" cg="$work/cg.lean$1.out"
  rm -rf "$out"
  CG_OUT="$cg" INNER_LMP="$lmp" LIGGGHTS_PFC="$wrap" \
    "$repo/scripts/run_case.sh" "$out" h=10 render=0 vtk=0 t_max="$cg_tmax" lean_wall="$1" > "$out.log" 2>&1 ||
    { tail "$out.log" >&2; exit 1; }
  echo "$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$cg") $(inclusive "$cg" 'LAMMPS_NS::Verlet::run(int)')" \
    "$(inclusive "$cg" 'LAMMPS_NS::FixWallGran::post_force(int)')" \
    "$(inclusive "$cg" 'LAMMPS_NS::FixWallGran::pre_force(int)')"
}

echo "== the reference bed, built natively once into $work/beds"
rm -rf "$work/bed_only"
LIGGGHTS_PFC="$lmp" "$repo/scripts/run_case.sh" "$work/bed_only" h=10 render=0 t_max=0.001 vtk=0 > "$work/bed_only.log" 2>&1
echo "== callgrind, the drop's first t_max = $cg_tmax s: lean_wall=0 (fix wall/gran), lean_wall=1 (fix wall/gran/lean)"
read -r s_all s_loop s_wall s_nb < <(count 0)
read -r l_all l_loop l_wall l_nb < <(count 1)
grep -h 'wall/gran/lean wz' "$work/lean1/raw/screen.drop.txt" | head -1
if grep -q 'wall/gran/lean' "$work/lean0/raw/screen.drop.txt"; then echo "lean_wall=0 ran wall/gran/lean" >&2; exit 1; fi
printf '%-34s %16s %16s %8s\n' "instructions" "wall/gran" "wall/gran/lean" "ratio"
row() { awk -v n="$1" -v a="$2" -v b="$3" 'BEGIN{printf "%-34s %16.0f %16.0f %8.4f\n", n, a, b, b/a}'; }
row "whole LIGGGHTS process" "$s_all" "$l_all"
row "time loop (Verlet::run)" "$s_loop" "$l_loop"
row "walls' forces (post_force)" "$s_wall" "$l_wall"
row "walls' lists (pre_force)" "$s_nb" "$l_nb"
awk -v a="$s_all" -v b="$l_all" -v w="$s_wall" -v v="$l_wall" 'BEGIN{
  printf "the walls'"'"' forces: %.1f %% of the stock run, %.1f %% of the lean run; the lean run saves %.1f %% of the process\n",
    100*w/a, 100*v/b, 100*(1-b/a) }'
echo "== the same outputs? (raw/*.txt but the screens, and summary.json but wall times)"
same=1
for f in $(cd "$work/lean0/raw" && find . -name '*.txt' ! -name 'screen*' ! -name 'drop_summary.txt' | sort); do
  cmp -s "$work/lean0/raw/$f" "$work/lean1/raw/$f" || { echo "differ: raw/$f"; same=0; }
done
/usr/bin/python3 - "$work/lean0/summary.json" "$work/lean1/summary.json" <<'PY'
import json, sys
def flat(d, p=""):
    out = {}
    for k, v in d.items():
        out.update(flat(v, p + k + ".") if isinstance(v, dict) else {p + k: v})
    return out
a, b = (flat(json.load(open(f))) for f in sys.argv[1:3])
skip = ("wall_time", "provenance", "case", "lean_wall")
diff = [k for k in sorted(set(a) | set(b)) if not any(s in k for s in skip) and a.get(k) != b.get(k)]
print("summary.json: " + ("identical" if not diff else "differ: " + ", ".join(
    "%s %r / %r" % (k, a.get(k), b.get(k)) for k in diff)))
PY
[ "$same" = 1 ] && echo "raw/*.txt: identical bytes ($(cd "$work/lean0/raw" && find . -name '*.txt' ! -name 'screen*' ! -name 'drop_summary.txt' | wc -l) files)"
commit=$(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo unknown)
echo "commit $commit, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
