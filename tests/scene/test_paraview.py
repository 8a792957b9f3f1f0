"""ParaView pictures and files of a run (scripts/render_case.sh,
scripts/render_paraview.py, scripts/rockshed/vtkfiles.py; docs/paraview.md).

One tiny case with render=1 and periodic snapshots (vtk_dt), then checks that
the pictures are real pictures of that snapshot, that the .pvd collections
carry the snapshots' real times, that render_case.sh --movie makes a movie
of one frame per periodic snapshot with its time drawn on it (and of a block
of many spheres), and how run_case.sh and render_case.sh behave without VTK
files, without periodic snapshots or without a run folder.

pvbatch (Debian paraview) and Xvfb (Debian xvfb) are required: scripts/
setup.sh installs them, so their absence fails these tests instead of
skipping them, which would hide a broken setup.
"""

import base64
import io
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from matplotlib import image as mpimg
from PIL import Image

from conftest import REPO, TINY_BED, Case, run_case, run_on_tiny_bed

sys.path.insert(0, str(REPO / "scripts"))
from rockshed import vtkfiles  # noqa: E402
from rockshed.readers import time_of_step  # noqa: E402

RENDER_CASE = REPO / "scripts" / "render_case.sh"
# t_max short (the pictures are at the peak, about 7 ms); slab_tmax 0.03 s
# with vtk_dt 0.01 s gives four periodic snapshots (t = 0 included)
DROP = ["block_radius=0.15", "block_mass=36", "h=0.2", "t_max=0.05", "rest_v=0.01", "alpha_block=0.5"]
SNAPS = ["vtk_dt=0.01", "slab_tmax=0.03"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _require_paraview():
    pvbatch = os.environ.get("ROCKSHED_PVBATCH", "pvbatch")
    missing = []
    if not shutil.which(pvbatch):
        missing.append(f"{pvbatch} (Debian package paraview)")
    if not os.environ.get("DISPLAY") and not shutil.which("Xvfb"):
        missing.append("Xvfb, no DISPLAY either (Debian package xvfb)")
    if missing:
        pytest.fail(f"ParaView rendering needs {' and '.join(missing)}: scripts/setup.sh installs them "
                    "(apt-get install paraview xvfb)", pytrace=False)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, cache):
    """The tiny case run with render=1 and vtk_dt: pictures and .pvd files."""
    _require_paraview()
    out = tmp_path_factory.mktemp("paraview") / "tiny_render"
    proc = run_case(out, TINY_BED + DROP + SNAPS + ["render=1"], cache)
    figs = out / "figures"
    if not (figs / "paraview_render.json").is_file():
        log = figs / "render.log"
        pytest.fail("run_case.sh render=1 wrote no ParaView figures:\n"
                    + "\n".join(l for l in proc.stderr.splitlines() if "ParaView" in l)
                    + (f"\n{log}:\n{log.read_text()[-3000:]}" if log.is_file() else ""), pytrace=False)
    case = Case(out, proc)
    case.render = json.loads((figs / "paraview_render.json").read_text())
    case.vtk = out / "raw" / "vtk"
    return case


def _render_case(args, cwd):
    return subprocess.run([str(RENDER_CASE), *args], capture_output=True, text=True, timeout=120, cwd=cwd)


def _listing(path):
    return sorted(str(p.relative_to(path)) for p in path.rglob("*"))


# ---------------------------------------------------------------- the pictures

@pytest.mark.parametrize("name", ["force_chains.png", "particles_peak.png"])
def test_picture_is_a_png_with_something_drawn(rendered, name):
    path = rendered.path / "figures" / name
    assert path.read_bytes()[:8] == PNG_MAGIC, f"{path} is not a PNG"
    img = mpimg.imread(path)[..., :3]                 # floats in [0, 1]; alpha dropped
    h, w = img.shape[:2]
    assert 600 <= w <= 4000 and 300 <= h <= 4000, f"{name}: {w} x {h} pixels"
    assert img.std() > 0.05, f"{name}: nearly uniform (pixel standard deviation {img.std():.3g})"
    # the background is the commonest colour; a picture mostly of background
    # with a caption is as useless as a blank one
    colours, counts = np.unique(img.reshape(-1, 3), axis=0, return_counts=True)
    background = colours[counts.argmax()]
    drawn = np.abs(img - background).max(axis=2) > 0.02
    assert drawn.mean() > 0.1, f"{name}: only {drawn.mean():.1%} of the pixels differ from the background"


