"""TestParallel.py MODEL - "Projected Hexahedra" on MPI ranks: mpiexec -n 2 pvbatch --symmetric.

The built-in gen:shell, saved as .vts by `phx export`, is read by ParaView's XML reader,
which splits its extent across the ranks; every rank renders its piece and ParaView
(IceT) composites the ranks' images in the order of the pieces' bounding boxes.
MODEL:
  absorption  Absorption only (kappa), the pieces given a layer of ghost cells (ParaView's
              GhostCellsGenerator), which the representation must crop. The optical
              depth is a sum over the cells, so the
              ranks' float images (GetFloatImage() of each rank's mapper) must add up to
              the serial one (`phx render --method hex`, the same GPU compositor on the
              whole grid) within fp32 rounding, and the composited screenshot must match
              the serial display 1 - exp(-tau) within 8-bit quantization. No warning.
  emission    Emission + absorption (kappa, emission), which depends on the order, with
              the default ParallelRendering "Distributed (exact order)": one kd-tree box
              per rank, a halo of cells, each rank cropped to its box and ParaView's IceT
              ordered compositing given the boxes. From views where the pieces overlap
              (EMISSION_CAMERA, perspective; a parallel view; the camera inside the
              grid) the screenshot must be the serial render (`phx render --method hex`)
              and the CPU reference within the bounds of ParaView's 8-bit image path
              (check_ice_t), with no warning. The ranks' shares of the cells add up to
              the grid's, each at most 1.3 times an even share. Then "Pieces as they
              are": the pieces' boxes overlap, so the representation warns (the
              error of ParaView's box order is printed: with 3 ranks 1.6% of the pixels
              are off by more than 2 levels); and "On one rank (exact order)": the serial
              image, no warning. Then a transfer function over the point array density,
              distributed: with each rank's ColorBy range (its own piece's, under
              --symmetric) the ranks' different functions are warned; with one range on
              every rank the same views match the serial render (`phx render --tf`, the
              same preset) and the CPU reference within check_ice_t, with no warning.
  multiblock  gen:shell cut into 3 blocks along i (ExtractSubset, GroupDatasets),
              emission + absorption, then the transfer function over density with one
              range: "Distributed (exact order)" against "On one rank (exact order)" (the
              blocks gathered and sorted as one scene) in three views, in every colour
              channel, within check_ice_t, no warning.
Environment: PHX_PLUGIN, PHX_TOOL, PHX_TEMP. Prints "TestParallel: passed" on success and
"FAIL: ..." for each failed check.
"""
import json
import os
import sys

import numpy as np

from paraview import simple as pv
from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkFloatArray
from vtkmodules.vtkIOXML import vtkXMLStructuredGridReader
from vtkmodules.vtkParallelCore import vtkCommunicator, vtkMultiProcessController
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import phxparaview
import phxtest
from phxtest import check

WIDTH, HEIGHT = 240, 180
PLUGIN = os.environ.get("PHX_PLUGIN", "")
PHX = os.environ.get("PHX_TOOL", "")
TEMP = os.environ.get("PHX_TEMP", ".")
QUANTIZATION = 2  # 8-bit levels
# A view of gen:shell from which ParaView's box order of the 2 ranks' pieces is wrong.
EMISSION_CAMERA = ((3.9847102192104997, 3.5935688752878687, 0.5), (0.0, 0.25, 0.5),
                   (-0.6427876096865394, 0.7660444431189781, 0.0))

# Views of gen:shell where the ranks' parts overlap on screen: (camera, parallel scale or
# None for perspective, view angle).
VIEWS = {
    "perspective": (EMISSION_CAMERA, None, 30),
    "parallel": (EMISSION_CAMERA, 1.3, 30),
    "inside": (((-0.1, 0.95, 0.5), (-0.9, 0.3, 0.5), (0.0, 0.0, 1.0)), None, 70),
}

LOG = phxparaview.WarningLog()


