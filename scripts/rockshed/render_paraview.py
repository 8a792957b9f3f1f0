"""Force chains and particles of a run folder, rendered by ParaView.

  pvbatch scripts/rockshed/render_paraview.py RUNDIR [--size W H]
      writes RUNDIR/figures/force_chains.png and particles_peak.png at the
      peak slab load (scripts/render_case.sh starts it under Xvfb: drivers/render.py)
  pvbatch scripts/rockshed/render_paraview.py RUNDIR --movie [--size W H]
      writes RUNDIR/figures/impact.avi, the periodic snapshots (vtk_dt) as a
      movie, and impact_movie.json (scripts/render_case.sh --movie)

Reads the files of scripts/rockshed-post vtk (raw/vtk/xml/, walls.vtp);
docs/paraview.md has the conventions. The same file, copied to
raw/vtk/open_in_paraview.py, opens a run in the ParaView GUI with its time
slider: there ROCKSHED_VTK_DIR is set at the top and nothing is rendered.
"""

import json
import math
import os
import re
import sys
import time

from paraview.simple import (Calculator, CreateView,
                             GetAnimationScene, GetColorTransferFunction,
                             GetOpacityTransferFunction, GetScalarBar, Glyph, Clip,
                             PVDReader, RenameSource, Render, SaveScreenshot,
                             Show, Text, Threshold, Tube, UpdatePipeline,
                             XMLPolyDataReader, Box, GetActiveViewOrCreate, ExtractSurface, Hide)

FORCE = "force_magnitude"
DECADES = 3.9          # colour range of |F|: [F_max / 10^3.9, F_max] (10 N to 80 kN at the peak of a 10 m drop)
CHAIN_3D = 0.4         # 3D view: contacts above this fraction of the log range (about 300 N there)
BLOCK_COLOUR = [0.55, 0.55, 0.6]
SLAB_COLOUR = [0.62, 0.6, 0.55]


def _reader(path, name):
    r = XMLPolyDataReader(FileName=[path]) if path.endswith(".vtp") else PVDReader(FileName=path)
    RenameSource(name, r)
    return r


def _threshold(src, array, lo, hi, assoc="POINTS"):
    t = Threshold(Input=src)
    t.Scalars = [assoc, array]
    # 5.11 names; older ones had ThresholdRange
    if hasattr(t, "LowerThreshold"):
        t.LowerThreshold, t.UpperThreshold = lo, hi
        t.ThresholdMethod = "Between"
    else:
        t.ThresholdRange = [lo, hi]
    return t


def _spheres(src, resolution=16):
    """Sphere glyphs of the particles' own radius: the glyph has radius 0.5,
    scaled by the radius array times 2."""
    g = Glyph(Input=src, GlyphType="Sphere")
    g.ScaleArray = ["POINTS", "radius"]
    g.ScaleFactor = 2.0
    g.GlyphMode = "All Points"
    g.GlyphType.ThetaResolution = resolution
    g.GlyphType.PhiResolution = resolution
    return g


def _force_lut(fmin, fmax):
    lut = GetColorTransferFunction(FORCE)
    lut.ApplyPreset("Cool to Warm", True)
    lut.AutomaticRescaleRangeMode = "Never"
    lut.RescaleTransferFunction(fmin, fmax)
    lut.UseLogScale = 1
    GetOpacityTransferFunction(FORCE).RescaleTransferFunction(fmin, fmax)
    return lut


