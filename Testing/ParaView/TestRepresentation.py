"""TestRepresentation.py CASE - the plugin's "Projected Hexahedra" in pvpython or pvbatch.

Loads the plugin (PHX_PLUGIN), opens a grid with ParaView's own reader, sets the
representation to "Projected Hexahedra" and renders in a render view, then checks:
  - the screenshot against its baseline (Testing/Data/Baseline/ParaView<Case>.png);
  - numerically, the mapper's float image (taken from the view's volume) against
    `phx render --method reference` (the CPU ray caster in double precision) with the
    view's camera, read from the view proxy, and the same transfer function;
  - the statistics, through the plugin's projected_hexahedra_paraview.statistics(): the
    case counts and the culled cells add up to the grid's cells as ParaView counts them,
    every key is there with its type, and the cases are those of the display's own
    information property.
CASE:
  combustor  PLOT3D (../shared/data/combustor), coloured by Density through a transfer
             function, thickness Fans then Exact per fragment; then by the vector
             Momentum, its magnitude and its X component
  cgns       multiblock CGNS (5 structured zones), absorption only, kappa = 0.01 (Calculator)
  shell      the built-in gen:shell saved as .vts by `phx export`: the transfer function on
             density (points) and on kappa (cells), then emission + absorption with its
             kappa and emission cell arrays
  badinput   a multiblock of the grid that gains an unstructured block (the grid drawn,
             the block counted in a warning), then holds only that block; a grid with no
             colouring array and a missing extinction array: a warning each, and nothing
             drawn
  offered    "Projected Hexahedra" is in the Representation list of a structured grid and
             a multiblock of them, and not in that of a polydata, an image, an
             unstructured grid or a multiblock of mixed blocks; its properties have
             documentation (the GUI's tooltips)
  version    the plugin loaded as if into another ParaView (PHX_PARAVIEW_VERSION): a
             warning that says which versions and what to do
Environment: PHX_PLUGIN, PHX_TOOL, PHX_DATA_DIR, PHX_TEMP, PHX_BASELINE_DIR.
Exit code 0 pass, 1 fail, 125 skip (no data).
"""
import os
import sys


from paraview import simple as pv

import phxparaview
import phxtest
from phxtest import check

WIDTH, HEIGHT = 240, 180
PLUGIN = os.environ.get("PHX_PLUGIN", "")
PHX = os.environ.get("PHX_TOOL", "")
DATA = os.environ.get("PHX_DATA_DIR", "")
TEMP = os.environ.get("PHX_TEMP", ".")
BASELINES = os.environ.get("PHX_BASELINE_DIR", "")

# The combustor's transfer function (that of TestMapper.py and the C++ test).
COMBUSTOR_COLOR = [(0.198, 0.231, 0.298, 0.753), (0.40, 0.865, 0.865, 0.865),
                   (0.55, 0.95, 0.75, 0.25), (0.71, 0.706, 0.016, 0.150)]
COMBUSTOR_OPACITY = [(0.198, 0.0), (0.30, 0.05), (0.50, 0.35), (0.71, 0.9)]
CGNS_KAPPA = 0.01

LOG = phxparaview.WarningLog()


def new_view():
    return phxparaview.new_view(WIDTH, HEIGHT)


def show(source, view):
    display = pv.Show(source, view)
    offered = list(display.GetProperty("Representation").Available)
    check("Projected Hexahedra" in offered,
          "%s offers Projected Hexahedra" % display.GetXMLName())
    display.SetRepresentationType("Projected Hexahedra")
    return display


def turn(view, azimuth, elevation):
    view.ResetCamera()
    cam = pv.GetActiveCamera()
    cam.Azimuth(azimuth)
    cam.Elevation(elevation)
    cam.OrthogonalizeViewUp()
    view.ResetCamera()  # fit again after the turn (the clipping range as well)


def view_camera_args(view):
    return phxparaview.view_camera_args(view, (WIDTH, HEIGHT))


def float_image(mapper, name):
    return phxtest.float_image(mapper, name, (WIDTH, HEIGHT))


