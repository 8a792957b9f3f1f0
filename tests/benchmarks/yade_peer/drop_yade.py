# The reference drop in YADE 2023.02a (Debian's `yade`), a peer to measure our
# drop against (tests/benchmarks/yade_peer/run.sh), never a dependency of
# the project. Run by YADE's own Python:
#
#   yade -n -j1 -x drop_yade.py DATA [T_MAX 0.1] [DT 5e-5] [DAMPING 0] [ROTATIONS 1]
#
# DATA: the LAMMPS data file that tests/benchmarks/lammps_peer/bed_to_data.py
# writes from the cached bed (soil type 1, the block type 2 placed and
# launched as inputs/drop.lmp does), so YADE, LAMMPS and ours start from the
# same positions and velocities. The materials come from inputs/defaults.lmp
# (read with bed_to_data.read_defaults, not copied).
#
# Contact law: ViscElMat / Ip2_ViscElMat_ViscElMat_ViscElPhys /
# Law2_ScGeom_ViscElPhys_Basic with kn, ks, cn = cs = 0 given per material.
# Ip2 puts the two materials' kn (and ks) in series, 1/K = 1/k1 + 1/k2
# (contactParameterCalculation in YADE's pkg/dem/ViscoelasticPM.cpp), as
# inputs/lib/derived.lmp does, so the materials take the decks' per-particle
# kn = 1e7, ks = 5e6 N/m (the walls' times k_wall_ratio) and every contact
# gets Kn = 5e6, Kt = 2.5e6 N/m, constant. Friction: tan of the smaller of the
# two materials' friction angles, so atan(mu) per material gives the decks'
# min(mu1, mu2): soil-soil 0.7, the block's contacts 0.5, soil-slab 0.7, the
# side walls 0. The tangential force is incremental (ks dt v_t, the history
# rotated with the contact) and capped at mu Fn, as in LIGGGHTS; the relative
# velocity and the torque are taken at the contact point, r - overlap/2 from
# a sphere's centre (LIGGGHTS: the same), and for a wall at the sphere's
# centre projected on the wall (r - overlap).
# The five walls of inputs/lib/walls.lmp as YADE Walls (infinite planes,
# acting on both sides): the slab z = 0, the side walls x, y = +-L/2.
# Integration: YADE's leapfrog (ours and LAMMPS: velocity Verlet; the same
# positions to O(dt^2)); DAMPING > 0 is NewtonIntegrator(damping=DAMPING),
# Cundall's local damping with one alpha for every body (gravity damped too,
# dampGravity True, as fix damping/local damps the whole force).
# ROTATIONS 0: no sphere turns (blockedDOFs "XYZ"), as fix nve in
# lammps_peer/in.drop_from_data.liggghts: the two laws without the parts
# that differ only through the spins (the turn of the tangential spring, the
# lever arm at the walls).
# Neighbours: InsertionSortCollider with verletDist 0.02 m, YADE's default
# (half the smallest radius) and our skin (skin=0.5 x r_min).
# vz is YADE's velocity at the half step before t (leapfrog).
#
# Prints YADE-PEER-CONTACTS: the distinct Kn, Kt, mu of the contacts at t_max,
# and YADE-PEER-END: t, step, block z, vz, loop wall time, bodies.

import math
import sys
import time
from pathlib import Path

here = Path(sys.argv[0]).resolve().parent
repo = here.parents[2]
sys.path.insert(0, str(repo / "tests" / "benchmarks" / "lammps_peer"))
from bed_to_data import read_defaults  # noqa: E402  (the decks' defaults parser)

if not 2 <= len(sys.argv) <= 6:
    sys.exit("usage: yade -n -j1 -x drop_yade.py DATA [T_MAX] [DT] [DAMPING] [ROTATIONS 0|1]")
data = sys.argv[1]
t_max = float(sys.argv[2]) if len(sys.argv) > 2 else 0.1
dt = float(sys.argv[3]) if len(sys.argv) > 3 else 5e-5
damping = float(sys.argv[4]) if len(sys.argv) > 4 else 0.0
rotations = sys.argv[5] if len(sys.argv) > 5 else "1"
if rotations not in ("0", "1"):
    sys.exit(f"drop_yade.py: ROTATIONS {rotations!r}: 0 or 1")
