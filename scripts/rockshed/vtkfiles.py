"""ParaView-ready files of a run folder (docs/paraview.md), in plain Python.

LIGGGHTS 3.8 writes the particles as legacy VTK 5.1 (`dump custom/vtk`,
which VTK 8 and older cannot read) and the contacts as XML PolyData
(`dump local/gran/vtk`), as text or binary (the drop deck: binary), whose ids are Float64 and whose only force array is
a vector (a Tube filter wants a scalar). This module reads both, adds what
a viewer needs, and writes, next to them in raw/vtk/:

  xml/particles_<label>.vtp   spheres as vertices: id, type (Int32), radius,
                              v, speed, f, force_magnitude, omega
  xml/contacts_<label>.vtp    one line per sphere-sphere contact: id1, id2
                              (Int32), force (on id1 from id2), force_magnitude,
                              normal_force (> 0 in compression),
                              tangential_force, delta (overlap) as cell data,
                              and the scalars as point data too (both ends
                              carry the contact's value, so Tube and Glyph
                              filters use them directly)
  walls.vtp, sensors.vtp      the slab (z = 0), the four side walls, the
                              sensor squares, as polygons
  particles.pvd, contacts.pvd collections with the snapshots' real times
  open_in_paraview.py         opens all of it in ParaView

The XML files are version 0.1 with raw appended data, UInt32 block headers
and only Int32, Float32 and Float64 arrays, the subset older VTK readers
know. No VTK package is needed. The LIGGGHTS files are never changed.
"""

import base64
import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .errors import InputFileError
from .readers import time_of_step

SNAPSHOT_LABELS = ("before", "peak", "end")   # named snapshots of inputs/drop.lmp
# periodic snapshots, LIGGGHTS' '*' replaced by the step: particles.<step>.vtk
_PERIODIC = re.compile(r"^(particles|contacts)\.(\d+)\.(vtk|vtp)$")

_VTK_TYPES = {"int": np.int32, "long": np.int64, "vtktypeint64": np.int64, "float": np.float32,
              "double": np.float64, "unsigned_char": np.uint8, "char": np.int8}
_XML_TYPES = {"Int8": np.int8, "UInt8": np.uint8, "Int32": np.int32, "UInt32": np.uint32,
              "Int64": np.int64, "UInt64": np.uint64, "Float32": np.float32, "Float64": np.float64}
_XML_NAMES = {np.dtype(v): k for k, v in _XML_TYPES.items()}


# ---------------------------------------------------------------- readers