# The phases of the mapper's statistics (its documentation's list).
PHASES = ["gather", "upload", "sort", "classify", "draw", "read", "composite", "total"]
# The mapper's counts (the same documentation's).
COUNTS = ["cells", "skipped_blocks", "culled_empty", "culled_frustum", "subpixel_culled",
          "centre_cells",
          "behind_eye",
          "fan_fallbacks", "tets_emitted", "triangles", "fragments", "layers",
          "cycles_broken", "edges", "abuffer_edges"]


def check_statistics(display, source, what):
    """statistics(display) against what is known without it: the source's cells as
    ParaView's data information counts them, the mapper's case names, the display's own
    information property of the case counts (this process renders)."""
    stats = phxparaview.statistics(display)
    cells = source.GetDataInformation().GetNumberOfCells()
    check(all(type(stats.get(k)) is int for k in COUNTS) and
          type(stats.get("sort_mode")) is str and stats["warnings"] == [] and
          stats["unusable_reason"] == "",
          "%s: statistics() has every count as an int, sort_mode as a str, no warning "
          "(%r)" % (what, {k: v for k, v in stats.items() if k not in ("cases", "seconds")}))
    cases = stats["cases"]
    check(list(cases) == phxparaview.case_names() and
          all(type(v) is int and v >= 0 for v in cases.values()),
          "%s: statistics()['cases'] are the mapper's cases, in order, as ints (%r)" % (
              what, cases))
    display.UpdatePropertyInformation()
    own = [float(v) for v in display.GetProperty("LastRenderCaseCounts")]
    check(own == [float(v) for v in cases.values()],
          "%s: the cases are the display's LastRenderCaseCounts %r" % (what, own))
    classified, accounted = phxparaview.cells_accounted(stats)
    check(accounted == stats.get("cells") == cells and classified > 0,
          "%s: cases %d + culled and drawn by their centres %d = cells %s = the grid's %d" % (
              what, classified, accounted - classified, stats.get("cells"), cells))
    seconds = stats["seconds"]
    check(list(seconds) == PHASES and all(type(t) is float and t >= 0 for t in seconds.values())
          and seconds["total"] > 0,
          "%s: statistics()['seconds'] has the 8 phases as floats, total %.3f s" % (
              what, seconds.get("total", -1)))
    print("%s: sort %s, %s triangles, %s fragments" % (
        what, stats.get("sort_mode"), stats.get("triangles"), stats.get("fragments")))
    return stats


def screenshot(view, name):
    path = os.path.join(TEMP, name + ".png")
    pv.SaveScreenshot(path, view, ImageResolution=[WIDTH, HEIGHT])
    return path


def check_baseline(shot, name):
    phxtest.compare_png(shot, os.path.join(BASELINES, name + ".png"))


def check_reference(got, ref, limits, what):
    m = phxtest.compare(got, ref)
    if not check(m is not None, "%s: float image of %dx%d" % (what, WIDTH, HEIGHT)):
        return
    rmse, emax = m
    check(rmse <= limits[0] and emax <= limits[1],
          "%s: vs reference RMSE %.5f (<= %g), max %.4f (<= %g)" % (
              what, rmse, limits[0], emax, limits[1]))


def check_same_as_tool(got, input_path, args, what, method="hex"):
    """The display's float image against `phx render --method hex` (or exact: the same
    compositor through the phx tool, on OSMesa): equal to fp32 rounding."""
    m = phxtest.compare(got, phxtest.reference(PHX, input_path, args, method=method))
    check(m is not None and m[1] <= 1e-5,
          "%s: the same image as phx render --method %s (max difference %s)" % (
              what, method, "%.3g" % m[1] if m else "n/a"))


def lut_from_nodes(display, array, color_nodes, opacity_nodes, unit, association="POINTS",
                   component=None):
    """Colours the display by the array (a vector one by its "Magnitude" or a component,
    "X", ...) through these nodes, and writes them as a preset for phx."""
    pv.ColorBy(display, (association, array) + ((component,) if component else ()))
    lut = pv.GetColorTransferFunction(array)
    lut.ColorSpace = "RGB"
    lut.RGBPoints = [v for node in color_nodes for v in node]
    lut.AutomaticRescaleRangeMode = "Never"
    pwf = pv.GetOpacityTransferFunction(array)
    pwf.Points = [v for x, a in opacity_nodes for v in (x, a, 0.5, 0.0)]
    display.ScalarOpacityUnitDistance = unit
    preset = os.path.join(TEMP, "%s%s.tf.json" % (array, component or ""))
    phxtest.write_preset(preset, color_nodes, opacity_nodes, unit)
    return preset


