"""The block as a rigid body of spheres (issue 27): a cube of the block's mass
and density built of overlapping spheres, or a clump read from a file, turned
to an orientation, written as an include deck that creates its spheres
(inputs/lib/block_body.lmp reads it).

Mass and inertia where spheres overlap. LIGGGHTS' fix rigid gives a body the
sum of its spheres' masses, their mass-weighted centre and the sum of their
inertias (point masses plus 2/5 m r^2 each), so the overlaps are counted as
often as spheres share them. Every sphere gets the same density
rho_s = block_mass / (sum of the spheres' volumes), so that the body has the
block's mass exactly; rho_s is below the block's density by the overlaps.
The inertia is then that of the spheres, not that of the solid shape: for
the cube of n spheres per edge (radius a / (n + 1), centres a / (n + 1)
apart, the outer ones tangent to the faces) every axis has
I = M a^2 (n^2 + 1.4) / (6 (n + 1)^2), against M a^2 / 6 for the solid cube:
the ratio (n^2 + 1.4) / (n + 1)^2 is 0.6 at n = 1 (a sphere), 0.65 at 3,
0.73 at 5, 0.81 at 8 (`inertia_ratio`, checked against the sums in
tests/python/test_block_shapes.py). Spheres at the edges and corners carry
the mass of the parts they round off, nearer the centre, hence the deficit.

    /usr/bin/python3 -m rockshed.block_shapes OUT.lmp shape=cube|clump|sphere \
        [block_mass=500] [block_radius=0.36] [block_spheres=5] [block_clump=FILE] \
        [block_orientation=face|edge|corner|AX,AY,AZ]

    /usr/bin/python3 -m rockshed.block_shapes touch BODY.lmp SOIL OUT.lmp [X0 Y0]

The first writes OUT.lmp and prints one line: spheres, mass, inertia, its ratio to the
solid cube's (for a cube). For a cube the file also gives the solid cube's
moment, M a^2 / 6 about any axis (block_I_solid; -1 for other shapes), which
inputs/lib/block_body.lmp gives the body instead of the spheres' sum with
block_solid_inertia=1 (fix rigid's infile: the mass and centre of mass stay
the spheres'). The second writes the height block_z_touch of the body's
centre of mass where it would first touch the soil of SOIL (rows x y z r,
e.g. a dump 'id x y z radius' the deck writes; -1 if none is beneath it).
"""

import math
import sys
from pathlib import Path

import numpy as np

from rockshed.errors import InputFileError

SPHERE_INERTIA = 0.4   # 2/5 m r^2, as fix rigid adds it for a sphere (SINERTIA)
PICK = 1e-6            # m: the include sets a sphere's size through a region of this radius


def _too_near(c):
    """(i, j), i < j, of the first two centres within 2 PICK, or None."""
    for j in range(1, len(c)):
        d = np.linalg.norm(c[:j] - c[j], axis=1)
        if (d <= 2 * PICK).any():
            return int(np.argmax(d <= 2 * PICK)), j
    return None


def rho_block(block_mass, block_radius):
    """The block's density as inputs/lib/derived.lmp derives it: the mass of
    a sphere of radius block_radius."""
    return block_mass / (4.0 / 3.0 * math.pi * block_radius ** 3)


def cube_side(block_mass, rho):
    """The side of a solid cube of mass block_mass and density rho."""
    return (block_mass / rho) ** (1.0 / 3.0)


def cube_spheres(side, n):
    """(n^3, 4) rows x y z r: n per edge, radius side / (n + 1), spaced by
    their radius (each overlaps its neighbours by a radius), the outer ones
    tangent to the faces of the cube of that side centred at 0; its edges
    and corners rounded with the spheres' radius."""
    if not (isinstance(n, (int, np.integer)) and 1 <= n <= 20):
        raise ValueError(f"block_spheres is {n!r}, not an integer in [1, 20]")
    if not side > 0:
        raise ValueError(f"cube side is {side!r}, not > 0")
    r = side / (n + 1)
    c = -0.5 * side + r + r * np.arange(n)
    x, y, z = np.meshgrid(c, c, c, indexing="ij")
    rows = np.column_stack([x.ravel(), y.ravel(), z.ravel(), np.full(n ** 3, r)])
    return rows


def inertia_ratio(n):
    """The cube of cube_spheres(a, n) with equal densities: its moment of
    inertia about any axis through its centre against the solid cube's."""
    return (n * n + 1.4) / (n + 1) ** 2