def read_legacy_polydata(path):
    """(points (n, 3), {name: array}) of a legacy VTK POLYDATA file with FIELD
    point data, as LIGGGHTS' dump custom/vtk writes it (5.1 or older), in
    ASCII or BINARY (big-endian, each block of data followed by a newline)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise InputFileError(path, f"cannot read: {e}") from None
    head = raw[:256].split(b"\n", 4)
    if len(head) < 4 or not head[0].startswith(b"# vtk DataFile"):
        raise InputFileError(path, "not a legacy VTK file")
    mode = head[2].strip()
    if mode == b"ASCII":
        try:
            tokens = raw.decode().split()
        except UnicodeDecodeError as e:
            raise InputFileError(path, f"cannot read: {e}") from None
        i = tokens.index("ASCII") + 1
        reader = _AsciiTokens(tokens, i, path)
    elif mode == b"BINARY":
        reader = _BinaryBlocks(raw, len(b"\n".join(head[:3])) + 1, path)
    else:
        raise InputFileError(path, f"legacy VTK file neither ASCII nor BINARY ({mode[:20]!r})")
    if reader.words(2) != ["DATASET", "POLYDATA"]:
        raise InputFileError(path, "only POLYDATA datasets are read")
    points, data = None, {}
    n = 0
    while not reader.done():
        key = reader.words(1)[0]
        if key == "POINTS":
            n, typ = reader.words(2)
            n = int(n)
            points = reader.values(3 * n, typ).astype(np.float64).reshape(n, 3)
        elif key in ("VERTICES", "LINES", "POLYGONS"):
            ncell, nval = (int(w) for w in reader.words(2))
            if reader.peek() == "OFFSETS":                   # 5.1: offsets then connectivity
                reader.values(ncell, reader.words(2)[1])
                reader.values(nval, reader.words(2)[1])
            else:                                            # older: counts inline
                reader.values(nval, "int")
        elif key == "POINT_DATA":
            reader.words(1)
        elif key == "FIELD":
            narr = int(reader.words(2)[1])
            for _ in range(narr):
                name, ncomp, ntup, typ = reader.words(4)
                ncomp, ntup = int(ncomp), int(ntup)
                a = reader.values(ncomp * ntup, typ)
                data[name] = a.reshape(ntup, ncomp) if ncomp > 1 else a
        else:
            raise InputFileError(path, f"unexpected section {key!r}")
    if points is None:
        raise InputFileError(path, "no POINTS section")
    for name, a in data.items():
        if len(a) != n:
            raise InputFileError(path, f"array {name} has {len(a)} tuples for {n} points")
    return points, data


class _AsciiTokens:
    """Keywords and values of an ASCII legacy file, one token after another."""

    def __init__(self, tokens, i, path):
        self.t, self.i, self.path = tokens, i, path

    def done(self):
        return self.i >= len(self.t)

    def peek(self):
        return self.t[self.i] if self.i < len(self.t) else None

    def words(self, k):
        if self.i + k > len(self.t):
            raise InputFileError(self.path, "ends early (truncated file?)")
        self.i += k
        return self.t[self.i - k:self.i]

    def values(self, k, typ):
        a = np.array(self.words(k), dtype=np.float64)
        return a.astype(_VTK_TYPES.get(typ, np.float64))


class _BinaryBlocks:
    """Keyword lines and big-endian blocks of data of a BINARY legacy file."""

    def __init__(self, raw, pos, path):
        self.raw, self.pos, self.path = raw, pos, path
        self.pending = []

    def _skip_blank(self):
        while self.pos < len(self.raw) and self.raw[self.pos] in b" \t\r\n":
            self.pos += 1

    def done(self):
        self._skip_blank()
        return not self.pending and self.pos >= len(self.raw)

    def _line(self):
        self._skip_blank()
        end = self.raw.find(b"\n", self.pos)
        end = len(self.raw) if end < 0 else end
        words = self.raw[self.pos:end].decode("ascii", "replace").split()
        self.pos = end + 1
        return words

    def peek(self):
        if not self.pending:
            self.pending = self._line()
        return self.pending[0] if self.pending else None

    def words(self, k):
        while len(self.pending) < k:
            more = self._line()
            if not more:
                raise InputFileError(self.path, "ends early (truncated file?)")
            self.pending += more
        out, self.pending = self.pending[:k], self.pending[k:]
        return out

    def values(self, k, typ):
        if typ not in _VTK_TYPES:
            raise InputFileError(self.path, f"data type {typ!r} not read")
        dtype = np.dtype(_VTK_TYPES[typ]).newbyteorder(">")
        nbytes = k * dtype.itemsize
        if self.pos + nbytes > len(self.raw):
            raise InputFileError(self.path, "ends early (truncated file?)")
        a = np.frombuffer(self.raw, dtype, k, self.pos).astype(dtype.newbyteorder("="))
        self.pos += nbytes
        return a


def _xml_array(el, path, appended, header="UInt32"):
    typ = el.get("type")
    if typ not in _XML_TYPES:
        raise InputFileError(path, f"DataArray {el.get('Name')}: type {typ} not read")
    dtype = np.dtype(_XML_TYPES[typ]).newbyteorder("<")
    ncomp = int(el.get("NumberOfComponents", "1"))
    fmt = el.get("format", "ascii")
    if fmt == "ascii":
        a = np.array((el.text or "").split(), dtype=np.float64).astype(dtype)
    elif fmt == "binary":
        # inline base64 of the block header (header_type) and the data together
        try:
            block = base64.b64decode("".join((el.text or "").split()), validate=True)
        except ValueError:
            raise InputFileError(path, f"DataArray {el.get('Name')}: not base64") from None
        head = np.dtype(_XML_TYPES[header]).newbyteorder("<")
        size = int(np.frombuffer(block, head, 1, 0)[0])
        if len(block) < head.itemsize + size:
            raise InputFileError(path, f"DataArray {el.get('Name')}: ends early (truncated file?)")
        a = np.frombuffer(block, dtype, size // dtype.itemsize, head.itemsize).copy()
    elif fmt == "appended" and appended is not None:
        off = int(el.get("offset"))
        size = int(np.frombuffer(appended, "<u4", 1, off)[0])
        a = np.frombuffer(appended, dtype, size // dtype.itemsize, off + 4).copy()
    else:
        raise InputFileError(path, f"DataArray {el.get('Name')}: format {fmt} not read "
                                   "(ascii, binary and raw appended are)")
    return a.reshape(-1, ncomp) if ncomp > 1 else a


def read_xml_polydata(path):
    """{'points', 'verts', 'lines', 'polys' (lists of index arrays),
    'point_data', 'cell_data'} of an XML PolyData file, ASCII, inline binary
    (base64) or raw appended;
    several pieces are joined."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise InputFileError(path, f"cannot read: {e}") from None
    appended = None
    k = raw.find(b"<AppendedData")
    if k >= 0:
        start = raw.index(b"_", raw.index(b">", k)) + 1
        appended = raw[start:]
        raw = raw[:k] + b"</VTKFile>"
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as e:
        raise InputFileError(path, f"not valid XML: {e}") from None
    if root.get("type") != "PolyData":
        raise InputFileError(path, f"VTK file type {root.get('type')}, expected PolyData")
    header = root.get("header_type", "UInt32")
    if header not in ("UInt32", "UInt64") or (appended is not None and header != "UInt32"):
        raise InputFileError(path, f"block headers {header}: UInt32 (and UInt64 inline) are read")

    def array(el):
        return _xml_array(el, path, appended, header)

    out = {"points": [], "verts": [], "lines": [], "polys": [], "point_data": {}, "cell_data": {}}
    base = 0
    for piece in root.iter("Piece"):
        pts = array(piece.find("Points/DataArray")).reshape(-1, 3)
        for kind, tag in (("verts", "Verts"), ("lines", "Lines"), ("polys", "Polys")):
            el = piece.find(tag)
            if el is None:
                continue
            arrays = {a.get("Name"): array(a) for a in el.findall("DataArray")}
            conn, offs = arrays.get("connectivity"), arrays.get("offsets")
            if conn is None or offs is None or len(offs) == 0:
                continue
            starts = np.concatenate([[0], offs[:-1]])
            out[kind] += [conn[s:e].astype(np.int64) + base for s, e in zip(starts, offs)]
        for section, key in (("PointData", "point_data"), ("CellData", "cell_data")):
            for a in piece.findall(f"{section}/DataArray"):
                out[key].setdefault(a.get("Name"), []).append(array(a))
        out["points"].append(pts)
        base += len(pts)
    if not out["points"]:
        raise InputFileError(path, "no Piece")
    out["points"] = np.concatenate(out["points"]).astype(np.float64)
    for key in ("point_data", "cell_data"):
        out[key] = {n: np.concatenate(v) for n, v in out[key].items()}
    return out