def rescaled(nodes, lo, hi):
    """The nodes' positions mapped linearly from the first node's and the last's onto
    [lo, hi] (the rest of each node as it is)."""
    a, b = nodes[0][0], nodes[-1][0]
    return [(lo + (n[0] - a) * (hi - lo) / (b - a),) + tuple(n[1:]) for n in nodes]


def case_combustor():
    xyz = os.path.join(DATA, "combustor", "combxyz.bin")
    q = os.path.join(DATA, "combustor", "combq.bin")
    reader = pv.PLOT3DReader(FileName=xyz, QFileName=[q])
    view = new_view()
    display = show(reader, view)
    preset = lut_from_nodes(display, "Density", COMBUSTOR_COLOR, COMBUSTOR_OPACITY, 0.5)
    check(display.GetProperty("ScalarOpacityFunction").GetData() is not None,
          "combustor: the opacity map is linked to the colour map's")
    turn(view, 40, 25)
    pv.Render(view)
    ref = phxtest.reference(PHX, xyz, ["--q", q, "--model", "tf", "--scalars", "Density",
                                       "--tf", preset, "--tf-tolerance", "1e-4"] +
                            view_camera_args(view))
    mapper = phxparaview.mapper_of(display)
    # Limits from measurement (see the README's accuracy table): RMSE about 0.003.
    for label, method in [("Fans", "hex"), ("Exact per fragment", "exact")]:
        display.ThicknessMode = label
        shot = screenshot(view, "ParaViewCombustor")
        got = float_image(mapper, "Radiance")
        check_reference(got, ref, (0.008, 0.15), "combustor, " + label)
        check_statistics(display, reader, "combustor, " + label)
        check_same_as_tool(got, xyz, ["--q", q, "--model", "tf", "--scalars", "Density", "--tf",
                                      preset] + view_camera_args(view), "combustor, " + label,
                           method)
    display.ThicknessMode = "Fans"
    # Auto integration: the tool's image with --tf-integration auto, the cells counted.
    display.TransferFunctionIntegration = "Auto"
    pv.Render(view)
    check_same_as_tool(float_image(mapper, "Radiance"), xyz,
                       ["--q", q, "--model", "tf", "--scalars", "Density", "--tf", preset,
                        "--tf-integration", "auto", "--tolerance", "1e-4"] +
                       view_camera_args(view), "combustor, auto integration")
    stats = phxparaview.statistics(display)
    check(stats.get("tf_cut_cells", 0) > 0 and stats.get("tf_whole_cells", -1) >= 0,
          "combustor, auto integration: cells counted (%s whole, %s may be cut)" % (
              stats.get("tf_whole_cells"), stats.get("tf_cut_cells")))
    display.TransferFunctionIntegration = "Pre-integrated"
    shot = screenshot(view, "ParaViewCombustor")
    check_baseline(shot, "ParaViewCombustor")

    # A vector array, reduced as the colour map says: its magnitude, then one component
    # (phx's --scalars NAME and NAME:K), the transfer function moved onto each range.
    for component, k, scalars in [("Magnitude", -1, "Momentum"), ("X", 0, "Momentum:0")]:
        lo, hi = reader.PointData["Momentum"].GetRange(k)
        preset = lut_from_nodes(display, "Momentum", rescaled(COMBUSTOR_COLOR, lo, hi),
                                rescaled(COMBUSTOR_OPACITY, lo, hi), 0.5, component=component)
        pv.Render(view)
        ref = phxtest.reference(PHX, xyz, ["--q", q, "--model", "tf", "--scalars", scalars,
                                           "--tf", preset, "--tf-tolerance", "1e-4"] +
                                view_camera_args(view))
        check_reference(float_image(mapper, "Radiance"), ref, (0.008, 0.15),
                        "combustor, Momentum " + component)