def set_view(view, name):
    camera, scale, angle = VIEWS[name]
    phxparaview.set_camera(view, *camera)
    view.CameraParallelProjection = 1 if scale else 0
    if scale:
        view.CameraParallelScale = scale
    view.CameraViewAngle = angle


def transfer_function(display, scalar_range=None):
    """The Transfer function model on the point array density, ParaView's default map
    (Cool to Warm and its opacity ramp over the data range) interpolated in RGB. Given a
    scalar_range, both functions are rescaled onto it on every rank, and never again: under
    pvbatch --symmetric each rank's ColorBy rescales them to its own piece's range. Returns
    their preset (JSON) for `phx render --tf`, written by rank 0, or None."""
    display.OpticalModel = "Transfer function"
    pv.ColorBy(display, ("POINTS", "density"))
    lut = pv.GetColorTransferFunction("density")
    pwf = pv.GetOpacityTransferFunction("density")
    lut.ColorSpace = "RGB"
    if scalar_range is None:
        return None
    lut.AutomaticRescaleRangeMode = "Never"  # the opacity function follows the colours'
    for f in (lut, pwf):
        f.RescaleTransferFunction(*scalar_range)
    path = os.path.join(TEMP, "parallel-tf.json")
    controller = vtkMultiProcessController.GetGlobalController()
    if controller.GetLocalProcessId() == 0:
        with open(path, "w") as f:
            json.dump([{"RGBPoints": list(lut.RGBPoints), "Points": list(pwf.Points),
                        "ColorSpace": "RGB",
                        "ScalarOpacityUnitDistance": display.ScalarOpacityUnitDistance}], f)
    controller.Barrier()
    return path


def density_range(vts):
    reader = vtkXMLStructuredGridReader()
    reader.SetFileName(vts)
    reader.Update()
    return reader.GetOutput().GetPointData().GetArray("density").GetRange()


def check_ice_t(level, wrong, what):
    """Bounds of the difference that ParaView's 8-bit image path (IceT) leaves in any
    translucent image, ParaView's own Volume's too (README, "In parallel"; measured up to
    0.84% of the pixels off by more than 2 levels, at most 39 levels, over 12 views)."""
    check(wrong <= 0.01 and level <= 64,
          "%s: %.2f%% of the pixels off by more than %d levels (<= 1%%), max %d levels "
          "(<= 64)" % (what, 100 * wrong, QUANTIZATION, level))


def summed_float_image(controller, mapper, name):
    """The ranks' float images of array NAME, added on rank 0 (row 0 at the top)."""
    got = phxtest.float_image(mapper, name, (WIDTH, HEIGHT))
    mine = np.zeros((HEIGHT, WIDTH), np.float32) if got is None else got.astype(np.float32)
    src = numpy_to_vtk(np.ascontiguousarray(mine).ravel(), deep=1)
    dst = vtkFloatArray()
    dst.SetNumberOfTuples(src.GetNumberOfTuples())
    controller.Reduce(src, dst, vtkCommunicator.SUM_OP, 0)
    return vtk_to_numpy(dst).reshape(HEIGHT, WIDTH).astype(np.float64), got is not None