def test_pictures_are_at_the_peak_snapshot(rendered):
    info, meta = rendered.render, rendered.meta
    assert info["time_s"] == pytest.approx(meta["peak_slab"]["time_s"], rel=1e-9, abs=1e-12)


def test_block_is_drawn_where_the_time_series_has_it(rendered):
    info, ts = rendered.render, rendered.ts
    t = rendered.meta["peak_slab"]["time_s"]
    k = int(np.abs(ts["time"] - t).argmin())
    # the VTK file holds 6 significant digits; the nearest row may be off the
    # snapshot's time by part of an output interval, during which the block moves
    tol = 2e-5 + abs(ts["block_vz"][k]) * abs(ts["time"][k] - t)
    assert info["block_centre_m"][2] == pytest.approx(ts["block_z"][k], abs=tol), (t, ts["time"][k])
    assert info["block_centre_m"][0] == pytest.approx(ts["block_x"][k], abs=1e-3)
    assert info["block_centre_m"][1] == pytest.approx(ts["block_y"][k], abs=1e-3)
    assert info["block_radius_m"] == pytest.approx(rendered.meta["block_radius_m"], rel=1e-6)
    assert info["half_L_m"] == pytest.approx(0.5 * rendered.meta["parameters"]["L"], rel=1e-9)