if not (t_max > 0 and dt > 0 and 0 <= damping < 1):
    sys.exit(f"drop_yade.py: t_max {t_max}, dt {dt} (> 0) or damping {damping} (0 .. <1) out of range")

d = {k: float(v) for k, v in read_defaults(repo / "inputs" / "defaults.lmp").items()
     if k in ("kn", "ks", "kn_block", "ks_block", "k_wall_ratio", "mu_soil", "mu_block",
              "mu_slab", "mu_side", "L", "g")}


def read_data(path):
    """Atoms {id: (type, diameter, density, x, y, z)}, velocities {id: (vx, vy, vz)} of a
    LAMMPS data file (atom_style sphere) as bed_to_data.py writes it."""
    atoms, vels, section = {}, {}, None
    for line in Path(path).read_text().splitlines()[1:]:
        f = line.split("#")[0].split()
        if not f:
            continue
        if f[0] in ("Atoms", "Velocities"):
            section = f[0]
        elif section == "Atoms":
            atoms[int(f[0])] = (int(f[1]),) + tuple(float(v) for v in f[2:7])
        elif section == "Velocities":
            vels[int(f[0])] = tuple(float(v) for v in f[1:4])
    if not atoms or set(vels) != set(atoms):
        sys.exit(f"drop_yade.py: {path}: not a data file of bed_to_data.py (Atoms, Velocities)")
    return atoms, vels


atoms, vels = read_data(data)
blocks = [i for i, a in atoms.items() if a[0] == 2]
if len(blocks) != 1 or any(a[0] not in (1, 2) for a in atoms.values()):
    sys.exit(f"drop_yade.py: {data}: want soil (type 1) and one block (type 2)")


def material(kn, ks, mu, label):
    return O.materials.append(ViscElMat(kn=kn, ks=ks, cn=0.0, cs=0.0,
                                        frictionAngle=math.atan(mu), label=label))


kw = d["k_wall_ratio"]
m_soil = material(d["kn"], d["ks"], d["mu_soil"], "soil")
m_block = material(d["kn_block"], d["ks_block"], d["mu_block"], "block")
m_slab = material(kw * d["kn"], kw * d["ks"], d["mu_slab"], "slab")
m_side = material(kw * d["kn"], kw * d["ks"], d["mu_side"], "side")

ids = {}
for i in sorted(atoms):
    t, diam, rho, x, y, z = atoms[i]
    r = 0.5 * diam
    b = sphere((x, y, z), r, material=m_block if t == 2 else m_soil)
    # the data file's density: the mass LIGGGHTS and LAMMPS give the sphere
    b.state.mass = rho * 4.0 / 3.0 * math.pi * r ** 3
    b.state.inertia = Vector3(1, 1, 1) * 0.4 * b.state.mass * r * r
    b.state.vel = Vector3(*vels[i])
    if rotations == "0":
        b.state.blockedDOFs = "XYZ"
    ids[i] = O.bodies.append(b)
block = ids[blocks[0]]
half_L = 0.5 * d["L"]
O.bodies.append([wall(0.0, axis=2, material=m_slab),
                 wall(-half_L, axis=0, material=m_side), wall(half_L, axis=0, material=m_side),
                 wall(-half_L, axis=1, material=m_side), wall(half_L, axis=1, material=m_side)])

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], verletDist=0.02),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                    [Law2_ScGeom_ViscElPhys_Basic()]),
    NewtonIntegrator(damping=damping, gravity=(0, 0, -d["g"])),
]
O.dt = dt
steps = int(round(t_max / dt))
t0 = time.time()
O.run(steps, True)
loop = time.time() - t0
s = O.bodies[block].state
# the mapping, checked on the contacts at t_max (after the timed loop): the
# distinct Kn, Kt and friction coefficients the Ip2 functor gave them
laws = sorted({(i.phys.kn, i.phys.ks, round(i.phys.tangensOfFrictionAngle, 12))
               for i in O.interactions if i.isReal})
print("YADE-PEER-CONTACTS: " + "; ".join(f"Kn {kn!r} Kt {ks!r} mu {mu!r}" for kn, ks, mu in laws))
print(f"YADE-PEER-END: t = {O.time!r} s, step {O.iter}, block z {s.pos[2]!r} m, vz {s.vel[2]!r} m/s, "
      f"loop {loop:.3f} s, bodies {len(O.bodies)}, damping {damping!r}, rotations {rotations}")