def _chains(contacts, fmin, fmax, r_thin, r_thick, fixed=False):
    """Tubes of the contact network, width and colour by |F| on a log scale.
    The tube radius grows linearly with the clamped log10|F| from r_thin at
    fmin to r_thick at fmax. FIXED: the radius computed here, the same for
    a force in every snapshot of a movie, instead of the filter's mapping of
    the data's own range, which gives the thinnest tube to the weakest force
    shown (in a movie frame without fmax or fmin, a width of its own)."""
    c = Calculator(Input=contacts)
    lo, hi = math.log10(fmin), math.log10(fmax)
    clamped = f"max(min(log10({FORCE}), ({hi})), ({lo}))"
    if fixed:
        c.ResultArrayName = "tube_radius"
        c.Function = f"{r_thin} + {r_thick - r_thin} * ({clamped} - ({lo})) / {hi - lo}"
    else:
        # the filter maps the data's range to [r_thin, r_thin*factor]: pin the
        # range with the clamp (both ends present in the peak's network)
        c.ResultArrayName = "tube_scalar"
        c.Function = clamped
    t = Tube(Input=ExtractSurface(Input=c))
    t.Scalars = ["POINTS", c.ResultArrayName]
    t.Vectors = [None, ""]
    t.VaryRadius = "By Absolute Scalar" if fixed else "By Scalar"
    t.Radius = r_thin
    if not fixed:
        t.RadiusFactor = r_thick / r_thin
    t.NumberofSides = 10
    t.Capping = 1
    return t


def _show_chains(pic, tubes, lut):
    d = pic.show(tubes)
    d.ColorArrayName = ["POINTS", FORCE]
    d.LookupTable = lut
    d.Specular = 0.2
    return d


class Picture:
    """One picture in the one render view: ParaView opens an X window per
    view, and under Xvfb a window sometimes fails to open, so every picture
    reuses the same view. What a picture shows is hidden again by clear()."""

    def __init__(self, view, w, h):
        self.view, self.shown, self.bars = view, [], []
        view.ViewSize = [w, h]
        if hasattr(view, "UseColorPaletteForBackground"):
            view.UseColorPaletteForBackground = 0
        view.Background = [1, 1, 1]
        view.OrientationAxesVisibility = 0

    def show(self, src):
        self.shown.append(src)
        return Show(src, self.view)

    def scalar_bar(self, lut, title, position=(0.9, 0.15)):
        bar = GetScalarBar(lut, self.view)
        bar.Title = title
        bar.ComponentTitle = ""
        bar.TitleColor = bar.LabelColor = [0, 0, 0]
        bar.TitleFontSize = 18
        bar.LabelFontSize = 15
        bar.RangeLabelFormat = "%.2g"
        bar.AddRangeLabels = 1
        bar.ScalarBarLength = 0.7
        bar.WindowLocation = "Any Location"
        bar.Position = list(position)
        bar.Visibility = 1
        self.bars.append(bar)

    def axes(self, section):
        g = self.view.AxesGrid
        g.Visibility = 1
        g.ShowGrid = 0
        if section:              # seen from -y: the frame behind, x and z labels only
            g.FacesToRender, g.AxesToLabel = 16, 1 | 4
        else:
            g.FacesToRender, g.AxesToLabel = 63, 63
        g.XTitle, g.YTitle, g.ZTitle = "x (m)", "y (m)", "z (m)"
        for k in ("XTitleColor", "YTitleColor", "ZTitleColor", "XLabelColor", "YLabelColor", "ZLabelColor",
                  "GridColor"):
            setattr(g, k, [0.1, 0.1, 0.1])
        g.XTitleFontSize = g.YTitleFontSize = g.ZTitleFontSize = 16
        g.XLabelFontSize = g.YLabelFontSize = g.ZLabelFontSize = 14

    def caption(self, text, where="Lower Left Corner", size=15):
        d = self.show(Text(Text=text))
        d.Color = [0, 0, 0]
        d.FontSize = size
        d.WindowLocation = where

    def save(self, path):
        w, h = self.view.ViewSize
        Render(self.view)
        SaveScreenshot(path, self.view, ImageResolution=[w, h])

    def clear(self):
        for src in self.shown:
            Hide(src, self.view)
        for bar in self.bars:
            bar.Visibility = 0
        self.shown, self.bars = [], []


def _newtons(f):
    return f"{f / 1e3:.3g} kN" if f >= 1e3 else f"{f:.3g} N"