def _liggghts_contacts(path):
    """Cell arrays of LIGGGHTS' dump local/gran/vtk file, text or inline
    binary (the drop deck's; base64 of a UInt32 byte count and the Float64
    values), decoded here rather than by the converter under test."""
    root = ET.parse(path).getroot()
    assert root.get("header_type", "UInt32") == "UInt32"

    def values(a):
        if a.get("format") == "binary":
            block = base64.b64decode("".join(a.text.split()))
            size = int(np.frombuffer(block, "<u4", 1)[0])
            assert a.get("type") == "Float64" and len(block) == 4 + size
            return np.frombuffer(block, "<f8", size // 8, 4)
        return np.array(a.text.split(), dtype=float)

    cells = {a.get("Name"): values(a) for a in root.iter("DataArray") if a.get("Name") in ("id1", "id2", "force")}
    cells["force"] = cells["force"].reshape(-1, 3)
    return cells


def test_the_snapshots_are_binary(rendered):
    for name in ("before_particles.vtk", "peak_particles.vtk", "end_particles.vtk"):
        assert (rendered.vtk / name).read_bytes().split(b"\n")[2] == b"BINARY", name
    for name in ("before_contacts.vtp", "peak_contacts.vtp"):
        assert b'format="binary"' in (rendered.vtk / name).read_bytes(), name


def test_text_and_binary_snapshots_read_alike(tmp_path, tiny_bed):
    """The converter's readers on one state written by LIGGGHTS as text and
    as binary: the same arrays (positions to the 6 digits of the text)."""
    fields = "id type radius x y z vx vy vz fx fy fz omegax omegay omegaz"
    rc, out = run_on_tiny_bed(tiny_bed, tmp_path, f"""include ${{inputs}}/lib/walls.lmp
fix integ all nve/sphere
compute pgl all pair/gran/local pos id force delta
run 0
write_dump all custom/vtk {tmp_path}/p_text.vtk {fields}
write_dump all custom/vtk {tmp_path}/p_bin.vtk {fields} modify binary yes
write_dump all local/gran/vtk {tmp_path}/c_text.vtp pgl
write_dump all local/gran/vtk {tmp_path}/c_bin.vtp pgl modify binary yes""", "atoms")
    assert rc == 0, out[-2000:]
    pt, dt_ = vtkfiles.read_legacy_polydata(tmp_path / "p_text.vtk")
    pb, db = vtkfiles.read_legacy_polydata(tmp_path / "p_bin.vtk")
    assert pb.shape == pt.shape and len(pt) > 100
    np.testing.assert_allclose(pb, pt, rtol=1e-5, atol=1e-5)
    assert sorted(db) == sorted(dt_) == ["f", "id", "omega", "radius", "type", "v"]
    for k in dt_:
        np.testing.assert_allclose(db[k], dt_[k], rtol=1e-9, atol=1e-12 * max(1.0, np.abs(dt_[k]).max()))
    ct = vtkfiles.read_xml_polydata(tmp_path / "c_text.vtp")
    cb = vtkfiles.read_xml_polydata(tmp_path / "c_bin.vtp")
    assert len(cb["lines"]) == len(ct["lines"]) > 100
    np.testing.assert_allclose(cb["points"], ct["points"], rtol=1e-9)
    raw = _liggghts_contacts(tmp_path / "c_bin.vtp")
    for k in ("id1", "id2", "force", "delta"):
        np.testing.assert_allclose(cb["cell_data"][k], ct["cell_data"][k], rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(cb["cell_data"]["force"], raw["force"])


def test_colour_range_ends_at_the_largest_contact_force(rendered):
    raw = _liggghts_contacts(rendered.vtk / "peak_contacts.vtp")
    fmax = np.linalg.norm(raw["force"], axis=1).max()
    info = rendered.render
    assert info["fmax_N"] == pytest.approx(fmax, rel=1e-12)
    assert info["contacts"] == len(raw["force"])
    assert 0 < info["fmin_N"] < info["fmax_N"]


# ---------------------------------------------------------------- the ParaView-ready files

def _pvd(path):
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection", path
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def _vtp(path):
    """(root of the XML header, {(section, name): array}) of a PolyData file
    with raw appended data (UInt32 block sizes), decoded here rather than by
    the converter under test."""
    raw = path.read_bytes()
    k = raw.index(b"<AppendedData")
    data = raw[raw.index(b"_", raw.index(b">", k)) + 1:]
    root = ET.fromstring(raw[:k] + b"</VTKFile>")
    dtypes = {"Int32": "<i4", "Float32": "<f4", "Float64": "<f8"}
    arrays = {}
    for section in root.iter():
        for a in section.findall("DataArray"):
            off = int(a.get("offset"))
            size = int(np.frombuffer(data, "<u4", 1, off)[0])
            v = np.frombuffer(data[off + 4:off + 4 + size], dtypes[a.get("type")])
            arrays[(section.tag, a.get("Name"))] = v.reshape(-1, int(a.get("NumberOfComponents", "1")))
    return root, arrays


@pytest.mark.parametrize("kind", ["particles", "contacts"])
def test_pvd_lists_the_snapshots_at_their_real_times(rendered, kind):
    meta, vtk = rendered.meta, rendered.vtk
    entries = _pvd(vtk / f"{kind}.pvd")
    times = [t for t, _ in entries]
    assert times == sorted(times), "the time slider wants the data sets in time order"
    for _, f in entries:
        assert (vtk / f).is_file(), f"{kind}.pvd lists {f}, which does not exist"
    by_file = {f: t for t, f in entries}
    dt, start = meta["dt_s"], meta.get("drop_start_step", 0)
    approx = lambda x: pytest.approx(x, rel=1e-9, abs=1e-12)   # the .pvd has 10 digits
    assert by_file[f"xml/{kind}_before.vtp"] == 0
    assert by_file[f"xml/{kind}_peak.vtp"] == approx(meta["peak_slab"]["time_s"])
    if kind == "particles":                     # drop.lmp writes no contacts at the end
        assert by_file["xml/particles_end.vtp"] == approx(meta["end"]["time_s"])
    ext = "vtk" if kind == "particles" else "vtp"
    steps = sorted(int(m.group(1)) for p in vtk.iterdir()
                   if (m := re.fullmatch(rf"{kind}\.(\d+)\.{ext}", p.name)))
    assert len(steps) >= 3, f"vtk_dt=0.01 up to slab_tmax=0.03 wrote {kind} at steps {steps}"
    periodic = {int(m.group(1)): t for f, t in by_file.items() if (m := re.search(r"_(\d+)\.vtp$", f))}
    assert sorted(periodic) == steps
    for step, t in periodic.items():
        # after the sink its steps are longer (docs/scene.md "The sink")
        assert t == approx(time_of_step(step, dt, start, meta.get("sink")))
    p = meta["parameters"]
    assert max(periodic.values()) <= p["slab_tmax"] + 2 * max(dt, meta.get("dt_sink_s") or 0)
    # every vtk_dt of simulated time: at the impact's step every n_vtk steps,
    # after the sink every as many of its longer steps as make vtk_dt (the
    # dump's interval set anew there; the first one after it comes at a
    # multiple of that interval, so at most one vtk_dt after the last before)
    sink = meta.get("sink")
    n_vtk = int(np.floor(p["vtk_dt"] / dt + 0.5))
    before = [s for s in steps if not sink or s <= sink["step"]]
    for a, b in zip(before, before[1:]):
        assert b - a == n_vtk, (a, b, n_vtk)
    t = [periodic[s] for s in steps]
    dt_long = max(dt, meta.get("dt_sink_s") or 0)
    for a, b, ta, tb in zip(steps, steps[1:], t, t[1:]):
        across = sink is not None and a <= sink["step"] < b
        assert tb - ta <= p["vtk_dt"] + 2 * dt_long, (a, b, ta, tb)
        if not across:
            assert tb - ta == pytest.approx(p["vtk_dt"], abs=2 * dt_long), (a, b, ta, tb)


def test_converted_contacts_have_integer_ids_and_force_magnitudes(rendered):
    root, arrays = _vtp(rendered.vtk / "xml" / "contacts_peak.vtp")
    assert root.get("type") == "PolyData" and root.get("version") == "0.1"
    header = {(s.tag, a.get("Name")): a.get("type") for s in root.iter() for a in s.findall("DataArray")}
    for name in ("id1", "id2"):
        assert header[("CellData", name)] == "Int32", name
    for name in ("force_magnitude", "normal_force", "tangential_force", "delta"):
        assert ("CellData", name) in header and ("PointData", name) in header, name
    assert arrays[("CellData", "force")].shape[1] == 3
    raw = _liggghts_contacts(rendered.vtk / "peak_contacts.vtp")
    assert np.array_equal(arrays[("CellData", "id1")].ravel(), raw["id1"])
    assert np.array_equal(arrays[("CellData", "id2")].ravel(), raw["id2"])
    fm = arrays[("CellData", "force_magnitude")].ravel()
    assert fm == pytest.approx(np.linalg.norm(raw["force"], axis=1), rel=1e-12)
    assert fm.max() == pytest.approx(rendered.render["fmax_N"], rel=1e-12)


def test_converted_particles_have_integer_ids(rendered):
    root, arrays = _vtp(rendered.vtk / "xml" / "particles_peak.vtp")
    header = {a.get("Name"): a.get("type") for a in root.iter("DataArray")}
    assert header["id"] == "Int32" and header["type"] == "Int32"
    ids = arrays[("PointData", "id")].ravel()
    assert len(ids) == rendered.meta["particles"] + 1          # the soil and the block
    assert sorted(ids) == list(range(1, len(ids) + 1))
    for name in ("walls.vtp", "sensors.vtp"):
        assert (rendered.vtk / name).is_file(), name


# ---------------------------------------------------------------- the movie (render_case.sh --movie)

def _avi(path):
    """(frames the AVI main header announces, its width and height, [the
    bytes of each video frame]) of an AVI file, read chunk by chunk (RIFF
    lists nested), here rather than by the library that wrote it."""
    data = path.read_bytes()
    assert data[:4] == b"RIFF" and data[8:12] == b"AVI ", f"{path} is not an AVI file"
    header, frames = {}, []

    def walk(start, end):
        i = start
        while i + 8 <= end:
            cid, size = data[i:i + 4], int.from_bytes(data[i + 4:i + 8], "little")
            body = data[i + 8:i + 8 + size]
            if cid == b"LIST":
                walk(i + 12, i + 8 + size)
            elif cid == b"avih":
                header["frames"], header["width"], header["height"] = (
                    int.from_bytes(body[k:k + 4], "little") for k in (16, 32, 36))
            elif cid[2:] == b"dc" and size:          # a compressed video frame of stream 00
                frames.append(body)
            i += 8 + size + (size & 1)

    walk(12, len(data))
    return header["frames"], header["width"], header["height"], frames


def _periodic_steps(vtk):
    """The steps of LIGGGHTS' own periodic particle snapshots (vtk_dt)."""
    return sorted(int(m.group(1)) for p in vtk.iterdir() if (m := re.fullmatch(r"particles\.(\d+)\.vtk", p.name)))


class Movie:
    def __init__(self, run, proc):
        self.proc = proc
        figs = run / "figures"
        self.info = json.loads((figs / "impact_movie.json").read_text())
        self.announced, self.width, self.height, jpegs = _avi(figs / "impact.avi")
        self.frames = [np.asarray(Image.open(io.BytesIO(j)).convert("RGB"), dtype=float) / 255 for j in jpegs]


def _make_movie(run):
    p = _render_case(["--movie", str(run)], cwd=run)
    log = run / "figures" / "movie.log"
    assert p.returncode == 0, p.stderr + (log.read_text(errors="replace")[-3000:] if log.is_file() else "")
    assert p.stdout.strip() == str(run / "figures" / "impact.avi"), p.stdout
    return Movie(run, p)


@pytest.fixture(scope="module")
def movie(rendered):
    """render_case.sh --movie on the rendered case (its periodic snapshots)."""
    return _make_movie(rendered.path)


def test_movie_has_one_frame_per_periodic_snapshot(movie, rendered):
    """As many frames in the AVI as LIGGGHTS wrote periodic snapshots, at
    their steps and times (mutant tried: the last frame left out fails)."""
    steps = _periodic_steps(rendered.vtk)
    assert len(steps) >= 3, steps
    assert len(movie.frames) == movie.announced == len(steps), (len(movie.frames), movie.announced, steps)
    assert movie.info["steps"] == steps
    meta = rendered.meta
    for step, t in zip(steps, movie.info["times_s"]):
        assert t == pytest.approx(time_of_step(step, meta["dt_s"], meta.get("drop_start_step", 0), meta.get("sink")),
                                  rel=1e-9, abs=1e-12)
    for f in movie.frames:
        assert f.shape == (movie.height, movie.width, 3) == (720, 1280, 3)


def test_movie_frames_show_the_impact(movie):
    first, last = movie.frames[0], movie.frames[-1]
    for k, img in enumerate(movie.frames):
        rgb = (img * 255).round().astype(np.int64)
        packed = (rgb[..., 0] << 16 | rgb[..., 1] << 8 | rgb[..., 2]).ravel()
        mode = np.bincount(packed).argmax()          # the commonest colour: the background
        background = np.array([mode >> 16, (mode >> 8) & 255, mode & 255]) / 255
        drawn = np.abs(img - background).max(axis=2) > 0.05
        assert drawn.mean() > 0.1, f"frame {k}: only {drawn.mean():.1%} of the pixels differ from the background"
    # the block has hit the soil and the forces have changed between the release and the last frame
    changed = np.abs(first - last).max(axis=2) > 0.2
    assert changed.mean() > 0.01, f"the first and last frames differ in {changed.mean():.2%} of the pixels"


def test_movie_draws_each_frame_time(movie):
    """The time since the release, in the band above the bed that nothing
    else is drawn in (the top left): text there in every frame, and other
    text in every frame whose time differs (mutants tried: one time on every
    frame, no time: both fail)."""
    bands = [f[:48, :560].min(axis=2) for f in movie.frames]
    for k, band in enumerate(bands):
        assert (band < 0.5).sum() > 300, f"frame {k}: no text at the top left"
    times = movie.info["times_s"]
    for k in range(1, len(bands)):
        if times[k] != times[k - 1]:
            assert (np.abs(bands[k] - bands[k - 1]) > 0.3).sum() > 50, \
                f"frames {k} and {k + 1} (t = {times[k - 1]} and {times[k]} s) have the same text at the top left"


def test_movie_draws_every_sphere_of_a_block_of_many(movie, rendered, tmp_path):
    """A block of 27 type-2 spheres (a 3 x 3 x 3 cube of spheres of a third
    of the block's radius put in place of its one sphere in every frame):
    the movie finds them all and draws each as a sphere of its radius
    (mutant tried: the block's glyphs at their default mode, which samples
    the points, fails)."""
    run = tmp_path / "cube"
    shutil.copytree(rendered.path, run, ignore=shutil.ignore_patterns("figures"))
    n = 0
    for f in sorted((run / "raw" / "vtk" / "xml").glob("particles_[0-9]*.vtp")):
        d = vtkfiles.read_xml_polydata(f)
        pd = d["point_data"]
        k = int(np.flatnonzero(pd["type"] == 2)[0])
        r = pd["radius"][k] / 3
        offsets = 2 * r * np.array([(i, j, l) for i in (-1, 0, 1) for j in (-1, 0, 1) for l in (-1, 0, 1)], float)
        keep = np.flatnonzero(pd["type"] != 2)
        points = np.concatenate([d["points"][keep], d["points"][k] + offsets])
        arrays = {}
        for name, a in pd.items():
            extra = np.repeat(a[k:k + 1], 27, axis=0)
            if name == "radius":
                extra[:] = r
            if name == "id":
                extra = a.max() + np.arange(27, dtype=a.dtype)
            arrays[name] = np.concatenate([a[keep], extra])
        vtkfiles.write_xml_polydata(f, points, verts=np.arange(len(points)).reshape(-1, 1), point_data=arrays,
                                    field_data={"TimeValue": 0.0})
        n += 1
    assert n == movie.info["frames"]
    cube = _make_movie(run)
    assert cube.info["block_atoms"] == [27] * n
    assert cube.info["block_radius_max_m"] == pytest.approx(rendered.meta["block_radius_m"] / 3, rel=1e-6)
    one = movie.info["block_glyph_cells"]
    assert cube.info["block_glyph_cells"] == [27 * c for c in one], (cube.info["block_glyph_cells"], one)
    assert len(cube.frames) == n


def test_a_corner_first_cube_in_the_pictures_and_the_movie(tmp_path, cache):
    """A real shaped block (issue 27): the tiny drop of a cube of 27 spheres,
    corner first. The stills frame the whole body (the picture's top is the
    top of its highest sphere, not its centre plus one sphere's radius), and
    the movie draws its 27 spheres in every frame."""
    run = tmp_path / "cube"
    run_case(run, TINY_BED + DROP + SNAPS + ["render=1", "block_shape=cube", "block_spheres=3",
                                             "block_orientation=corner"], cache)
    info = json.loads((run / "figures" / "paraview_render.json").read_text())
    d = vtkfiles.read_xml_polydata(run / "raw" / "vtk" / "xml" / "particles_peak.vtp")
    body = d["point_data"]["type"] == 2
    assert body.sum() == 27
    top = float((d["points"][body, 2] + d["point_data"]["radius"][body]).max())
    assert info["block_top_m"] == pytest.approx(top, abs=1e-6)
    movie = _make_movie(run)
    assert movie.info["block_atoms"] == [27] * len(_periodic_steps(run / "raw" / "vtk"))
    assert len(movie.frames) == movie.announced == movie.info["frames"]


def test_movie_refused_without_periodic_snapshots(tiny, tmp_path):
    """The tiny case of conftest.py ran with vtk_dt=0 (the default): no
    frames. Refused before ParaView starts, naming vtk_dt and the command
    that runs the case again with them, which run_case.sh accepts (mutant
    tried: the driver's check of the periodic snapshots removed fails, with
    ParaView's failure instead)."""
    assert tiny.meta["parameters"]["vtk_dt"] == 0 and (tiny.path / "raw" / "vtk").is_dir()
    before = _listing(tiny.path)
    p = _render_case(["--movie", str(tiny.path)], cwd=tmp_path)
    assert p.returncode == 2, p
    assert "vtk_dt=0" in p.stderr and "no periodic VTK frames" in p.stderr, p.stderr
    rerun = next(l.strip() for l in p.stderr.splitlines() if l.strip().startswith("scripts/run_case.sh "))
    assert f"scripts/render_case.sh --movie {tiny.path}-movie" in p.stderr, p.stderr
    words = rerun.split()
    assert words[1] == f"{tiny.path}-movie" and "vtk_dt=0.002" in words, rerun
    check = subprocess.run([str(REPO / "scripts" / "run_case.sh"), "--check", *words[2:]], capture_output=True,
                           text=True, timeout=120, cwd=tmp_path)
    assert check.returncode == 0, check.stderr
    assert re.search(r"VTK on \(\d+ snapshots", check.stdout + check.stderr), check.stdout + check.stderr
    assert _listing(tiny.path) == before, "a refused movie writes nothing"


# ---------------------------------------------------------------- a stale DISPLAY

def _x_server_on(n):
    """Whether a local X server listens on display :N (its socket, abstract or file)."""
    if os.path.exists(f"/tmp/.X11-unix/X{n}"):
        return True
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        try:
            s.connect(f"\0/tmp/.X11-unix/X{n}")
            return True
        except OSError:
            return False


def test_stale_display_falls_back_to_its_own_xvfb(rendered, tmp_path):
    """DISPLAY set to a display no X server answers (issue 28: the render
    failed twice): render_case.sh says so and renders in its own Xvfb."""
    n = next(n for n in range(97, 200) if not _x_server_on(n))
    run = tmp_path / "run"
    shutil.copytree(rendered.path, run)
    shutil.rmtree(run / "figures")
    env = dict(os.environ, DISPLAY=f":{n}")
    p = subprocess.run([str(RENDER_CASE), str(run)], capture_output=True, text=True, timeout=180,
                       cwd=tmp_path, env=env)
    assert p.returncode == 0, p.stderr + (run / "figures" / "render.log").read_text()[-2000:]
    assert f"DISPLAY=:{n} does not answer" in p.stderr and "Xvfb of its own" in p.stderr, p.stderr
    assert "failed twice" not in p.stderr, p.stderr     # a first attempt may fail (the retry of docs/paraview.md)
    for name in ("force_chains.png", "particles_peak.png"):
        assert (run / "figures" / name).read_bytes()[:8] == PNG_MAGIC


# ---------------------------------------------------------------- without VTK files, without a run folder

def test_render_without_vtk_warns_and_the_case_finishes(tmp_path, cache):
    out = tmp_path / "novtk"
    p = run_case(out, TINY_BED + DROP + ["vtk=0", "render=1"], cache)
    assert "warning: no ParaView figures" in p.stderr and "vtk=0" in p.stderr, p.stderr
    assert (out / "DONE").is_file()
    assert not (out / "figures" / "force_chains.png").exists()
    # and no movie: the command to run it again asks for the snapshots back
    p = _render_case(["--movie", str(out)], cwd=tmp_path)
    assert p.returncode == 2, p
    assert "vtk=0" in p.stderr and "vtk_dt" in p.stderr, p.stderr
    rerun = next(l.strip() for l in p.stderr.splitlines() if l.strip().startswith("scripts/run_case.sh "))
    assert "vtk=1" in rerun.split() and "vtk=0" not in rerun.split(), rerun
    assert not (out / "figures" / "impact.avi").exists()


def test_render_case_refuses_a_folder_that_is_not_a_run(tmp_path):
    (tmp_path / "notes.txt").write_text("not a run\n")
    p = _render_case([str(tmp_path)], cwd=tmp_path)
    assert p.returncode == 2, p
    assert "not a run folder" in p.stderr and str(tmp_path) in p.stderr, p.stderr
    assert _listing(tmp_path) == ["notes.txt"]


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_render_case_help(tmp_path, flag):
    p = _render_case([flag], cwd=tmp_path)
    assert p.returncode == 0, p
    assert "Usage" in p.stdout and "render_case.sh RUNDIR" in p.stdout, p.stdout
    assert "render_case.sh --movie RUNDIR" in p.stdout and "vtk_dt" in p.stdout, p.stdout
    assert "Examples" in p.stdout and " s " in p.stdout, "examples and the expected time"
    assert p.stderr == ""
    assert _listing(tmp_path) == []
