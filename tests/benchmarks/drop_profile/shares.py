#!/usr/bin/env python3
"""Sorts the samples of a `perf report --sort dso,symbol --stdio` into the
parts of a drop's step and prints their shares (drop_profile/run.sh).

A function belongs to the first part whose pattern matches its name; the
parts are the ones the benchmarks of docs/benchmarks.md speak of."""
import re
import sys

# (part, pattern on "dso symbol"): first match wins
PARTS = [
    ("pair kernel (sphere-sphere forces)", r"PairGran|Granular<|ContactModel|NormalModel|TangentialModel|RollingModel"),
    ("neighbour lists (builds, checks, contact history)", r"Neighbor::|NeighList|FixContactHistory|FixNeighSingle|Domain::(pbc|remap)|Comm"),
    ("walls (fix wall/gran, its stored forces)", r"FixWallGran|PrimitiveWall|FixStoreForce|FixMeshSurface"),
    ("friction tally (fix slip/work)", r"FixSlipWork"),
    ("rolling tally (fix rolling/work)", r"FixRollingWork"),
    ("local damping (fix damping/local)", r"DampingLocal"),
    ("integration and gravity", r"FixNVESphere|FixGravity|Verlet::|Integrate"),
    ("energy budget and probe (computes of the rows)", r"ComputeEnergyBudget|ComputeDropProbe"),
    ("outputs and checks (other computes, variables, prints, the deck)",
     r"Compute|Variable|Input::|Output|Thermo|FixPrint|Group::|Modify::|Update::|"
     r"printf|strcmp|strlen|ostream|filebuf|xsputn|hack_digit|__mpn|str|fwrite|fflush|write"),
    ("memory (allocation, copies)", r"malloc|free|memset|memmove|memcpy|_M_fill|operator new|Memory::"),
    ("kernel and loader", r"\[kernel|ld-linux|_dl_"),
]

def main(path):
    rows = []
    for line in open(path, errors="replace"):
        m = re.match(r"\s*([\d.]+)%\s+(\S+)\s+\[[.k]\]\s+(.*\S)", line)
        if m:
            # the symbol, without the padding and IPC columns after it
            rows.append((float(m.group(1)), m.group(2), re.split(r"\s{2,}", m.group(3))[0]))
    if not rows:
        sys.exit(f"shares.py: no samples in {path} (perf report --sort dso,symbol --stdio)")
    total = sum(r[0] for r in rows)
    shares = {p: 0.0 for p, _ in PARTS}
    shares["other"] = 0.0
    top = {}
    for pct, dso, sym in rows:
        part = next((p for p, pat in PARTS if re.search(pat, f"{dso} {sym}")), "other")
        shares[part] += pct
        top.setdefault(part, []).append((pct, sym))
    print("| part of the step | share of samples | largest functions (share) |")
    print("|---|---|---|")
    for part, share in sorted(shares.items(), key=lambda kv: -kv[1]):
        if share == 0.0:
            continue
        funcs = ", ".join(f"`{s[:70]}` {p:.1f} %" for p, s in sorted(top[part], reverse=True)[:2])
        print(f"| {part} | {100.0 * share / total:.1f} % | {funcs} |")

if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: shares.py PERF_REPORT.txt")
    main(sys.argv[1])