def main():
    model = sys.argv[1] if len(sys.argv) > 1 else ""
    if model not in ("absorption", "emission", "multiblock"):
        print("usage: TestParallel.py absorption|emission|multiblock")
        return 1
    controller = vtkMultiProcessController.GetGlobalController()
    rank, ranks = controller.GetLocalProcessId(), controller.GetNumberOfProcesses()
    if ranks < 2:
        print("skip: %d rank (run under mpiexec -n 2 pvbatch --symmetric)" % ranks)
        return phxtest.SKIP
    pv.LoadPlugin(PLUGIN, remote=False, ns=globals())
    vts = os.path.join(TEMP, "shell.vts")
    if rank == 0:
        phxtest.run_phx(PHX, ["export", "gen:shell", "-o", vts])
    controller.Barrier()

    if model == "multiblock":
        return multiblock(controller, rank, ranks)
    reader = pv.XMLStructuredGridReader(FileName=[vts])
    if model == "absorption":
        # A layer of ghost cells on each piece: the representation must leave them out,
        # or the shared layers would count twice.
        reader = pv.GhostCellsGenerator(Input=reader)
    else:
        # Emission at most kappa (half the shell's, at most kappa), so that each segment's
        # radiance stays below its opacity (1 - T): IceT blends the ranks' 8-bit images
        # without saturating (a sum above 255 wraps around), so brighter scenes cannot be
        # composited across ranks by ParaView (the representation warns, checked below).
        reader = pv.Calculator(Input=reader, AttributeType="Cell Data",
                               ResultArrayName="emission_half", Function="min(0.5*emission,kappa)")
    view = phxparaview.new_view(WIDTH, HEIGHT)
    display = pv.Show(reader, view)
    display.SetRepresentationType("Projected Hexahedra")
    phxparaview.use_model(display, model, emission="emission" if model == "absorption"
                          else "emission_half")
    if model != "absorption":
        half = os.path.join(TEMP, "shell-half.vts")
        if rank == 0:
            phxtest.run_phx(PHX, ["export", "gen:shell", "-o", half])
            writer = vtkXMLStructuredGridReader()
            writer.SetFileName(half)
            writer.Update()
            grid = writer.GetOutput()
            e = vtk_to_numpy(grid.GetCellData().GetArray("emission"))
            k = vtk_to_numpy(grid.GetCellData().GetArray("kappa"))
            arr = numpy_to_vtk(np.minimum(0.5 * e, k), deep=1)
            arr.SetName("emission_half")
            grid.GetCellData().AddArray(arr)
            from vtkmodules.vtkIOXML import vtkXMLStructuredGridWriter
            w = vtkXMLStructuredGridWriter()
            w.SetFileName(half)
            w.SetInputData(grid)
            # Inline data, as phx export writes: VTK 9.2's reader fails on appended data
            # under a libexpat with reparse deferral (docs/design.md, Environment pitfalls).
            w.SetDataModeToBinary()
            w.Write()
            del w, writer, grid
        controller.Barrier()

    # The grid's cells, from the file every rank's reader read.
    whole = vtkXMLStructuredGridReader()
    whole.SetFileName(vts)
    whole.Update()
    cells = whole.GetOutput().GetNumberOfCells()
    if model != "absorption":
        vts = os.path.join(TEMP, "shell-half.vts")  # the serial renders' input

    def serial(method):
        args = ["--extinction-array", "kappa"] + phxparaview.view_camera_args(view, (WIDTH, HEIGHT))
        if model == "absorption":
            args += ["--model", "xray", "--quantity", "optical-depth"]
        else:
            args += ["--model", "emission", "--emission-array", "emission_half"]
        if method == "reference":
            args += ["--face-model", "triangles"]
        return phxtest.reference(PHX, vts, args, method=method)[..., 0]

    if model == "absorption":
        phxparaview.set_camera(view, *phxparaview.SHELL_CAMERA)
        result = render(controller, view, display, "absorption")
        # Collective: every rank adds its image.
        tau, sized = summed_float_image(controller, phxparaview.mapper_of(display),
                                        "OpticalDepth")
        if rank != 0:
            return 0
        want = serial("hex")
        check(result["sum"][0] == cells,
              "the ranks drew %d cells together, the grid's %d (no ghost cell twice)" % (
                  result["sum"][0], cells))
        scale = float(want.max())
        err = float(np.abs(tau - want).max())
        check(sized, "rank 0's float image is %dx%d" % (WIDTH, HEIGHT))
        check(scale > 0.5 and err <= 1e-5 * scale,
              "the ranks' optical depths add up to the serial one: max error %.3g "
              "(<= 1e-5 of the largest, %.3g)" % (err, scale))
        level, wrong = off(result["shot"], 1.0 - np.exp(-want))
        check_ice_t(level, wrong, "absorption, %d-rank screenshot vs the serial display" % ranks)
        check("overlapping bounding boxes" not in result["said"] and result["warnings"] == [],
              "absorption only: no warning about the pieces' order (%r)" % result["warnings"])
        return phxtest.exit_code()

    # Distributed (exact order), the default, from views where the pieces overlap.
    for name in VIEWS:
        set_view(view, name)
        result = render(controller, view, display, "distributed-" + name)
        if rank != 0:
            continue
        share, held = result["sum"][1], result["sum"][2]
        print("%s, %d ranks: shares of the cells add up to %d (the grid's %d), the largest %d "
              "(an even share %.0f), %d held with the halos" % (
                  name, ranks, share, cells, result["max"][1], cells / ranks, held))
        check(share == cells, "%s: the ranks' shares add up to the grid's %d cells (%d)" % (
            name, cells, share))
        check(result["max"][1] <= 1.3 * cells / ranks,
              "%s: no rank holds more than 1.3 times an even share (%d)" % (name, result["max"][1]))
        for method in ("hex", "reference"):
            level, wrong = off(result["shot"], serial(method))
            print("%s, distributed vs %s: max %d levels, %.2f%% of the pixels off by more than %d" % (
                name, method, level, 100 * wrong, QUANTIZATION))
            check_ice_t(level, wrong, "%s, %d ranks, distributed, vs the serial %s" % (
                name, ranks, method))
        check(not result["warnings"] and "overlapping bounding boxes" not in result["said"],
              "%s, distributed: no warning (%r)" % (name, result["warnings"]))
    # The shell's own emission (0.625) is above kappa in some cells: brighter than opaque,
    # which IceT's 8-bit blend cannot composite (it wraps around): said at run time.
    display.EmissionArray = ["CELLS", "emission"]
    bright = render(controller, view, display, "distributed-bright")
    display.EmissionArray = ["CELLS", "emission_half"]
    if rank == 0:
        check(any("brighter than it is opaque" in w for w in bright["warnings"]),
              "emission above extinction on several ranks: the 8-bit blend's limit is warned "
              "(%r)" % [w[:80] for w in bright["warnings"]])
    # The other modes, from the view where the pieces' box order is wrong.
    phxparaview.set_camera(view, *EMISSION_CAMERA)
    view.CameraParallelProjection = 0
    view.CameraViewAngle = 30
    display.ParallelRendering = "Pieces as they are (bounding-box order)"
    pieces = render(controller, view, display, "emission-pieces")
    display.ParallelRendering = "On one rank (exact order)"
    exact = render(controller, view, display, "emission-one-rank")
    display.ParallelRendering = "Distributed (exact order)"
    transfer_views(controller, view, display, vts)
    set_view(view, "perspective")  # the emission checks' serial renders below
    if rank != 0:
        return 0
    want = serial("hex")
    level, wrong = off(pieces["shot"], want)
    print("emission, pieces, vs serial: max %d levels, %.2f%% of the pixels off by more than %d"
          % (level, 100 * wrong, QUANTIZATION))
    check("overlapping bounding boxes" in pieces["said"] and
          any("overlapping bounding boxes" in w for w in pieces["warnings"]),
          "emission, pieces: the overlapping pieces are reported, in the log (%r) and in "
          "statistics()['warnings'] (%r)" % (pieces["said"][:160], [w[:60] for w in pieces["warnings"]]))
    level, wrong = off(exact["shot"], want)
    check_ice_t(level, wrong, "emission, on one rank, vs the serial display")
    check("overlapping bounding boxes" not in exact["said"] and exact["warnings"] == [],
          "emission, on one rank: no warning (one piece, one rank; %r)" % exact["warnings"])
    return phxtest.exit_code()