# ---------------------------------------------------------------- writer

def write_xml_polydata(path, points, verts=None, lines=None, polys=None, point_data=None,
                       cell_data=None, field_data=None):
    """Write an XML PolyData file with raw appended data. verts/lines/polys:
    lists (or 2-d arrays) of point indices per cell. Cell data follow the
    cells in VTK's order: verts, lines, polys. field_data: {name: value},
    stored as one-tuple Float64 arrays (for example the snapshot's time)."""
    path = Path(path)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    blocks, heads = [], []
    offset = 0

    def add(a, name=None):
        nonlocal offset
        a = np.ascontiguousarray(a)
        if a.dtype not in _XML_NAMES:
            a = a.astype(np.float64)
        a = a.astype(a.dtype.newbyteorder("<"), copy=False)
        ncomp = a.shape[1] if a.ndim == 2 else 1
        attrs = f'type="{_XML_NAMES[a.dtype.newbyteorder("=")]}"'
        if name:
            attrs += f' Name="{name}"'
        if ncomp > 1:
            attrs += f' NumberOfComponents="{ncomp}"'
        data = a.tobytes()
        blocks.append(np.array([len(data)], "<u4").tobytes() + data)
        tag = f'<DataArray {attrs} format="appended" offset="{offset}"/>'
        offset += 4 + len(data)
        return tag

    def cells(c):
        c = [np.asarray(x, dtype=np.int32).ravel() for x in (c if c is not None else [])]
        conn = np.concatenate(c) if c else np.zeros(0, np.int32)
        offs = np.cumsum([len(x) for x in c]).astype(np.int32)
        return len(c), conn, offs

    nv, cv, ov = cells(verts)
    nl, cl, ol = cells(lines)
    npl, cp, op = cells(polys)
    lines_xml = ['<?xml version="1.0"?>',
                 '<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">', "  <PolyData>"]
    if field_data:
        lines_xml.append("    <FieldData>")
        lines_xml += ["      " + add(np.array([float(v)]), k) for k, v in field_data.items()]
        lines_xml.append("    </FieldData>")
    lines_xml.append(f'    <Piece NumberOfPoints="{len(points)}" NumberOfVerts="{nv}" '
                     f'NumberOfLines="{nl}" NumberOfStrips="0" NumberOfPolys="{npl}">')
    for section, data in (("PointData", point_data), ("CellData", cell_data)):
        lines_xml.append(f"      <{section}>")
        lines_xml += ["        " + add(v, k) for k, v in (data or {}).items()]
        lines_xml.append(f"      </{section}>")
    lines_xml += ["      <Points>", "        " + add(points), "      </Points>"]
    for tag, n, conn, offs in (("Verts", nv, cv, ov), ("Lines", nl, cl, ol), ("Polys", npl, cp, op)):
        if n:
            lines_xml += [f"      <{tag}>", "        " + add(conn, "connectivity"),
                          "        " + add(offs, "offsets"), f"      </{tag}>"]
    lines_xml += ["    </Piece>", "  </PolyData>", '  <AppendedData encoding="raw">']
    head = ("\n".join(lines_xml) + "\n   _").encode()
    tail = b"\n  </AppendedData>\n</VTKFile>\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(head + b"".join(blocks) + tail)
    tmp.replace(path)
    return path