def case_cgns():
    path = os.path.join(DATA, "cgns-5blocks", "5blocks.cgns")
    reader = pv.CGNSSeriesReader(FileNames=[path])
    # The zones are about 600 units across: kappa 0.01 gives optical depths of a few.
    kappa = pv.Calculator(Input=reader, AttributeType="Cell Data", ResultArrayName="kappa",
                          Function="%r" % CGNS_KAPPA)
    view = new_view()
    display = show(kappa, view)
    display.OpticalModel = "Absorption only"
    display.ExtinctionArray = ["CELLS", "kappa"]
    display.ThicknessMode = "Exact per fragment"
    turn(view, 30, 30)
    shot = screenshot(view, "ParaViewCGNS")
    # The tool's extinction for grid files without one is kappa = 1, and the optical depth
    # is linear in kappa. The limits are the C++ test's (TestMultiBlockCGNS.cxx, kappa 1),
    # scaled the same way.
    ref = phxtest.reference(PHX, path, ["--model", "xray", "--quantity", "optical-depth"] +
                            view_camera_args(view))
    check_reference(float_image(phxparaview.mapper_of(display), "OpticalDepth"), CGNS_KAPPA * ref,
                    (CGNS_KAPPA * 0.4, CGNS_KAPPA * 10), "cgns, absorption")
    stats = check_statistics(display, kappa, "cgns")
    check(stats.get("sort_mode") == "none",
          "cgns: absorption only is not sorted (sort_mode %s)" % stats.get("sort_mode"))
    check_baseline(shot, "ParaViewCGNS")


def export_shell():
    vts = os.path.join(TEMP, "shell.vts")
    phxtest.run_phx(PHX, ["export", "gen:shell", "-o", vts])
    return vts


def case_shell():
    vts = export_shell()
    reader = pv.XMLStructuredGridReader(FileName=[vts])
    reader.UpdatePipeline()
    lo, hi = reader.PointData["density"].GetRange()
    color = [(lo, 0.23, 0.30, 0.75), (0.5 * (lo + hi), 0.87, 0.87, 0.87), (hi, 0.71, 0.02, 0.15)]
    opacity = [(lo, 0.0), (hi, 0.8)]
    view = new_view()
    display = show(reader, view)
    preset = lut_from_nodes(display, "density", color, opacity, 0.2)
    phxparaview.set_camera(view, *phxparaview.SHELL_CAMERA)
    shot = screenshot(view, "ParaViewShell")
    ref = phxtest.reference(PHX, vts, ["--model", "tf", "--scalars", "density", "--tf", preset,
                                       "--tf-tolerance", "1e-4"] + view_camera_args(view))
    mapper = phxparaview.mapper_of(display)
    check_reference(float_image(mapper, "Radiance"), ref, (0.008, 0.15), "shell, tf")
    check_statistics(display, reader, "shell, tf")
    check_baseline(shot, "ParaViewShell")

    # Cell scalars through the transfer function: kappa, constant in each cell.
    lo, hi = reader.CellData["kappa"].GetRange()
    preset = lut_from_nodes(display, "kappa", rescaled(color, lo, hi), rescaled(opacity, lo, hi),
                            0.2, association="CELLS")
    pv.Render(view)
    ref = phxtest.reference(PHX, vts, ["--model", "tf", "--scalars", "kappa", "--tf", preset,
                                       "--tf-tolerance", "1e-4"] + view_camera_args(view))
    # One silhouette pixel is off by 0.37 (measured), the method's own: `phx render
    # --method hex` gives the same image bit for bit (checked next).
    got = float_image(mapper, "Radiance")
    check_reference(got, ref, (0.008, 0.45), "shell, tf on cells")
    check_same_as_tool(got, vts, ["--model", "tf", "--scalars", "kappa", "--tf", preset] +
                       view_camera_args(view), "shell, tf on cells")

    phxparaview.use_model(display, "emission")
    pv.Render(view)
    ref = phxtest.reference(PHX, vts, ["--model", "emission", "--extinction-array", "kappa",
                                       "--emission-array", "emission"] + view_camera_args(view))
    # The C++ test's limits (TestShellAbsorption.cxx).
    check_reference(float_image(mapper, "Radiance"), ref, (0.01, 0.45), "shell, emission")
    check_statistics(display, reader, "shell, emission")


