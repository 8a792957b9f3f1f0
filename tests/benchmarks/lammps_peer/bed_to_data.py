#!/usr/bin/python3
"""A LAMMPS data file (atom_style sphere) of the drop's initial state, from a
cached bed: the soil spheres of cache/beds/KEY/bed_atoms.txt (a LIGGGHTS
dump: id type radius mass x y z, written by inputs/bed.lmp), the box, and
the block, one atom of type 2, placed as inputs/drop.lmp places it:

  centre at (0, 0, z0), z0 = z_touch + gap, where z_touch is the highest
  height at which the block would first touch a soil sphere beneath it,
  max over the spheres with d^2 = x^2 + y^2 < (R + r)^2 of
  z + sqrt((R + r)^2 - d^2); velocity (0, 0, -sqrt(2 g h)).

The box is the drop's: x, y from the bed's box (the side walls at +-L/2),
z from -r_min to max(z0 + 2 R, highest soil centre + r_max) (drop.lmp's
change_box). Velocities: the block's v0, zero for the soil (bed.lmp settles
the bed to rest; the bed file holds no velocities, nor the contacts'
tangential history that the restart file gives our drop).

A benchmark helper (tests/benchmarks/lammps_peer/run.sh); LAMMPS is a peer
to measure against, not a dependency of the project.

Usage: bed_to_data.py BED_ATOMS DATA_OUT [--defaults inputs/defaults.lmp]
       [--h 10] [--block-radius R] [--block-mass M] [--gap G] [--g G] [--types 2|4]
The defaults of the block and drop are read from inputs/defaults.lmp.
Prints one line: z_touch, z0, v0, block density, atoms.
"""

import argparse
import math
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
LINE = re.compile(r"^variable\s+(\w+)\s+index\s+(\S+)")


def read_defaults(path):
    values = {}
    for line in Path(path).read_text().splitlines():
        m = LINE.match(line)
        if m:
            values[m.group(1)] = m.group(2)
    return values


def read_dump(path):
    """(box [(lo, hi)] * 3, atoms [(id, type, radius, mass, x, y, z)]) of a
    LIGGGHTS custom dump with the columns id type radius mass x y z."""
    lines = Path(path).read_text().splitlines()
    box, atoms, cols = [], [], None
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("ITEM: BOX BOUNDS"):
            box = [tuple(float(v) for v in lines[i + k].split()[:2]) for k in (1, 2, 3)]
            i += 4
            continue
        if line.startswith("ITEM: ATOMS"):
            cols = line.split()[2:]
            need = ["id", "type", "radius", "mass", "x", "y", "z"]
            missing = [c for c in need if c not in cols]
            if missing:
                sys.exit(f"bed_to_data.py: {path}: no column {missing} in {cols}")
            idx = [cols.index(c) for c in need]
            for row in lines[i + 1:]:
                if not row.strip():
                    continue
                f = row.split()
                atoms.append((int(f[idx[0]]), int(f[idx[1]]), float(f[idx[2]]), float(f[idx[3]]),
                              float(f[idx[4]]), float(f[idx[5]]), float(f[idx[6]])))
            break
        i += 1
    if len(box) != 3 or not atoms:
        sys.exit(f"bed_to_data.py: {path}: not a LIGGGHTS dump of a bed (box and atoms)")
    return box, atoms


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bed_atoms")
    ap.add_argument("data_out")
    ap.add_argument("--defaults", default=str(REPO / "inputs" / "defaults.lmp"))
    ap.add_argument("--h", type=float)
    ap.add_argument("--block-radius", type=float)
    ap.add_argument("--block-mass", type=float)
    ap.add_argument("--gap", type=float)
    ap.add_argument("--g", type=float)
    ap.add_argument("--types", type=int, default=2,
                    help="atom types declared (2: soil, block; 4 for LIGGGHTS' decks, whose "
                         "walls are types 3 and 4)")
    a = ap.parse_args()
    d = read_defaults(a.defaults)
    h = a.h if a.h is not None else float(d["h"])
    R = a.block_radius if a.block_radius is not None else float(d["block_radius"])
    M = a.block_mass if a.block_mass is not None else float(d["block_mass"])
    gap = a.gap if a.gap is not None else float(d["gap"])
    g = a.g if a.g is not None else float(d["g"])
    r_min, r_max = float(d["r_min"]), float(d["r_max"])
    density = float(d["density"])

    box, soil = read_dump(a.bed_atoms)
    # drop.lmp: b_reach = (R + r)^2 - (x^2 + y^2); b_touch = (b_reach > 0) (z + sqrt|b_reach|)
    z_touch = 0.0
    for _, _, r, _, x, y, z in soil:
        reach = (R + r) ** 2 - (x * x + y * y)
        if reach > 0:
            z_touch = max(z_touch, z + math.sqrt(reach))
    if z_touch <= 0:
        sys.exit("bed_to_data.py: no soil sphere beneath the block")
    z0 = z_touch + gap
    v0 = math.sqrt(2 * g * h)
    rho_block = M / (4.0 / 3.0 * math.pi * R ** 3)
    zmax_soil = max(z for *_, z in soil)
    box_top = z0 + 2 * R
    if zmax_soil > box_top:
        box_top = zmax_soil + r_max
    block_id = max(a[0] for a in soil) + 1

    # a short title: LIGGGHTS' read_data takes the first 256 characters only
    out = [f"rock-shed drop (bed_to_data.py): block R {R!r} m {M!r} kg z0 {z0!r} m v0 {v0!r} m/s",
           "",
           f"{len(soil) + 1} atoms",
           f"{a.types} atom types",
           "",
           f"{box[0][0]!r} {box[0][1]!r} xlo xhi",
           f"{box[1][0]!r} {box[1][1]!r} ylo yhi",
           f"{-r_min!r} {box_top!r} zlo zhi",
           "",
           "Atoms",
           ""]
    for i, t, r, m, x, y, z in soil:
        if t != 1:
            sys.exit(f"bed_to_data.py: atom {i} of type {t}: a bed holds soil (type 1) only")
        # the bed's density: the deck's (the dump's masses have 10 digits),
        # unless the masses say another
        rho = m / (4.0 / 3.0 * math.pi * r ** 3)
        if abs(rho / density - 1) < 1e-6:
            rho = density
        out.append(f"{i} 1 {2 * r!r} {rho!r} {x!r} {y!r} {z!r}")
    out.append(f"{block_id} 2 {2 * R!r} {rho_block!r} 0.0 0.0 {z0!r}")
    out += ["", "Velocities", ""]
    for i, *_ in soil:
        out.append(f"{i} 0 0 0 0 0 0")
    out.append(f"{block_id} 0 0 {-v0!r} 0 0 0")
    Path(a.data_out).write_text("\n".join(out) + "\n")
    print(f"bed_to_data: {len(soil)} soil spheres + block id {block_id}; z_touch {z_touch:.12g} m, "
          f"z0 {z0:.12g} m, v0 {v0:.12g} m/s, block density {rho_block:.12g} kg/m^3, "
          f"box z {-r_min:g} .. {box_top:.12g} m -> {a.data_out}")


if __name__ == "__main__":
    main()