def transfer_views(controller, view, display, vts):
    """A transfer function over density, distributed: each rank's own range (ColorBy under
    --symmetric) is warned; one range on every rank matches the serial render (`phx render
    --tf` of the same preset) and the CPU reference in every view, within check_ice_t and
    with no warning."""
    rank, ranks = controller.GetLocalProcessId(), controller.GetNumberOfProcesses()
    transfer_function(display)
    set_view(view, "perspective")
    own = render(controller, view, display, "tf-own-ranges")
    if rank == 0:
        check(any("were given different transfer functions" in w for w in own["warnings"]),
              "transfer function, each rank's ColorBy over its own piece's range: the ranks' "
              "different functions are warned (%r)" % [w[:60] for w in own["warnings"]])
    preset = transfer_function(display, density_range(vts))
    for name in VIEWS:
        set_view(view, name)
        result = render(controller, view, display, "tf-" + name)
        if rank != 0:
            continue
        for method in ("hex", "reference"):
            args = ["--model", "tf", "--scalars", "density", "--tf", preset]
            args += phxparaview.view_camera_args(view, (WIDTH, HEIGHT))
            if method == "reference":
                args += ["--face-model", "triangles"]
            level, wrong = off(result["rgb"], phxtest.reference(PHX, vts, args, method=method))
            print("transfer function, %s, %d ranks, distributed vs %s: max %d levels, %.2f%% of "
                  "the pixel channels off by more than %d" % (
                      name, ranks, method, level, 100 * wrong, QUANTIZATION))
            check_ice_t(level, wrong, "transfer function, %s, %d ranks, distributed, vs the "
                        "serial %s" % (name, ranks, method))
        check(result["rgb"].max() > 30, "transfer function, %s: the image shows the volume" % name)
        check(not result["warnings"], "transfer function, %s, distributed, one range: no warning "
              "(%r)" % (name, result["warnings"]))


