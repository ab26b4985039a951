#!/usr/bin/python3
"""TestMapper.py [PHX [DATA_DIR]] - vtkProjectedHexahedraMapper from Python, against phx.

Renders the combustor (PLOT3D, Density through a transfer function) offscreen with the
mapper, imported from the Python package `projected_hexahedra` next to `vtkmodules`, and
checks:
  - accuracy: GetFloatImage()'s "Radiance" against `phx render --method reference` (the
    CPU ray caster in double precision) with the same camera, size and transfer function,
    for the thickness modes Fans and FragmentExact and the cell mode Tetrahedra: RMSE and
    max error over RGB below thresholds set from measurement (see THRESHOLDS);
  - GetLastRenderStatistics(): the case counts add up to the cells not culled, equal
    those of `phx stats` for the same camera, the visibility order's counts equal those
    of `phx sort`, the tet fallback and the triangle and fragment counts are consistent,
    and a zoomed view culls cells by the frustum;
  - bad input: a scalar array that does not exist gives a VTK error (ErrorEvent on the
    mapper), an empty GetFloatImage() and a window with nothing drawn.

PHX and DATA_DIR default to the environment variables PHX_TOOL and PHX_DATA_DIR.
Exit code 0: pass, 1: fail, 125: skip (the render window's context cannot run the mapper,
or there is no data directory).
"""
import os
import sys
import tempfile
import time

import numpy as np

from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkIOParallel import vtkMultiBlockPLOT3DReader
from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer,
                                         vtkRenderWindow, vtkVolume, vtkVolumeProperty,
                                         vtkWindowToImageFilter)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 (the OpenGL render window)
from vtkmodules.util.numpy_support import vtk_to_numpy

from projected_hexahedra import render_statistics as statistics, vtkProjectedHexahedraMapper

import phxtest
from phxtest import SKIP, check, run_phx

WIDTH, HEIGHT = 160, 120

# The transfer function, the single source of both the VTK functions and the phx preset
# (the nodes of Testing/Data/combustor_density.tf.json): colour nodes (x, r, g, b),
# opacity nodes (x, alpha), and the opacity's unit distance.
COLOR_NODES = [(0.198, 0.231, 0.298, 0.753),
               (0.40, 0.865, 0.865, 0.865),
               (0.55, 0.95, 0.75, 0.25),
               (0.71, 0.706, 0.016, 0.150)]
OPACITY_NODES = [(0.198, 0.0), (0.30, 0.05), (0.50, 0.35), (0.71, 0.9)]
UNIT_DISTANCE = 0.5

# (label, thickness mode, cell mode): (RMSE, max error) allowed against the reference.
# Measured on Mesa llvmpipe (2 cores), 160x120, this camera, the default (partial
# pre-integration) transfer-function integration; the images are deterministic:
#   Fans           RMSE 0.00312  max 0.0750
#   FragmentExact  RMSE 0.00311  max 0.0750
#   Tetrahedra     RMSE 0.00245  max 0.0695
# The errors are the integration's (kappa and colour linear between a segment's ends,
# not split at the transfer function's nodes) and lie at grazing rays near the
# silhouette; the face model counts for little (bilinear vs triangle faces in the
# reference: RMSE 5e-5). Thresholds are about 2.5x the RMSE and 2x the max error. For
# scale: the image upside down gives RMSE 0.143, so a row-order or camera mistake fails.
THRESHOLDS = {"Fans": (0.008, 0.15), "FragmentExact": (0.008, 0.15),
              "Auto": (0.008, 0.15), "Tetrahedra": (0.0065, 0.14)}
MODES = [("Fans", vtkProjectedHexahedraMapper.FANS, vtkProjectedHexahedraMapper.HEXAHEDRA),
         ("FragmentExact", vtkProjectedHexahedraMapper.FRAGMENT_EXACT,
          vtkProjectedHexahedraMapper.HEXAHEDRA),
         ("Auto", vtkProjectedHexahedraMapper.AUTO, vtkProjectedHexahedraMapper.HEXAHEDRA),
         ("Tetrahedra", vtkProjectedHexahedraMapper.FANS,
          vtkProjectedHexahedraMapper.TETRAHEDRA)]

# The statistics' case names, as the mapper (and phx stats) names them.
CASES = [vtkProjectedHexahedraMapper.GetCaseName(k)
         for k in range(vtkProjectedHexahedraMapper.GetNumberOfCases())]