def case_lod():
    """The view's LOD settings: an interactive render above the LOD threshold lets the
    mapper pick its level from the allocated time (under a second: the view's interactive
    DesiredUpdateRate), below it and in still renders the grid itself is drawn."""
    vts = export_shell()
    reader = pv.XMLStructuredGridReader(FileName=[vts])
    reader.UpdatePipeline()
    lo, hi = reader.PointData["density"].GetRange()
    view = new_view()
    display = show(reader, view)
    lut_from_nodes(display, "density", [(lo, 0.2, 0.3, 0.9), (hi, 0.9, 0.6, 0.1)],
                   [(lo, 0.1), (hi, 0.8)], 0.2)
    phxparaview.set_camera(view, *phxparaview.SHELL_CAMERA)
    pv.Render(view)
    mapper = phxparaview.mapper_of(display)

    def stat(name):
        return mapper.GetLastRenderStatistics().GetArray(name).GetValue(0)

    check(stat("level_of_detail") == 1 and stat("allocated_render_time") >= 1 and
          not mapper.GetAutoAdjustLevelOfDetail(),
          "still render: level 1, allocated %g s" % stat("allocated_render_time"))
    view.LODThreshold = 0.0  # every interactive render uses LOD
    view.InteractiveRender()
    check(mapper.GetAutoAdjustLevelOfDetail() == 1 and stat("allocated_render_time") < 1 and
          stat("level_of_detail") in (1, 2, 4),
          "interactive render above the LOD threshold: the mapper adjusts (allocated %g s, "
          "level %g)" % (stat("allocated_render_time"), stat("level_of_detail")))
    view.LODThreshold = 1e9  # never
    view.InteractiveRender()
    check(not mapper.GetAutoAdjustLevelOfDetail() and stat("level_of_detail") == 1,
          "interactive render below the LOD threshold: level 1")
    view.LODThreshold = 0.0
    view.InteractiveRender()
    pv.Render(view)
    check(stat("level_of_detail") == 1 and not mapper.GetAutoAdjustLevelOfDetail(),
          "still render after interaction: level 1")
    # Opacity edits with the camera still: they redraw the kept fans, and once a redraw
    # kept its segments (KeepSegments, GL 4.3) the edits composite them without drawing;
    # with KeepSegments off each edit draws.
    pwf = pv.GetOpacityTransferFunction("density")
    for keep in (1, 0):
        display.KeepSegments = keep
        resolved, reused = [], []
        for k in range(3):
            pwf.Points = [lo, 0.1 + 0.05 * k, 0.5, 0.0, hi, 0.8 - 0.1 * k, 0.5, 0.0]
            pv.Render(view)
            resolved.append(stat("resolved_segments"))
            reused.append(stat("reused_geometry"))
        want = (resolved[-1] == 1) if keep else (resolved == [0, 0, 0])
        check(want and reused[1:] == [1, 1],
              "opacity edits, KeepSegments %d: resolved %s, reused %s" % (keep, resolved, reused))


def nothing_drawn(view, name):
    a = phxtest.read_png(screenshot(view, name))[..., :3]
    return int(a.max())


def expect_warning(view, display, fragment, what):
    mark = LOG.mark()
    level = nothing_drawn(view, "ParaViewBadInput")
    said = LOG.since(mark)
    stats = phxparaview.statistics(display)
    check(fragment in said, "%s: a warning saying %r (log: %r)" % (what, fragment, said.strip()[:300]))
    check(fragment in stats["unusable_reason"] and any(fragment in w for w in stats["warnings"]),
          "%s: statistics() says it in unusable_reason (%r) and warnings (%r)" % (
              what, stats["unusable_reason"][:120], stats["warnings"]))
    check(stats["cases"] == {} and stats["seconds"] == {} and "cells" not in stats,
          "%s: no statistics of an earlier render (%r)" % (what, stats["cases"]))
    check(level == 0, "%s: nothing drawn (brightest level %d)" % (what, level))
    check("ERR" not in said and "Error" not in said, "%s: no error, a warning" % what)