def _stack(top, bottom, path):
    """One PNG of two, the first above the second (the temporary ones removed)."""
    from vtkmodules.vtkFiltersCore import vtkImageAppend
    from vtkmodules.vtkIOImage import vtkPNGReader, vtkPNGWriter
    app = vtkImageAppend()
    app.SetAppendAxis(1)
    for f in (bottom, top):                     # image rows start at the bottom
        r = vtkPNGReader()
        r.SetFileName(f)
        r.Update()
        app.AddInputData(r.GetOutput())
    w = vtkPNGWriter()
    w.SetFileName(path)
    w.SetInputConnection(app.GetOutputPort())
    w.Write()
    for f in (top, bottom):
        os.remove(f)


def _bounds(src):
    UpdatePipeline(proxy=src)
    return src.GetDataInformation().GetBounds()


def _range(src, name, assoc="CELLS"):
    UpdatePipeline(proxy=src)
    arrays = src.CellData if assoc == "CELLS" else src.PointData
    return arrays[name].GetRange()


def _count(src):
    UpdatePipeline(proxy=src)
    return src.GetDataInformation().GetNumberOfCells()


def _points(src):
    UpdatePipeline(proxy=src)
    return src.GetDataInformation().GetNumberOfPoints()


class Scene:
    """The readers of one snapshot and the pieces every picture shares."""

    def __init__(self, vtkdir, label):
        self.vtkdir = vtkdir
        self.particles = _reader(os.path.join(vtkdir, "xml", f"particles_{label}.vtp"), f"particles_{label}")
        self.contacts = _reader(os.path.join(vtkdir, "xml", f"contacts_{label}.vtp"), f"contacts_{label}")
        self.walls = _reader(os.path.join(vtkdir, "walls.vtp"), "walls")
        self.block = _threshold(self.particles, "type", 2, 2)
        self.soil = _threshold(self.particles, "type", 1, 1)
        RenameSource("block", self.block)
        b = _bounds(self.block)
        self.block_centre = [0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5])]
        self.block_radius = _range(self.block, "radius", "POINTS")[1]
        # the top of the block: of its one sphere, or of the highest sphere of
        # a body (bounds of the centres plus the largest radius)
        self.block_top = b[5] + self.block_radius
        self.r_max = _range(self.soil, "radius", "POINTS")[1]
        box = _bounds(self.walls)               # slab and side walls: x, y = +-L/2, z 0..top
        self.half_L = 0.5 * (box[1] - box[0])
        self.fmax = _range(self.contacts, FORCE)[1]
        self.ncontacts = _count(self.contacts)
        self.fmin = 10.0 ** round(math.log10(self.fmax) - DECADES)
        self.block_spheres = _spheres(self.block, 20)
        depth = 0.03                            # drawn only: the model's slab is the plane z = 0
        self.slab_plate = Box(XLength=2 * self.half_L, YLength=2 * self.half_L, ZLength=depth,
                              Center=[0, 0, -0.5 * depth])

    def show_block(self, pic, opacity):
        d = pic.show(self.block_spheres)
        d.ColorArrayName = [None, ""]
        d.DiffuseColor = d.AmbientColor = BLOCK_COLOUR
        d.Opacity = opacity
        d.Representation = "Surface With Edges"
        d.EdgeColor = [0.25, 0.25, 0.3]

    def show_slab(self, pic):
        d = pic.show(self.slab_plate)
        d.ColorArrayName = [None, ""]
        d.DiffuseColor = d.AmbientColor = SLAB_COLOUR