# Cases drawn as tetrahedra in the hexahedra mode (with fan_fallbacks).
TET_CASES = ["degenerate", "nonconvex", "unclassified"]


def volume_property():
    color = vtkColorTransferFunction()
    color.SetColorSpaceToRGB()
    for x, r, g, b in COLOR_NODES:
        color.AddRGBPoint(x, r, g, b)
    opacity = vtkPiecewiseFunction()
    for x, a in OPACITY_NODES:
        opacity.AddPoint(x, a)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(UNIT_DISTANCE)
    return prop


def radiance(mapper):
    """The float image's Radiance as (H, W, 3), row 0 at the top (as phx writes)."""
    rad = phxtest.float_image(mapper, "Radiance", (WIDTH, HEIGHT))
    trans = phxtest.float_image(mapper, "Transmittance", (WIDTH, HEIGHT))
    return None if rad is None or trans is None else (rad, trans)


def window_max(window):
    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.ReadFrontBufferOff()
    grab.Update()
    return int(vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars()).max())


def main():
    phx = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("PHX_TOOL", "")
    data = sys.argv[2] if len(sys.argv) > 2 else os.environ.get("PHX_DATA_DIR", "")
    if not phx or not os.access(phx, os.X_OK):
        print("FAIL: no phx tool (argument 1 or PHX_TOOL): %r" % phx)
        return 1
    xyz = os.path.join(data, "combustor", "combxyz.bin")
    q = os.path.join(data, "combustor", "combq.bin")
    if not (os.path.isfile(xyz) and os.path.isfile(q)):
        print("skip: no combustor data under %r (argument 2 or PHX_DATA_DIR)" % data)
        return SKIP

    reader = vtkMultiBlockPLOT3DReader()
    reader.SetXYZFileName(xyz)
    reader.SetQFileName(q)
    reader.SetAutoDetectFormat(1)
    reader.Update()
    grid = reader.GetOutput().GetBlock(0)
    dims = [0, 0, 0]
    grid.GetDimensions(dims)
    ncells = (dims[0] - 1) * (dims[1] - 1) * (dims[2] - 1)
    print("combustor: %s, %d points, %d cells" % (grid.GetClassName(),
                                                   grid.GetNumberOfPoints(), ncells))

    mapper = vtkProjectedHexahedraMapper()
    mapper.SetInputData(grid)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("Density")
    errors = []

    def on_error(obj, event, message):
        errors.append(message)
    on_error.CallDataType = "string0"
    mapper.AddObserver(vtkCommand.ErrorEvent, on_error)

    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(volume_property())
    renderer = vtkRenderer()
    renderer.SetBackground(0, 0, 0)
    renderer.AddVolume(volume)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(WIDTH, HEIGHT)
    window.AddRenderer(renderer)

    if not mapper.IsRenderSupported(window):
        print("skip: the mapper cannot render in this context: %s" % mapper.GetUnsupportedReason())
        return SKIP

    # An oblique view: ResetCamera, then turned; phx gets exactly these numbers.
    renderer.ResetCamera()
    cam = renderer.GetActiveCamera()
    cam.Azimuth(35)
    cam.Elevation(30)
    cam.OrthogonalizeViewUp()
    renderer.ResetCameraClippingRange()
    view = phxtest.vtk_camera_args(cam)

    with tempfile.TemporaryDirectory(prefix="TestMapper-") as tmp:
        preset = os.path.join(tmp, "density.tf.json")
        phxtest.write_preset(preset, COLOR_NODES, OPACITY_NODES, UNIT_DISTANCE,
                             name="TestMapper combustor density")
        ref_path = os.path.join(tmp, "reference.npy")
        t0 = time.perf_counter()
        info = run_phx(phx, ["render", xyz, "--q", q, "--model", "tf", "--scalars", "Density",
                             "--tf", preset, "--size", "%dx%d" % (WIDTH, HEIGHT),
                             "--tf-tolerance", "1e-4", "--method", "reference", "--quiet",
                             "-o", ref_path] + view)
        print("reference: %.2f s (phx %.2f s), tf range %s, unit distance %s" % (
            time.perf_counter() - t0, info["seconds"], info["tf_range"],
            info["unit_distance"]))
        ref = np.load(ref_path).astype(np.float64)
        counts = run_phx(phx, ["stats", xyz] + view)
        order = run_phx(phx, ["sort", xyz, "--mode", "auto",
                              "--abuffer", "%dx%d" % (WIDTH, HEIGHT)] + view)

    check(ref.shape == (HEIGHT, WIDTH, 3), "reference image is %dx%dx3" % (HEIGHT, WIDTH))
    lit = float((ref.max(axis=2) > 0.01).mean())
    check(0.1 < lit < 0.9 and ref.max() < 1.0,
          "reference image is not blank or saturated (%.0f%% lit)" % (100 * lit))

    for label, thickness, cells in MODES:
        mapper.SetThicknessMode(thickness)
        mapper.SetCellMode(cells)
        window.Render()
        st = statistics(mapper)
        got = radiance(mapper)
        if not check(got is not None, "%s: float image of %dx%d" % (label, WIDTH, HEIGHT)):
            continue
        rad, trans = got
        d = rad - ref
        rmse, emax = float(np.sqrt((d ** 2).mean())), float(np.abs(d).max())
        max_rmse, max_err = THRESHOLDS[label]
        print("%s: %.3f s a frame, RMSE %.5f (limit %.4f), max error %.4f (limit %.3f)" % (
            label, st["total_seconds"], rmse, max_rmse, emax, max_err))
        check(rmse <= max_rmse, "%s: RMSE vs reference %.5f <= %.4f" % (label, rmse, max_rmse))
        check(emax <= max_err, "%s: max error vs reference %.4f <= %.3f" % (label, emax, max_err))
        check(trans.min() >= 0 and trans.max() <= 1 + 1e-6 and trans.min() < 0.9,
              "%s: transmittance in [0, 1] and the volume absorbs (min %.3f)" % (
                  label, trans.min()))
        check(np.all(trans[rad.max(axis=2) == 0] > 0.999),
              "%s: transmittance 1 where nothing is drawn" % label)

        # The statistics: every cell is classified or culled, the fallback draws 1 to 6
        # tets per cell it takes (5 or 6 for a whole hexahedron), counts as in phx stats.
        total = sum(st[k] for k in CASES)
        check(st["cells"] == ncells, "%s: statistics cells %d == %d" % (label, st["cells"], ncells))
        check(total + st["culled_empty"] + st["culled_frustum"] + st["subpixel_culled"] +
              st["centre_cells"] == st["cells"],
              "%s: sum of the case counts %d + culled %d + %d + %d (sub-pixel) + %d drawn by "
              "their centres == cells %d" % (
                  label, total, st["culled_empty"], st["culled_frustum"],
                  st["subpixel_culled"], st["centre_cells"], st["cells"]))
        # phx stats classifies every cell; the mapper leaves out those between pixel
        # centres, and those it draws by their centres, before classifying them.
        check(all(st[k] <= counts[k] for k in CASES) and
              sum(counts[k] - st[k] for k in CASES) ==
              st["subpixel_culled"] + st["centre_cells"],
              "%s: case counts are phx stats' for the same camera, less the %d cells culled "
              "between pixel centres and the %d drawn by their centres" % (
                  label, st["subpixel_culled"], st["centre_cells"]))
        check(st["standard"] > 0.8 * total, "%s: standard cells are most (%d of %d)" % (
            label, st["standard"], total))
        if cells == vtkProjectedHexahedraMapper.TETRAHEDRA:
            check(5 * total <= st["tets_emitted"] <= 6 * total,
                  "%s: %d tets for %d cells (5 or 6 each)" % (label, st["tets_emitted"], total))
        else:
            fb = sum(st[k] for k in TET_CASES) + st["fan_fallbacks"]
            check(fb <= st["tets_emitted"] <= 6 * fb,
                  "%s: %d tets for %d fallback cells" % (label, st["tets_emitted"], fb))
        check(st["triangles"] >= total and st["fragments"] > 0.5 * lit * WIDTH * HEIGHT,
              "%s: %d triangles, %d fragments" % (label, st["triangles"], st["fragments"]))
        # The order (Auto: exact, since the combustor's boundary is not convex) is phx
        # sort's for this camera and an A-buffer of the window's size.
        check(st["sort_mode"] == order["mode"] and
              all(st[k] == order[k] for k in ("edges", "abuffer_edges", "layers",
                                              "cycles_broken")),
              "%s: visibility order %s (%d edges, %d from the A-buffer, %d layers, %d cycles "
              "broken) as phx sort's" % (label, st["sort_mode"], st["edges"],
                                          st["abuffer_edges"], st["layers"],
                                          st["cycles_broken"]))
        check(st["total_seconds"] > 0, "%s: timed (%.3f s)" % (label, st["total_seconds"]))
        # Auto (Tolerance 1e-4 by default) splits the combustor's cells between the models;
        # the other modes count none.
        if label == "Auto":
            check(mapper.GetTolerance() == 1e-4 and "ThicknessMode: Auto" in str(mapper)
                  and "Tolerance: 0.0001" in str(mapper), "Auto: Tolerance and PrintSelf")
            check(st["auto_fans_cells"] > 0 and st["auto_exact_cells"] > 0,
                  "Auto: %d cells as fans, %d exact" % (st["auto_fans_cells"],
                                                        st["auto_exact_cells"]))
        else:
            check(st["auto_fans_cells"] == st["auto_exact_cells"] == 0,
                  "%s: no cells counted by Auto" % label)
    # Auto integration (SetTransferFunctionIntegrationToAuto): the segments whose estimated
    # error exceeds Tolerance are cut into pre-integrated pieces, so the image is closer to
    # the reference than pre-integration's, and the cells are counted.
    mapper.SetThicknessModeToFragmentExact()
    mapper.SetCellModeToHexahedra()
    errs = {}
    for name in ("PreIntegrated", "Auto"):
        mapper.SetTransferFunctionIntegration(
            vtkProjectedHexahedraMapper.PREINTEGRATED if name == "PreIntegrated"
            else vtkProjectedHexahedraMapper.AUTO_INTEGRATION)
        window.Render()
        got, st = radiance(mapper), statistics(mapper)
        if got is not None:
            errs[name] = float(np.sqrt(((got[0] - ref) ** 2).mean()))
    print("integration against the reference: %s" % errs)
    check(len(errs) == 2 and errs["Auto"] < 0.9 * errs["PreIntegrated"],
          "Auto integration: RMSE %s below pre-integration's" % errs)
    check(st["tf_cut_cells"] > 0 and 0 < st["tf_whole_cells"] + st["tf_cut_cells"] <= ncells
          and "TransferFunctionIntegration: Auto" in str(mapper),
          "Auto integration: %d cells kept whole, %d may be cut, and PrintSelf" % (
              st["tf_whole_cells"], st["tf_cut_cells"]))
    mapper.SetTransferFunctionIntegration(vtkProjectedHexahedraMapper.PREINTEGRATED)
    check(window_max(window) > 0, "the window shows the volume")
    check(not errors, "no VTK errors while rendering (%d)" % len(errors))

    # A zoomed view: cells wholly outside the window are culled and counted.
    cam.Zoom(3)
    renderer.ResetCameraClippingRange()
    mapper.SetThicknessModeToFans()
    mapper.SetCellModeToHexahedra()
    window.Render()
    st = statistics(mapper)
    total = sum(st[k] for k in CASES)
    check(st["culled_frustum"] > 0 and
          total + st["culled_empty"] + st["culled_frustum"] + st["subpixel_culled"] +
          st["centre_cells"] == st["cells"] == ncells,
          "zoomed: %d classified + %d culled (frustum) + %d culled (empty) == %d cells" % (
              total, st["culled_frustum"], st["culled_empty"], ncells))

    # A scalar array that does not exist: a VTK error, no float image, nothing drawn.
    mapper.SelectScalarArray("NoSuchArray")
    window.Render()
    check(len(errors) == 1 and "NoSuchArray" in errors[0],
          "missing scalar array: one VTK error naming it (%s)" % (
              " | ".join(e.strip().splitlines()[-1] for e in errors) or "none"))
    img = mapper.GetFloatImage()
    check(img.GetNumberOfPoints() == 0 and img.GetPointData().GetNumberOfArrays() == 0,
          "missing scalar array: GetFloatImage() is empty (%d points)" % img.GetNumberOfPoints())
    check(window_max(window) == 0, "missing scalar array: nothing drawn in the window")

    code = phxtest.exit_code()
    if code == 0:
        print("all checks passed")
    return code


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as e:  # a crash in the test is a failure, never a skip
        import traceback
        traceback.print_exc()
        print("FAIL: %s" % e)
        sys.exit(1)
