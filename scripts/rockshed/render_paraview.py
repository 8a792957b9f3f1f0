"""Force chains and particles of a run folder, rendered by ParaView.

  pvbatch scripts/rockshed/render_paraview.py RUNDIR [--size W H]
      writes RUNDIR/figures/force_chains.png and particles_peak.png at the
      peak slab load (scripts/render_case.sh starts it under Xvfb: drivers/render.py)

Reads the files of scripts/rockshed-post vtk (raw/vtk/xml/, walls.vtp);
docs/paraview.md has the conventions. The same file, copied to
raw/vtk/open_in_paraview.py, opens a run in the ParaView GUI with its time
slider: there ROCKSHED_VTK_DIR is set at the top and nothing is rendered.
"""

import json
import math
import os
import sys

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


def _chains(contacts, fmin, fmax, r_thin, r_thick):
    """Tubes of the contact network, width and colour by |F| on a log scale.
    The tube radius grows linearly with the clamped log10|F| from r_thin at
    fmin to r_thick at fmax."""
    c = Calculator(Input=contacts)
    c.ResultArrayName = "tube_scalar"
    lo, hi = math.log10(fmin), math.log10(fmax)
    c.Function = f"max(min(log10({FORCE}), {hi}), {lo})"
    # the filter maps the data's range to [r_thin, r_thin*factor]: pin the
    # range with the clamp above (both ends present in every network)
    t = Tube(Input=ExtractSurface(Input=c))
    t.Scalars = ["POINTS", "tube_scalar"]
    t.Vectors = [None, ""]
    t.VaryRadius = "By Scalar"
    t.Radius = r_thin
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


def _slice_camera(view, scene, margin=0.05):
    """Parallel projection onto the x-z plane, seen from -y, the bed's width
    filling the picture but for the colour bar on the right."""
    top = scene.block_centre[2] + scene.block_radius
    w, h = view.ViewSize
    half_w = scene.half_L * (1 + margin) / 0.86
    half_h = 0.5 * (top + 0.06) * (1 + 2 * margin)
    cx, cz = 0.07 * half_w, 0.5 * (top - 0.06)
    view.CameraFocalPoint = [cx, 0.0, cz]
    view.CameraPosition = [cx, -10.0, cz]
    view.CameraViewUp = [0, 0, 1]
    view.CameraParallelProjection = 1
    view.CameraParallelScale = max(half_h, half_w * h / w)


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
    zc = 0.35 * (scene.block_centre[2] + scene.block_radius)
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


def particles_section(view, scene, path, size, time_s):
    """Spheres of their radius cut by the plane y = 0, seen from -y, coloured
    by speed on a log scale."""
    w, h = size
    pic = Picture(view, w, h)
    c = Calculator(Input=scene.soil)
    c.ResultArrayName = "reach"
    c.Function = "radius-abs(coordsY)"
    crossing = _threshold(c, "reach", 0.0, 1.0)
    clip = Clip(Input=_spheres(crossing, 24))
    clip.ClipType = "Plane"
    clip.ClipType.Origin = [0, 0, 0]
    clip.ClipType.Normal = [0, -1, 0]        # keep y >= 0: the camera at -y looks into the cut
    if hasattr(clip, "Crinkleclip"):
        clip.Crinkleclip = 0
    d = pic.show(clip)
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
    size = (1600, 1300)
    if "--size" in argv:
        k = argv.index("--size")
        size = (int(argv[k + 1]), int(argv[k + 2]))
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