def off(got, want):
    """(max difference in levels, share of the pixels off by more than QUANTIZATION)."""
    diff = np.abs(got - np.clip(np.round(255.0 * want), 0, 255))
    return float(diff.max()), float((diff > QUANTIZATION).mean())


def reduced(controller, values, op):
    src, dst = vtkDoubleArray(), vtkDoubleArray()
    for v in values:
        src.InsertNextValue(v)
    dst.SetNumberOfTuples(len(values))
    controller.Reduce(src, dst, op, 0)
    return [dst.GetValue(k) for k in range(len(values))]


def render(controller, view, display, name):
    """Renders on every rank (collective); on rank 0 a dict: shot (the screenshot's first
    channel), rgb (its colour channels), said (the log since), warnings (statistics()'s), and sum and max over the
    ranks of (cells drawn, region_cells, held_cells)."""
    mark = LOG.mark()
    shot = os.path.join(TEMP, "parallel-%s.png" % name)
    pv.SaveScreenshot(shot, view, ImageResolution=[WIDTH, HEIGHT])
    # Under --symmetric every rank reads its own representation.
    stats = phxparaview.statistics(display)
    values = [float(stats.get(k, 0)) for k in ("cells", "region_cells", "held_cells")]
    print("%s: rank %d drew %d cells (region %d, held %d)" % (
        name, controller.GetLocalProcessId(), values[0], values[1], values[2]), flush=True)
    sums = reduced(controller, values, vtkCommunicator.SUM_OP)
    maxs = reduced(controller, values, vtkCommunicator.MAX_OP)
    if controller.GetLocalProcessId() != 0:
        return None
    rgb = phxtest.read_png(shot)[..., :3].astype(np.float64)
    return {"shot": rgb[..., 0], "rgb": rgb, "said": LOG.since(mark),
            "warnings": stats["warnings"], "sum": sums, "max": maxs}