def _slice_camera(view, scene, margin=0.05, top=None, headroom=0.0):
    """Parallel projection onto the x-z plane, seen from -y, the bed's width
    filling the picture but for the colour bar on the right. TOP: the
    highest point to show (default the block's); HEADROOM: the fraction of
    the picture's height kept free above it (for a movie's time)."""
    if top is None:
        top = scene.block_top
    w, h = view.ViewSize
    half_w = scene.half_L * (1 + margin) / 0.86
    half_h = 0.5 * (top + 0.06) * (1 + 2 * margin)
    cx, cz = 0.07 * half_w, 0.5 * (top - 0.06)
    scale = max(half_h, half_w * h / w)
    if headroom > 0:             # the picture centred in what the band at the top leaves
        scale = max(half_h / (1 - headroom), half_w * h / w)
        cz += scale * headroom
    view.CameraFocalPoint = [cx, 0.0, cz]
    view.CameraPosition = [cx, -10.0, cz]
    view.CameraViewUp = [0, 0, 1]
    view.CameraParallelProjection = 1
    view.CameraParallelScale = scale


def _mid_plane(src, half_width):
    """Cells whose points all lie within |y| <= half_width."""
    c = Calculator(Input=src)
    c.ResultArrayName = "abs_y"
    c.Function = "abs(coordsY)"
    return _threshold(c, "abs_y", 0.0, half_width)