def write_pvd(path, entries):
    """A ParaView collection: entries = [(time, relative file name), ...]."""
    rows = "\n".join(f'    <DataSet timestep="{t:.10g}" group="" part="0" file="{f}"/>' for t, f in entries)
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")
    Path(path).write_text(text)
    return Path(path)


# ---------------------------------------------------------------- conversions

def particle_arrays(data):
    """The particle arrays of a LIGGGHTS dump, with integer ids and the
    magnitudes a colour map wants."""
    out = {}
    for name in ("id", "type"):
        if name in data:
            out[name] = np.asarray(data[name]).round().astype(np.int32)
    for name, a in data.items():
        if name in out:
            continue
        out[name] = np.asarray(a, dtype=np.float64)
        if out[name].ndim == 2 and out[name].shape[1] == 3:
            mag = np.linalg.norm(out[name], axis=1)
            if name == "v":
                out["speed"] = mag
            elif name == "f":
                out["force_magnitude"] = mag
            elif name == "omega":
                out["omega_magnitude"] = mag
    return out


def contact_arrays(points, lines, cell_data):
    """Cell arrays of the contact network, from the two sphere centres of each
    line and the force on id1 from id2: |F|, the normal part (> 0 in
    compression, along the line of centres, which is the contact normal of
    two spheres) and the tangential magnitude."""
    f = np.asarray(cell_data["force"], dtype=np.float64).reshape(-1, 3)
    ends = np.array([[ln[0], ln[-1]] for ln in lines], dtype=np.int64).reshape(-1, 2)
    if len(ends) != len(f):
        raise ValueError(f"{len(ends)} lines for {len(f)} forces")
    branch = points[ends[:, 1]] - points[ends[:, 0]]      # from id1 to id2
    length = np.linalg.norm(branch, axis=1)
    n = branch / np.where(length > 0, length, 1.0)[:, None]
    fn_signed = -(f * n).sum(axis=1)                     # id2 pushes id1 away from it: compression
    ft = f + fn_signed[:, None] * n
    out = {}
    for name in ("id1", "id2"):
        if name in cell_data:
            out[name] = np.asarray(cell_data[name]).round().astype(np.int32)
    out["force"] = f
    out["force_magnitude"] = np.linalg.norm(f, axis=1)
    out["normal_force"] = fn_signed
    out["tangential_force"] = np.linalg.norm(ft, axis=1)
    for name, a in cell_data.items():
        if name not in out:
            out[name] = np.asarray(a, dtype=np.float64)
    return out, ends