def read_clump(path):
    """Rows x y z r (m, in the block's frame) of a clump file; '#' starts a
    comment, blank lines are skipped. Bad rows raise InputFileError naming
    the file, the line and the problem."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise InputFileError(path, f"cannot be read as a clump file ({e})") from None
    rows, lines = [], []
    for lineno, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        words = body.split()
        if len(words) != 4:
            raise InputFileError(path, f"{len(words)} values, expected 4 (x y z r)", lineno)
        try:
            vals = [float(w) for w in words]
        except ValueError:
            raise InputFileError(path, f"'{body}' is not four numbers x y z r", lineno) from None
        if not all(math.isfinite(v) for v in vals):
            raise InputFileError(path, f"'{body}' has a value that is not finite", lineno)
        if vals[3] <= 0:
            raise InputFileError(path, f"radius {words[3]} is not > 0", lineno)
        rows.append(vals)
        lines.append(lineno)
    if not rows:
        raise InputFileError(path, "no sphere (rows x y z r) in the file")
    near = _too_near(np.array(rows)[:, :3])
    if near:
        raise InputFileError(path, f"the centre is within {2 * PICK} m of the centre on line "
                             f"{lines[near[0]]}: the deck picks a sphere by its centre", lines[near[1]])
    return np.array(rows, dtype=float)


def _rot(axis, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def orientation(spec):
    """The rotation matrix of block_orientation: face (a face down, the
    block's frame as given), edge (turned 45 degrees about x: an edge down),
    corner (a body diagonal vertical: a corner down), or 'AX,AY,AZ', angles
    in degrees about the fixed x, then y, then z axes."""
    if spec == "face":
        return np.eye(3)
    if spec == "edge":
        return _rot(0, 45.0)
    if spec == "corner":
        # about x by 45 deg puts the diagonal (1,1,1) at (1, 0, sqrt 2); then
        # about y by atan(1/sqrt 2) brings it onto z: corners on the vertical
        return _rot(1, -math.degrees(math.atan2(1.0, math.sqrt(2.0)))) @ _rot(0, 45.0)
    try:
        ax, ay, az = (float(v) for v in spec.split(","))
    except ValueError:
        raise ValueError(f"block_orientation is '{spec}', not face, edge, corner or three angles "
                         "AX,AY,AZ in degrees") from None
    return _rot(2, az) @ _rot(1, ay) @ _rot(0, ax)


class Body:
    """The spheres of a body with the masses fix rigid will give them: one
    density for all, so that the masses sum to MASS; centred on their
    mass-weighted centre (fix rigid's centre of mass) and turned by ROT."""

    def __init__(self, rows, mass, rot=np.eye(3), solid_inertia=None):
        self.solid_inertia = solid_inertia   # isotropic moment of the solid shape, or None
        rows = np.asarray(rows, dtype=float)
        if _too_near(rows[:, :3]):
            raise ValueError(f"two sphere centres within {2 * PICK} m: the deck picks a sphere by its centre")
        vol = 4.0 / 3.0 * math.pi * rows[:, 3] ** 3
        self.density = mass / vol.sum()
        self.masses = self.density * vol
        com = (self.masses[:, None] * rows[:, :3]).sum(0) / self.masses.sum()
        self.offset = com            # the file's origin minus the centre of mass
        self.centres = (rows[:, :3] - com) @ np.asarray(rot).T
        self.radii = rows[:, 3].copy()

    @property
    def mass(self):
        return float(self.masses.sum())

    def centre_of_mass(self):
        return (self.masses[:, None] * self.centres).sum(0) / self.mass

    def inertia(self):
        """The inertia tensor about the centre of mass as fix rigid sums it."""
        d = self.centres - self.centre_of_mass()
        m = self.masses
        t = np.einsum("i,ij,ik->jk", m, d, d)
        return (np.trace(t) * np.eye(3) - t) + SPHERE_INERTIA * (m * self.radii ** 2).sum() * np.eye(3)

    @property
    def reach(self):
        """How far the body reaches from its centre of mass."""
        return float((np.linalg.norm(self.centres - self.centre_of_mass(), axis=1) + self.radii).max())

    def references(self):
        """Three of its spheres (indices) whose centres, with the centre of
        mass, span the space as well as any three do in practice: the
        farthest from the centre, the farthest from that line, the farthest
        from that plane. Their positions give the body's rotation
        (rockshed.analysis); a body whose centres lie on a line (one sphere,
        a row) has no rotation about that line, and repeats an index."""
        d = self.centres - self.centre_of_mass()
        a = int(np.argmax(np.linalg.norm(d, axis=1)))
        u = d[a] / (np.linalg.norm(d[a]) or 1.0)
        off = d - np.outer(d @ u, u)
        b = int(np.argmax(np.linalg.norm(off, axis=1)))
        n = np.cross(d[a], d[b])
        c = int(np.argmax(np.abs(d @ n))) if np.linalg.norm(n) > 0 else b
        return a, b, c

    def lowest(self):
        """How far the body's lowest point is below its centre of mass."""
        return float(-(self.centres[:, 2] - self.radii).min())

    def include(self, header=""):
        """The include deck: spheres of type 2 at the centre of mass
        (v_block_x0, v_block_y0, v_block_z0), each with its diameter and the
        common density: all at once by type where they have one size (no
        other atom of type 2 may exist then), else each through a region of
        PICK around its centre (no other centre of the body is that near, and
        the soil is below)."""
        lines = [f"# {l}" for l in header.splitlines()]
        lines += [
            f"# {len(self.radii)} spheres of type 2, density {self.density:.12g} kg/m^3 each, "
            f"mass {self.mass:.12g} kg; generated by rockshed.block_shapes",
            f"variable block_nspheres equal {len(self.radii)}",
            f"variable block_rho_spheres equal {self.density:.17g}",
            f"variable block_lowest equal {self.lowest():.17g}",
            f"variable block_I_solid equal {-1.0 if self.solid_inertia is None else self.solid_inertia:.17g}",
            f"variable block_reach equal {float((np.linalg.norm(self.centres, axis=1) + self.radii).max()):.17g}",
        ]
        same = bool((self.radii == self.radii[0]).all())
        refs = self.references()
        lines += ["# the reference spheres: groups bref1, bref2, bref3 (their positions give the "
                  "body's rotation)"]
        for k, ((x, y, z), r) in enumerate(zip(self.centres, self.radii)):
            lines += [
                f"# sphere {x:.17g} {y:.17g} {z:.17g} {r:.17g}",
                f"create_atoms 2 single $(v_block_x0+({x:.17g})) $(v_block_y0+({y:.17g})) "
                f"$(v_block_z0+({z:.17g})) units box",
            ]
            groups = [f"group bref{j + 1} region bsph" for j, ref in enumerate(refs) if ref == k]
            if not same or groups:
                lines += [f"region bsph sphere $(v_block_x0+({x:.17g})) $(v_block_y0+({y:.17g})) "
                          f"$(v_block_z0+({z:.17g})) {PICK:g} units box"]
                if not same:
                    lines += [f"set region bsph diameter {2 * r:.17g} density {self.density:.17g}"]
                lines += groups + ["region bsph delete"]
        if same:  # one size: every atom of type 2 is one of these (3 lines of output, not 3 per sphere)
            lines.append(f"set type 2 diameter {2 * self.radii[0]:.17g} density {self.density:.17g}")
        return "\n".join(lines) + "\n"


def read_include(path):
    """(N, 4) rows dx dy dz r (about the centre of mass, turned) of an include
    file that Body.include wrote (its '# sphere' lines)."""
    rows = [[float(w) for w in line.split()[2:6]] for line in Path(path).read_text().splitlines()
            if line.startswith("# sphere ")]
    if not rows:
        raise InputFileError(path, "no '# sphere dx dy dz r' line: not written by rockshed.block_shapes")
    return np.array(rows)


def touch_height(spheres, soil, x0=0.0, y0=0.0):
    """The height of the body's centre of mass, at (x0, y0), where its first
    sphere would touch a soil sphere beneath it when lowered: the largest
    z_j + sqrt((r_k + r_j)^2 - d_kj^2) - dz_k over the body's spheres k and
    the soil's j within reach horizontally (d_kj < r_k + r_j), as
    inputs/drop.lmp finds it for the one-sphere block. SPHERES rows dx dy dz
    r, SOIL rows x y z r. None if no soil sphere is within reach."""
    s, b = np.asarray(soil, dtype=float), np.asarray(spheres, dtype=float)
    best = None
    for dx, dy, dz, r in b:
        reach = (r + s[:, 3]) ** 2 - ((s[:, 0] - x0 - dx) ** 2 + (s[:, 1] - y0 - dy) ** 2)
        ok = reach > 0
        if ok.any():
            h = float((s[ok, 2] + np.sqrt(reach[ok])).max() - dz)
            best = h if best is None else max(best, h)
    return best


def block_body(shape="cube", block_mass=500.0, block_radius=0.36, block_spheres=5,
               block_clump=None, block_orientation="face", angles=(0.0, 0.0, 0.0)):
    """The Body of the parameters (names as inputs/defaults.lmp's; ANGLES
    block_rot_x, _y, _z in degrees, about the fixed axes after the
    orientation)."""
    ax, ay, az = (float(a) for a in angles)
    rot = _rot(2, az) @ _rot(1, ay) @ _rot(0, ax) @ orientation(block_orientation)
    if shape == "sphere":
        rows = np.array([[0.0, 0.0, 0.0, block_radius]])
    elif shape == "cube":
        a = cube_side(block_mass, rho_block(block_mass, block_radius))
        return Body(cube_spheres(a, int(block_spheres)), block_mass, rot, solid_inertia=block_mass * a * a / 6)
    elif shape == "clump":
        if not block_clump:
            raise ValueError("block_shape=clump needs block_clump=FILE")
        rows = read_clump(block_clump)
    else:
        raise ValueError(f"block_shape is '{shape}', not sphere, cube or clump")
    return Body(rows, block_mass, rot)


def touch_main(argv):
    """touch BODY.lmp SOIL OUT.lmp [X0 Y0]: OUT.lmp defines block_z_touch
    (touch_height of the body over the soil of SOIL, rows x y z r, e.g. a
    dump 'id x y z radius' of the soil, '#'-comments and ITEM lines skipped)."""
    if len(argv) not in (3, 5):
        print("block_shapes touch: usage: touch BODY.lmp SOIL OUT.lmp [X0 Y0]", file=sys.stderr)
        return 2
    try:
        spheres = read_include(argv[0])
        rows = [l.split() for l in Path(argv[1]).read_text().splitlines()]
        soil = np.array([[float(v) for v in w[-4:]] for w in rows
                         if len(w) >= 4 and not w[0].startswith(("#", "ITEM"))
                         and all(c not in w[0] for c in ":")], dtype=float)
        soil = soil[np.isfinite(soil).all(1)] if soil.size else np.zeros((0, 4))
    except (OSError, ValueError, InputFileError) as e:
        print(f"block_shapes touch: {e}", file=sys.stderr)
        return 2
    x0, y0 = (float(argv[3]), float(argv[4])) if len(argv) == 5 else (0.0, 0.0)
    h = touch_height(spheres, soil, x0, y0) if len(soil) else None
    reach = float((np.linalg.norm(spheres[:, :3], axis=1) + spheres[:, 3]).max())
    Path(argv[2]).write_text(f"variable block_z_touch equal {-1.0 if h is None else h:.17g}\n"
                             f"variable block_reach equal {reach:.17g}\n")
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    if argv[0] == "touch":
        return touch_main(argv[1:])
    out, kw = Path(argv[0]), {}
    names = {"shape": str, "block_mass": float, "block_radius": float, "block_spheres": int,
             "block_clump": str, "block_orientation": str}
    for a in argv[1:]:
        name, sep, value = a.partition("=")
        name = "shape" if name == "block_shape" else name
        if not sep or name not in names:
            print(f"block_shapes: argument '{a}' is not NAME=VALUE with NAME one of "
                  f"{', '.join(sorted(names))}", file=sys.stderr)
            return 2
        try:
            kw[name] = names[name](value)
        except ValueError:
            print(f"block_shapes: {name} is '{value}', not a {names[name].__name__}", file=sys.stderr)
            return 2
    try:
        body = block_body(**kw)
    except (ValueError, InputFileError) as e:
        print(f"block_shapes: {e}", file=sys.stderr)
        return 2
    desc = " ".join(f"{k}={v}" for k, v in kw.items())
    out.write_text(body.include(header=f"block: {desc}"))
    eig = np.linalg.eigvalsh(body.inertia())
    line = f"{out}: {len(body.radii)} spheres, mass {body.mass:.6g} kg, principal inertia " \
           f"{eig[0]:.6g} {eig[1]:.6g} {eig[2]:.6g} kg m^2"
    if kw.get("shape", "cube") == "cube":
        rho = rho_block(body.mass, kw.get("block_radius", 0.36))
        a = cube_side(body.mass, rho)
        line += (f" ({eig[0] / (body.mass * a * a / 6):.4f} x the solid cube's); side {a:.4g} m, "
                 f"density {rho:.4g} kg/m^3")
    print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