def case_badinput():
    view = new_view()
    vts = export_shell()
    reader = pv.XMLStructuredGridReader(FileName=[vts])
    tets = pv.Tetrahedralize(Input=pv.Wavelet())

    # A multiblock of the grid, shown as Projected Hexahedra, whose blocks then change
    # under the display (the Representation list offers it for structured blocks only):
    # an unstructured block is left out with a warning that counts it; with no structured
    # block left, nothing is drawn.
    group = pv.GroupDatasets(Input=[reader])
    display = show(group, view)
    phxparaview.use_model(display, "absorption")
    view.ResetCamera()
    check(nothing_drawn(view, "ParaViewBadInput") > 0, "a multiblock of the grid: drawn")
    group.Input = [reader, tets]
    mark = LOG.mark()
    level = nothing_drawn(view, "ParaViewBadInput")
    said = LOG.since(mark)
    counted = "1 of 2 blocks are not structured grids"
    stats = phxparaview.statistics(display)
    check(level > 0 and counted in said and
          [w for w in stats["warnings"] if counted in w] == stats["warnings"] != [] and
          stats["unusable_reason"] == "",
          "a multiblock that gains an unstructured block: the grid drawn (level %d), the "
          "other block counted in a warning (%r) and in statistics()['warnings'] (%r)" % (
              level, said.strip()[-120:], stats["warnings"]))
    check(stats.get("cells") == reader.GetDataInformation().GetNumberOfCells(),
          "the multiblock: the statistics count the grid's cells only (%s)" % stats.get("cells"))
    display.OpticalModel = "Transfer function"
    pv.ColorBy(display, ("POINTS", "density"))
    check(display.GetProperty("ScalarOpacityFunction").GetData() is not None,
          "%s: colouring links the opacity map" % display.GetXMLName())
    check(nothing_drawn(view, "ParaViewBadInput") > 0, "the multiblock, coloured: drawn")
    group.Input = [tets]
    expect_warning(view, display, "no structured grid blocks",
                   "a multiblock of an unstructured grid")
    pv.Hide(group, view)

    # The grid drawn, then made undrawable: no statistics of the earlier render remain.
    display = show(reader, view)
    view.ResetCamera()
    phxparaview.use_model(display, "absorption")
    mark = LOG.mark()
    level = nothing_drawn(view, "ParaViewBadInput")
    stats = phxparaview.statistics(display)
    check(level > 0 and not LOG.since(mark).strip() and stats["warnings"] == [] and
          stats["unusable_reason"] == "" and sum(stats["cases"].values()) > 0,
          "the grid with its extinction array: drawn (level %d), no warning (%r)" % (
              level, stats["warnings"]))
    display.ExtinctionArray = ["CELLS", ""]
    expect_warning(view, display, "needs an extinction array", "no extinction array")
    display.OpticalModel = "Transfer function"
    pv.ColorBy(display, None)
    expect_warning(view, display, "no array to colour by", "no colouring array")
    pv.Hide(reader, view)

    # Structured grids whose counts disagree with their dimensions (5x5x5 points): more
    # points than that, or a cell array of 3 values for 64 cells. Nothing is read past an
    # array; one warning names both counts. (Too many points rather than too few, so that
    # ParaView's own outline of the grid, made before our representation, reads no
    # further than the array either.)
    for what, script, fragment in [
            ("216 points", "npts = 216\nkappa = 64", "has 216 points; the grid's 5x5x5 points need 125"),
            ("3 kappa values", "npts = 125\nkappa = 3",
             "the cell array 'kappa' has 3 tuples; the grid's 4x4x4 cells need 64")]:
        bad = pv.ProgrammableSource(OutputDataSetType="vtkStructuredGrid")
        bad.ScriptRequestInformation = (
            "self.GetExecutive().GetOutputInformation(0).Set("
            "self.GetExecutive().WHOLE_EXTENT(), 0, 4, 0, 4, 0, 4)")
        bad.Script = script + """
from vtkmodules.vtkCommonCore import vtkPoints, vtkDoubleArray
out = self.GetStructuredGridOutput()
out.SetDimensions(5, 5, 5)
pts = vtkPoints()
for p in range(npts):
    pts.InsertNextPoint(p % 5, (p // 5) % 5, p // 25)
out.SetPoints(pts)
k = vtkDoubleArray()
k.SetName("kappa")
for c in range(kappa):
    k.InsertNextValue(1.0)
out.GetCellData().AddArray(k)
"""
        display = show(bad, view)
        view.ResetCamera()
        display.OpticalModel = "Absorption only"
        display.ExtinctionArray = ["CELLS", "kappa"]
        expect_warning(view, display, fragment, "a grid with %s" % what)
        pv.Hide(bad, view)