def compare_modes(controller, view, display, base, what, name):
    """From the camera base turned by 3 azimuths: "Distributed (exact order)" against "On
    one rank (exact order)" (the gathered, exactly sorted scene) in every colour channel,
    within check_ice_t, with no warning, the ranks' shares adding up to the grid."""
    rank, ranks = controller.GetLocalProcessId(), controller.GetNumberOfProcesses()
    for turn in (0, 100, 215):
        view.CameraPosition, view.CameraFocalPoint, view.CameraViewUp = [list(v) for v in base]
        view.GetActiveCamera().Azimuth(turn)
        display.ParallelRendering = "Distributed (exact order)"
        dist = render(controller, view, display, "%s-%d" % (name, turn))
        display.ParallelRendering = "On one rank (exact order)"
        one = render(controller, view, display, "%s-one-%d" % (name, turn))
        if rank != 0:
            continue
        diff = np.abs(dist["rgb"] - one["rgb"])
        level, wrong = float(diff.max()), float((diff > QUANTIZATION).mean())
        print("%s, azimuth %d, %d ranks, distributed vs one rank: max %d levels, %.2f%% of the "
              "pixel channels off by more than %d" % (what, turn, ranks, level, 100 * wrong,
                                                      QUANTIZATION))
        check(one["rgb"].max() > 30, "%s, azimuth %d: the image shows the volume" % (what, turn))
        check_ice_t(level, wrong, "%s, azimuth %d, distributed vs one rank" % (what, turn))
        check(not dist["warnings"], "%s, distributed: no warning (%r)" % (what, dist["warnings"]))
        check(one["sum"][0] > 0 and dist["sum"][1] == one["sum"][0],
              "%s: the shares add up to the %d cells one rank draws (%d)" % (
                  what, one["sum"][0], dist["sum"][1]))


def multiblock(controller, rank, ranks):
    """gen:shell cut into 3 structured blocks along i (ExtractSubset, then GroupDatasets: a
    multiblock whose blocks share faces, as a multiblock CFD grid's), split further across
    the ranks by the reader, emission + absorption (E <= kappa): distributed against one
    rank (the gathered, exactly sorted scene)."""
    vts = os.path.join(TEMP, "shell.vts")
    if rank == 0:
        phxtest.run_phx(PHX, ["export", "gen:shell", "-o", vts])
    controller.Barrier()
    reader = pv.XMLStructuredGridReader(FileName=[vts])
    blocks = [pv.ExtractSubset(Input=reader, VOI=[i0, i1, 0, 8, 0, 4])
              for i0, i1 in ((0, 8), (8, 16), (16, 24))]
    field = pv.Calculator(Input=pv.GroupDatasets(Input=blocks), AttributeType="Cell Data",
                          ResultArrayName="emission_half", Function="min(0.5*emission,kappa)")
    view = phxparaview.new_view(WIDTH, HEIGHT)
    display = pv.Show(field, view)
    display.SetRepresentationType("Projected Hexahedra")
    phxparaview.use_model(display, "emission", emission="emission_half")
    pv.ResetCamera(view)
    base = (tuple(view.CameraPosition), tuple(view.CameraFocalPoint), tuple(view.CameraViewUp))
    compare_modes(controller, view, display, base, "multiblock", "multiblock")
    # A transfer function over density, one range on every rank.
    transfer_function(display, density_range(vts))
    compare_modes(controller, view, display, base, "multiblock, transfer function", "multiblock-tf")
    return phxtest.exit_code()


if __name__ == "__main__":
    # No sys.exit: under pvbatch --symmetric it ends a rank without MPI_Finalize. The
    # test passes on the line below (CTest's PASS_REGULAR_EXPRESSION) and fails on FAIL:.
    code = main()
    if code == 0 and vtkMultiProcessController.GetGlobalController().GetLocalProcessId() == 0:
        print("TestParallel: passed", flush=True)
    elif code == phxtest.SKIP:
        print("TestParallel: skipped", flush=True)
    pv.Disconnect()  # see TestRepresentation.py: ParaView's teardown with a live session