def convert_particles(src, dest, time):
    points, data = read_legacy_polydata(src)
    arrays = particle_arrays(data)
    write_xml_polydata(dest, points, verts=np.arange(len(points)).reshape(-1, 1), point_data=arrays,
                       field_data={"TimeValue": time})
    return len(points)


def convert_contacts(src, dest, time):
    d = read_xml_polydata(src)
    if "force" not in d["cell_data"]:
        raise InputFileError(src, "no cell array 'force' (expected LIGGGHTS dump local/gran/vtk)")
    cells, ends = contact_arrays(d["points"], d["lines"], d["cell_data"])
    # Each contact as its own two points, carrying its scalars as point data
    pts = d["points"][ends.ravel()]
    scalars = {k: np.repeat(v, 2) for k, v in cells.items() if np.ndim(v) == 1}
    scalars["force_magnitude_log10"] = np.log10(np.maximum(scalars["force_magnitude"], 1e-30))
    write_xml_polydata(dest, pts, lines=np.arange(len(pts)).reshape(-1, 2), point_data=scalars,
                       cell_data=cells, field_data={"TimeValue": time})
    return len(ends)


def geometry(meta, z_top):
    """Polygons of the slab, the four side walls up to z_top, and the sensors
    (from metadata.json)."""
    h = 0.5 * float(meta["parameters"]["L"])
    corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    pts, polys, wall = [], [], []
    pts += [[x, y, 0.0] for x, y in corners]
    polys.append([0, 1, 2, 3])
    wall.append(0)
    sides = {1: ("x", -h), 2: ("x", h), 3: ("y", -h), 4: ("y", h)}
    for k, (axis, c) in sides.items():
        base = len(pts)
        for u, z in ((-h, 0.0), (h, 0.0), (h, z_top), (-h, z_top)):
            pts.append([c, u, z] if axis == "x" else [u, c, z])
        polys.append([base, base + 1, base + 2, base + 3])
        wall.append(k)
    walls = (np.array(pts), polys, {"wall": np.array(wall, np.int32)})
    spts, spolys, sid = [], [], []
    for k, s in enumerate(meta.get("sensors", [])):
        a = 0.5 * float(s["size"])
        base = len(spts)
        spts += [[s["x"] + dx, s["y"] + dy, 0.0] for dx, dy in ((-a, -a), (a, -a), (a, a), (-a, a))]
        spolys.append([base, base + 1, base + 2, base + 3])
        digits = re.sub(r"\D", "", str(s["name"]))
        sid.append(int(digits) if digits else k)
    sensors = (np.array(spts).reshape(-1, 3), spolys, {"sensor": np.array(sid, np.int32)})
    return walls, sensors


def _bounding_box_top(path):
    try:
        tokens = Path(path).read_text().split()
        k = tokens.index("Z_COORDINATES")
        return float(tokens[k + 3])
    except (OSError, ValueError, IndexError):
        return None