def case_offered():
    view = new_view()
    vts = export_shell()
    grid = pv.XMLStructuredGridReader(FileName=[vts])
    tets = pv.Tetrahedralize(Input=pv.Wavelet())
    inputs = [
        ("a structured grid", grid, True),
        ("a multiblock of structured grids",
         pv.GroupDatasets(Input=[grid, pv.XMLStructuredGridReader(FileName=[vts])]), True),
        ("a polydata (Sphere)", pv.Sphere(), False),
        ("an image (Wavelet)", pv.Wavelet(), False),
        ("an unstructured grid", tets, False),
        # ParaView gives mixed composites GeometryRepresentation, the polydata's, whose
        # list cannot depend on the input: it is not offered there.
        ("a multiblock of a structured and an unstructured grid",
         pv.GroupDatasets(Input=[grid, tets]), False)]
    for what, source, wanted in inputs:
        display = pv.Show(source, view)
        offered = list(display.GetProperty("Representation").Available)
        check(("Projected Hexahedra" in offered) == wanted,
              "%s (%s): Projected Hexahedra %s (%s)" % (
                  what, display.GetXMLName(), "offered" if wanted else "not offered",
                  ", ".join(offered)))
        pv.Hide(source, view)

    # Every property the panel shows has a tooltip: the representation's own (the
    # prototype's; the display shares some with the Volume representation, whose are
    # documented), and those the display exposes in its "Projected Hexahedra" group.
    props = []
    proto = pv.servermanager.ProxyManager().SMProxyManager.GetPrototypeProxy(
        "representations", "ProjectedHexahedraRepresentation")
    it = proto.NewPropertyIterator()
    while not it.IsAtEnd():
        if not it.GetProperty().GetIsInternal():
            props.append((it.GetKey(), it.GetProperty()))
        it.Next()
    display = show(grid, view).SMProxy
    groups = [display.GetPropertyGroup(i) for i in range(display.GetNumberOfPropertyGroups())]
    group = [g for g in groups if g.GetXMLLabel() == "Projected Hexahedra"]
    if check(len(group) == 1, "the display has one property group Projected Hexahedra"):
        props += [(group[0].GetPropertyName(i), group[0].GetProperty(i))
                  for i in range(group[0].GetNumberOfProperties())]
    undocumented = sorted({name for name, prop in props if not (
        prop.GetDocumentation() and (prop.GetDocumentation().GetDescription() or "").strip())})
    check(len(props) > 20 and not undocumented,
          "the %d properties of the representation and its group are documented (not: %s)"
          % (len(props), ", ".join(undocumented)))


def case_version():
    pass  # the check is at load time, in main()


def main():
    case = sys.argv[1] if len(sys.argv) > 1 else ""
    cases = {"combustor": case_combustor, "cgns": case_cgns, "shell": case_shell,
             "badinput": case_badinput, "version": case_version, "offered": case_offered,
             "lod": case_lod}
    if case not in cases:
        print("usage: TestRepresentation.py %s" % "|".join(cases))
        return 1
    if not os.path.isfile(PLUGIN) or not os.access(PHX, os.X_OK):
        print("FAIL: PHX_PLUGIN %r and PHX_TOOL %r must be set" % (PLUGIN, PHX))
        return 1
    if case in ("combustor", "cgns") and not os.path.isdir(DATA):
        print("skip: no data directory %r (PHX_DATA_DIR)" % DATA)
        return phxtest.SKIP
    if case == "version":
        os.environ["PHX_PARAVIEW_VERSION"] = "5.11.9"
    mark = LOG.mark()
    pv.LoadPlugin(PLUGIN, remote=False, ns=globals())
    said = LOG.since(mark)
    if case == "version":
        check("built against ParaView 5.11.0 but is loaded into ParaView 5.11.9" in said and
              "rebuild" in said, "a version mismatch is explained: %r" % said[-300:])
    else:
        check("Projected Hexahedra" not in said, "the plugin loads without a warning")
    cases[case]()
    return phxtest.exit_code()


if __name__ == "__main__":
    code = main()
    # ParaView 5.11 crashes in its teardown when a script exits with a live session
    # (an X error while the render views are destroyed); close the session first.
    pv.Disconnect()
    sys.exit(code)