def force_chains(view, scene, path, size):
    w, h = size
    fmin, fmax = scene.fmin, scene.fmax
    lut = _force_lut(fmin, fmax)
    r_thin = 0.07 * scene.r_max
    r_thick = 0.5 * scene.r_max

    # top: the mid-plane slice, the contacts between spheres whose centres lie
    # within one largest radius of y = 0
    pic = Picture(view, w, h // 2)
    sl = _mid_plane(scene.contacts, scene.r_max)
    _show_chains(pic, _chains(sl, fmin, fmax, r_thin, r_thick), lut)
    scene.show_block(pic, 0.15)
    scene.show_slab(pic)
    pic.scalar_bar(lut, "contact force (N)")
    pic.axes(section=True)
    n_slice = _count(sl)
    pic.caption(f"mid-plane slice: the {n_slice} contacts with both sphere centres within "
                f"{scene.r_max * 100:.0f} cm of y = 0; tube width and colour: force magnitude on a log scale, "
                f"{_newtons(fmin)} to {_newtons(fmax)}", "Upper Left Corner", 14)
    Render(view)                   # the first render resets the camera: place it after
    _slice_camera(view, scene)
    top = path + ".top.png"
    pic.save(top)
    pic.clear()

    # bottom: 3D view of the stronger part of the network
    pic = Picture(view, w, h - h // 2)
    f3 = 10.0 ** (math.log10(fmin) + CHAIN_3D * (math.log10(fmax) - math.log10(fmin)))
    strong = _threshold(scene.contacts, FORCE, f3, 1e30, "CELLS")
    _show_chains(pic, _chains(strong, fmin, fmax, r_thin, r_thick), lut)
    scene.show_block(pic, 0.2)
    scene.show_slab(pic)
    outline = pic.show(scene.walls)
    outline.Representation = "Outline"
    outline.ColorArrayName = [None, ""]
    outline.AmbientColor = outline.DiffuseColor = [0.3, 0.3, 0.3]
    pic.scalar_bar(lut, "contact force (N)")
    pic.axes(section=False)
    n3 = _count(strong)
    pic.caption(f"3D: the {n3} sphere-sphere contacts above {_newtons(f3)} "
                f"(of {scene.ncontacts}); wall and slab contacts are not in the network", size=14)
    # framed on the network under the block
    d = 3.9 * scene.half_L
    zc = 0.35 * scene.block_top
    view.CameraFocalPoint = [0.0, 0.0, zc]
    view.CameraPosition = [0.45 * d, -0.75 * d, zc + 0.5 * d]
    view.CameraViewUp = [0, 0, 1]
    view.CameraViewAngle = 30
    view.CameraParallelProjection = 0
    bottom = path + ".bottom.png"
    pic.save(bottom)
    pic.clear()
    _stack(top, bottom, path)
    return {"fmin_N": fmin, "fmax_N": fmax, "contacts": scene.ncontacts, "slice_contacts": n_slice,
            "threshold_3d_N": f3, "contacts_3d": n3}


def _cut_at_y0(soil, resolution):
    """(the cut, the crossing points): the spheres of SOIL that the plane
    y = 0 crosses, as spheres of RESOLUTION cut by it with the half y >= 0
    kept (the camera at -y looks into the cut), and those spheres' points."""
    c = Calculator(Input=soil)
    c.ResultArrayName = "reach"
    c.Function = "radius-abs(coordsY)"
    crossing = _threshold(c, "reach", 0.0, 1.0)
    clip = Clip(Input=_spheres(crossing, resolution))
    clip.ClipType = "Plane"
    clip.ClipType.Origin = [0, 0, 0]
    clip.ClipType.Normal = [0, -1, 0]
    if hasattr(clip, "Crinkleclip"):
        clip.Crinkleclip = 0
    return clip, crossing


def particles_section(view, scene, path, size, time_s):
    """Spheres of their radius cut by the plane y = 0, seen from -y, coloured
    by speed on a log scale."""
    w, h = size
    pic = Picture(view, w, h)
    cut, crossing = _cut_at_y0(scene.soil, 24)
    d = pic.show(cut)
    d.ColorArrayName = ["POINTS", "speed"]
    vmax = max(_range(scene.particles, "speed", "POINTS")[1], 1e-3)
    lut = GetColorTransferFunction("speed")
    lut.ApplyPreset("Viridis (matplotlib)", True)
    lut.AutomaticRescaleRangeMode = "Never"
    lut.RescaleTransferFunction(vmax * 1e-3, vmax)
    lut.UseLogScale = 1
    d.LookupTable = lut
    d.Ambient = 0.35
    pic.scalar_bar(lut, "speed (m/s)", (0.9, 0.2))
    scene.show_block(pic, 0.25)
    scene.show_slab(pic)
    pic.axes(section=True)
    n = _count(crossing)
    pic.caption(f"t = {time_s * 1e3:.1f} ms (peak slab load): the {n} soil spheres cut by the "
                f"plane y = 0, coloured by speed (log scale); the block translucent", "Upper Left Corner")
    _slice_camera(view, scene)
    pic.save(path)
    pic.clear()
    return {"section_spheres": n, "speed_max_m_s": vmax}


# ---------------------------------------------------------------- the movie

MOVIE = "impact.avi"
MOVIE_JSON = "impact_movie.json"
MOVIE_FPS = 10                 # frames a second of video, whatever vtk_dt is (the time is drawn on each frame)
MOVIE_SIZE = (1280, 720)
SOIL_COLOUR = [0.86, 0.8, 0.66]


def periodic_frames(vtkdir):
    """[(time_s, step, particles file, contacts file)] of the periodic
    snapshots (vtk_dt) that particles.pvd and contacts.pvd list, in time
    order; the named ones (before, peak, end) left out."""
    import xml.etree.ElementTree as ET

    def listed(kind):
        found = {}
        for d in ET.parse(os.path.join(vtkdir, f"{kind}.pvd")).getroot().iter("DataSet"):
            m = re.fullmatch(rf"xml/{kind}_(\d+)\.vtp", d.get("file", ""))
            if m:
                found[int(m.group(1))] = (float(d.get("timestep")), os.path.join(vtkdir, d.get("file")))
        return found

    parts, contacts = listed("particles"), listed("contacts")
    missing = sorted(set(parts) - set(contacts))
    if missing:
        raise ValueError(f"contacts.pvd lists no contacts at steps {missing[:5]} of particles.pvd's snapshots")
    return sorted((parts[k][0], k, parts[k][1], contacts[k][1]) for k in parts)


def _time_format(times):
    """Decimals of the time in ms that tell consecutive frames apart."""
    gaps = [b - a for a, b in zip(times, times[1:]) if b > a]
    if not gaps:
        return 1
    return max(1, math.ceil(-math.log10(min(gaps) * 1e3)) + 1)


def movie(view, vtkdir, frames, path, size, fps=MOVIE_FPS):
    """The mid-plane slice of every frame into PATH, an AVI (Motion JPEG):
    the soil spheres that cross y = 0, cut there and translucent; the
    contacts of the slice as tubes by |F| on one log scale for the whole
    movie; every block atom (type 2) a translucent sphere of its radius;
    the slab; the time since the release. Returns what it drew."""
    from vtkmodules.vtkIOFFMPEG import vtkFFMPEGWriter
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter
    w, h = (size[0] // 2 * 2, size[1] // 2 * 2)          # the encoder wants even sizes
    parts = XMLPolyDataReader(FileName=[frames[0][2]])
    contacts = XMLPolyDataReader(FileName=[frames[0][3]])
    RenameSource("particles", parts)
    RenameSource("contacts", contacts)
    walls = _reader(os.path.join(vtkdir, "walls.vtp"), "walls")
    block = _threshold(parts, "type", 2, 2)
    block_spheres = _spheres(block, 20)
    soil = _threshold(parts, "type", 1, 1)

    # one colour range and one frame for all frames: a first pass over them
    t0 = time.monotonic()
    fmax, top, block_atoms, block_cells, r_max, r_block = 0.0, 0.0, [], [], 0.0, 0.0
    for _, step, pfile, cfile in frames:
        parts.FileName, contacts.FileName = [pfile], [cfile]
        n = _points(block)
        if n == 0:
            raise ValueError(f"{pfile}: no block atom (type 2)")
        block_atoms.append(n)
        block_cells.append(_count(block_spheres))       # what is drawn of the block: every atom a sphere
        rb = _range(block, "radius", "POINTS")[1]
        r_block = max(r_block, rb)
        top = max(top, _bounds(block)[5] + rb)
        r_max = max(r_max, _range(soil, "radius", "POINTS")[1])
        if _count(contacts):
            fmax = max(fmax, _range(contacts, FORCE)[1])
    first_pass_s = time.monotonic() - t0
    fmax = max(fmax, 1.0)
    fmin = 10.0 ** round(math.log10(fmax) - DECADES)
    box = _bounds(walls)
    frame = type("Frame", (), {"half_L": 0.5 * (box[1] - box[0])})

    pic = Picture(view, w, h)
    lut = _force_lut(fmin, fmax)
    d = pic.show(_cut_at_y0(soil, 16)[0])
    d.ColorArrayName = [None, ""]
    d.DiffuseColor = d.AmbientColor = SOIL_COLOUR
    d.Opacity = 0.3
    sl = _mid_plane(contacts, r_max)
    _show_chains(pic, _chains(sl, fmin, fmax, 0.07 * r_max, 0.5 * r_max, fixed=True), lut)
    b = pic.show(block_spheres)
    b.ColorArrayName = [None, ""]
    b.DiffuseColor = b.AmbientColor = BLOCK_COLOUR
    b.Opacity = 0.3
    slab = Box(XLength=2 * frame.half_L, YLength=2 * frame.half_L, ZLength=0.03, Center=[0, 0, -0.015])
    s_ = pic.show(slab)
    s_.ColorArrayName = [None, ""]
    s_.DiffuseColor = s_.AmbientColor = SLAB_COLOUR
    pic.scalar_bar(lut, "contact force (N)", (0.9, 0.1))
    pic.axes(section=True)
    clock = Text(Text="")
    cd = pic.show(clock)
    cd.Color = [0, 0, 0]
    cd.FontSize = 24
    cd.WindowLocation = "Upper Left Corner"
    atoms = max(block_atoms)
    pic.caption(f"mid-plane slice: the soil spheres that cross y = 0, cut there (translucent),\n"
                f"the block ({atoms} sphere{'s' if atoms > 1 else ''} of type 2), the contacts with both centres\n"
                f"within {r_max * 100:.0f} cm of y = 0 as tubes by force (log scale, {_newtons(fmin)} to "
                f"{_newtons(fmax)},\nthe largest of the movie)", "Upper Right Corner", 13)
    Render(view)                   # the first render resets the camera: place it after
    _slice_camera(view, frame, top=top, headroom=0.14)

    digits = _time_format([f[0] for f in frames])
    part = os.path.splitext(path)[0] + ".part.avi"      # FFmpeg takes the container from the extension
    # each frame read from the view's window once rendered: SaveScreenshot
    # renders it again and goes through a PNG file
    grab = vtkWindowToImageFilter()
    grab.SetInput(view.GetRenderWindow())
    grab.ReadFrontBufferOff()
    grab.ShouldRerenderOff()
    writer = vtkFFMPEGWriter()
    writer.SetInputConnection(grab.GetOutputPort())
    writer.SetFileName(part)
    writer.SetRate(fps)
    writer.SetQuality(2)
    writer.SetCompression(True)         # Motion JPEG (False: raw RGB, 2.7 MB a frame at 1280 x 720)
    t0 = time.monotonic()
    for k, (t, step, pfile, cfile) in enumerate(frames):
        parts.FileName, contacts.FileName = [pfile], [cfile]
        clock.Text = f"t = {t * 1e3:.{digits}f} ms after the release (frame {k + 1} of {len(frames)})"
        Render(view)
        grab.Modified()
        grab.Update()
        if list(grab.GetOutput().GetDimensions()[:2]) != [w, h]:
            raise RuntimeError(f"the view's window is {grab.GetOutput().GetDimensions()[:2]} pixels, not {w} x {h}")
        if k == 0:
            writer.Start()
        writer.Write()
    writer.End()
    if writer.GetErrorCode():
        raise RuntimeError(f"vtkFFMPEGWriter could not write {part} (error code {writer.GetErrorCode()})")
    os.replace(part, path)          # a movie cut short by a failure is never taken for one
    render_s = time.monotonic() - t0
    return {"movie": os.path.basename(path), "format": "AVI, Motion JPEG (vtkFFMPEGWriter)", "frames": len(frames),
            "fps": fps, "size_px": [w, h], "times_s": [f[0] for f in frames], "steps": [f[1] for f in frames],
            "fmin_N": fmin, "fmax_N": fmax, "block_atoms": block_atoms, "block_glyph_cells": block_cells,
            "block_radius_max_m": r_block, "top_m": top, "slice_half_width_m": r_max,
            "first_pass_s": first_pass_s, "frames_s": render_s,
            "seconds_per_frame": render_s / len(frames), "bytes": os.path.getsize(path)}


def movie_main(rundir, size):
    vtkdir = os.path.join(rundir, "raw", "vtk")
    for f in ("particles.pvd", "contacts.pvd", "walls.vtp"):
        if not os.path.isfile(os.path.join(vtkdir, f)):
            print(f"render_paraview.py: {os.path.join(vtkdir, f)} missing: run scripts/rockshed-post vtk {rundir}",
                  file=sys.stderr)
            return 2
    frames = periodic_frames(vtkdir)
    if not frames:
        print(f"render_paraview.py: {vtkdir} has no periodic snapshots (vtk_dt=0): no movie; run the case "
              "again with vtk_dt > 0 (scripts/render_case.sh --movie says how)", file=sys.stderr)
        return 2
    figs = os.path.join(rundir, "figures")
    os.makedirs(figs, exist_ok=True)
    out = os.path.join(figs, MOVIE)
    info = movie(CreateView("RenderView"), vtkdir, frames, out, size)
    with open(os.path.join(figs, MOVIE_JSON), "w") as f:
        json.dump(info, f, indent=1)
    print(out)
    sys.stdout.flush()
    os._exit(0)              # as main(): no teardown under Xvfb


# ---------------------------------------------------------------- open a run in the GUI

def open_run(vtkdir):
    """All of a run in the active view, with the time slider: particles as
    spheres coloured by speed, the contact network as tubes coloured by |F|
    (log scale), the block translucent, slab and walls."""
    view = GetActiveViewOrCreate("RenderView")
    parts = _reader(os.path.join(vtkdir, "particles.pvd"), "particles")
    contacts = _reader(os.path.join(vtkdir, "contacts.pvd"), "contacts")
    walls = _reader(os.path.join(vtkdir, "walls.vtp"), "walls")
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    soil = _threshold(parts, "type", 1, 1)
    RenameSource("soil", soil)
    d = Show(_spheres(soil, 12), view)
    d.ColorArrayName = ["POINTS", "speed"]
    d.Opacity = 0.3
    block = _threshold(parts, "type", 2, 2)
    RenameSource("block", block)
    b = Show(_spheres(block, 48), view)
    b.Opacity = 0.3
    b.ColorArrayName = [None, ""]
    fmax = max(_range(contacts, FORCE)[1], 1.0)
    fmin = 10.0 ** round(math.log10(fmax) - DECADES)
    lut = _force_lut(fmin, fmax)
    tubes = _chains(contacts, fmin, fmax, 0.002, 0.025)
    RenameSource("force chains", tubes)
    t = Show(tubes, view)
    t.ColorArrayName = ["POINTS", FORCE]
    t.LookupTable = lut
    w = Show(walls, view)
    w.Representation = "Outline"
    view.ResetCamera(False)
    Render(view)
    times = list(parts.TimestepValues) if parts.TimestepValues else []
    print(f"opened {vtkdir}: particles at t = {', '.join(f'{t:.4g}' for t in times)} s; "
          f"contacts |F| up to {fmax:.4g} N")
    return view


def main(argv):
    if len(argv) < 1 or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    rundir = os.path.abspath(argv[0])
    size = MOVIE_SIZE if "--movie" in argv else (1600, 1300)
    if "--size" in argv:
        k = argv.index("--size")
        size = (int(argv[k + 1]), int(argv[k + 2]))
    if "--movie" in argv:
        return movie_main(rundir, size)
    vtkdir = os.path.join(rundir, "raw", "vtk")
    meta = json.load(open(os.path.join(rundir, "metadata.json")))
    for f in ("xml/particles_peak.vtp", "xml/contacts_peak.vtp", "walls.vtp"):
        if not os.path.isfile(os.path.join(vtkdir, f)):
            print(f"render_paraview.py: {os.path.join(vtkdir, f)} missing: run scripts/rockshed-post vtk {rundir}",
                  file=sys.stderr)
            return 2
    figs = os.path.join(rundir, "figures")
    os.makedirs(figs, exist_ok=True)
    peak = meta["peak_slab"]
    # metadata.json has the peak's time (the sink's longer step counted)
    time_s = peak.get("time_s")
    if time_s is None:
        time_s = (peak["step"] - meta.get("drop_start_step", 0)) * meta["dt_s"]
    view = CreateView("RenderView")
    scene = Scene(vtkdir, "peak")
    info = {"time_s": time_s, "block_centre_m": scene.block_centre, "block_radius_m": scene.block_radius,
            "block_top_m": scene.block_top,
            "half_L_m": scene.half_L}
    out1 = os.path.join(figs, "force_chains.png")
    info.update(force_chains(view, scene, out1, size))
    out2 = os.path.join(figs, "particles_peak.png")
    info.update(particles_section(view, scene, out2, (size[0], size[1] // 2), time_s))
    # what the pictures show, for tests and readers: view geometry included
    with open(os.path.join(figs, "paraview_render.json"), "w") as f:
        json.dump(info, f, indent=1)
    print(out1)
    print(out2)
    sys.stdout.flush()
    # ParaView 5.11's teardown under Xvfb can fail (GLXBadContext) after
    # everything is written: leave without it
    os._exit(0)


if "ROCKSHED_VTK_DIR" in globals():
    open_run(globals()["ROCKSHED_VTK_DIR"] if "__file__" not in globals()
             else os.path.dirname(os.path.abspath(__file__)))
elif __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