def snapshots(rundir):
    """[(kind, label, time_s, source path)] of the LIGGGHTS VTK files of a
    run, in time order: the named snapshots of metadata.json and periodic
    files particles.<step>.vtk / contacts.<step>.vtp."""
    rundir = Path(rundir)
    meta_path = rundir / "metadata.json"
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise InputFileError(meta_path, f"cannot read: {e}") from None
    raw = rundir / "raw"
    if not meta.get("vtk") and not (raw / "vtk").is_dir():
        return meta, []
    if not isinstance(meta.get("dt_s"), (int, float)):
        raise InputFileError(meta_path, "no time step dt_s: the snapshots' times are unknown")
    dt = float(meta["dt_s"])
    start = int(meta.get("drop_start_step", 0))
    steps = {"before": start, "peak": (meta.get("peak_slab") or {}).get("step"),
             "end": (meta.get("end") or {}).get("step")}
    out = []
    for label, files in (meta.get("vtk") or {}).items():
        if steps.get(label) is None:
            continue
        for f in files:
            kind = "particles" if f.endswith(".vtk") else "contacts"
            out.append((kind, label, time_of_step(int(steps[label]), dt, start, meta.get("sink")), raw / f))
    vtkdir = raw / "vtk"
    if vtkdir.is_dir():
        for p in sorted(vtkdir.iterdir()):
            m = _PERIODIC.match(p.name)
            if m:
                out.append((m.group(1), f"{int(m.group(2)):09d}",
                            time_of_step(int(m.group(2)), dt, start, meta.get("sink")), p))
    out.sort(key=lambda s: (s[2], s[0]))
    return meta, out


OPEN_SCRIPT = "open_in_paraview.py"


def write_paraview_files(rundir, renderer=None):
    """Convert a run's VTK snapshots (docs/paraview.md); returns the paths
    written, [] when the run has none (vtk=0)."""
    rundir = Path(rundir)
    meta, snaps = snapshots(rundir)
    vtkdir = rundir / "raw" / "vtk"
    if not snaps or not vtkdir.is_dir():
        return []
    written, series = [], {"particles": [], "contacts": []}
    z_top = None
    for kind, label, t, src in snaps:
        if not src.is_file():
            raise InputFileError(src, "listed in metadata.json but missing")
        dest = vtkdir / "xml" / f"{kind}_{label}.vtp"
        (convert_particles if kind == "particles" else convert_contacts)(src, dest, t)
        series[kind].append((t, f"xml/{dest.name}"))
        written.append(dest)
        if kind == "particles":
            top = _bounding_box_top(src.with_name(src.stem + "_boundingBox.vtk"))
            z_top = max(z_top or 0.0, top or 0.0)
    for kind, entries in series.items():
        if entries:
            written.append(write_pvd(vtkdir / f"{kind}.pvd", entries))
    if not z_top:
        z_top = float(meta.get("block_start_z_m", 1.0)) + float(meta.get("block_radius_m", 0.0))
    walls, sensors = geometry(meta, z_top)
    written.append(write_xml_polydata(vtkdir / "walls.vtp", walls[0], polys=walls[1], cell_data=walls[2]))
    if sensors[1]:
        written.append(write_xml_polydata(vtkdir / "sensors.vtp", sensors[0], polys=sensors[1],
                                          cell_data=sensors[2]))
    if renderer is not None and Path(renderer).is_file():
        script = vtkdir / OPEN_SCRIPT
        script.write_text("# Written by scripts/rockshed-post vtk: opens this run folder in ParaView\n"
                          "#   paraview raw/vtk/open_in_paraview.py   (or pvpython it, or Tools >\n"
                          "#   Python Shell > Run Script). A copy of scripts/rockshed/render_paraview.py.\n"
                          f"ROCKSHED_VTK_DIR = {str(vtkdir.resolve())!r}\n\n" + Path(renderer).read_text())
        written.append(script)
    return written
