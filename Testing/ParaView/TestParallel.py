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
  emission    Emission + absorption (kappa, emission), which depends on the order. From
              EMISSION_CAMERA, ParaView's order of the ranks (by their pieces' bounding
              boxes, which overlap) is wrong: the image must be wrong there (by more than
              128 levels somewhere) and the representation must have warned. Then with
              ParallelRendering "On one rank (exact order)" (the pieces sent to rank 0):
              no warning, and the image is the serial one within the bounds of
              ParaView's 8-bit image path (check_ice_t).
Environment: PHX_PLUGIN, PHX_TOOL, PHX_TEMP. Prints "TestParallel: passed" on success and
"FAIL: ..." for each failed check.
"""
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

LOG = phxparaview.WarningLog()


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
    if model not in ("absorption", "emission"):
        print("usage: TestParallel.py absorption|emission")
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

    reader = pv.XMLStructuredGridReader(FileName=[vts])
    if model == "absorption":
        # A layer of ghost cells on each piece: the representation must leave them out,
        # or the shared layers would count twice.
        reader = pv.GhostCellsGenerator(Input=reader)
    view = phxparaview.new_view(WIDTH, HEIGHT)
    display = pv.Show(reader, view)
    display.SetRepresentationType("Projected Hexahedra")
    phxparaview.use_model(display, model)
    def render(name):
        """Renders on every rank; on rank 0: (screenshot's first channel, the serial
        display of phx --method hex for the view's camera, the log since, the warnings of
        statistics()), having checked the cells the ranks drew together."""
        mark = LOG.mark()
        shot = os.path.join(TEMP, "parallel-%s.png" % name)
        pv.SaveScreenshot(shot, view, ImageResolution=[WIDTH, HEIGHT])
        # Under --symmetric every rank reads its own representation.
        stats = phxparaview.statistics(display)
        cells = stats.get("cells", 0)
        print("%s: rank %d of %d drew %d cells" % (name, rank, ranks, cells), flush=True)
        drawn, total = vtkDoubleArray(), vtkDoubleArray()
        drawn.InsertNextValue(cells)
        total.SetNumberOfTuples(1)
        controller.Reduce(drawn, total, vtkCommunicator.SUM_OP, 0)
        if rank != 0:
            return None
        args = ["--extinction-array", "kappa"] + phxparaview.view_camera_args(view, (WIDTH, HEIGHT))
        if model == "absorption":
            args += ["--model", "xray", "--quantity", "optical-depth"]
        else:
            args += ["--model", "emission", "--emission-array", "emission"]
        serial = phxtest.reference(PHX, vts, args, method="hex")[..., 0]
        check(total.GetValue(0) == CELLS,
              "%s: the ranks drew %d cells together, the grid's %d (no ghost cell twice)" % (
                  name, total.GetValue(0), CELLS))
        return (phxtest.read_png(shot)[..., 0].astype(np.float64), serial,
                LOG.since(mark), stats["warnings"])

    def off(got, want):
        """(max difference in levels, share of the pixels off by more than QUANTIZATION)."""
        diff = np.abs(got - np.clip(np.round(255.0 * want), 0, 255))
        return float(diff.max()), float((diff > QUANTIZATION).mean())

    whole = vtkXMLStructuredGridReader()
    whole.SetFileName(vts)
    whole.Update()
    CELLS = whole.GetOutput().GetNumberOfCells()

    if model == "absorption":
        phxparaview.set_camera(view, *phxparaview.SHELL_CAMERA)
        result = render("absorption")
        # Collective: every rank adds its image.
        tau, sized = summed_float_image(controller, phxparaview.mapper_of(display),
                                        "OpticalDepth")
        if rank != 0:
            return 0
        got, serial, said, warnings = result
        scale = float(serial.max())
        err = float(np.abs(tau - serial).max())
        check(sized, "rank 0's float image is %dx%d" % (WIDTH, HEIGHT))
        check(scale > 0.5 and err <= 1e-5 * scale,
              "the ranks' optical depths add up to the serial one: max error %.3g "
              "(<= 1e-5 of the largest, %.3g)" % (err, scale))
        level, wrong = off(got, 1.0 - np.exp(-serial))
        check_ice_t(level, wrong, "absorption, 2-rank screenshot vs the serial display")
        check("overlapping bounding boxes" not in said and warnings == [],
              "absorption only: no warning about the pieces' order (%r)" % warnings)
    else:
        # A view in which ParaView's order of the ranks' boxes is wrong (found by turning
        # the camera: this one and its opposite).
        phxparaview.set_camera(view, *EMISSION_CAMERA)
        result = render("emission-distributed")
        display.ParallelRendering = "On one rank (exact order)"
        exact = render("emission-one-rank")
        if rank != 0:
            return 0
        got, serial, said, warnings = result
        level, wrong = off(got, serial)
        print("emission, distributed, vs serial: max %d levels, %.2f%% of the pixels off by "
              "more than %d" % (level, 100 * wrong, QUANTIZATION))
        check("overlapping bounding boxes" in said and
              any("overlapping bounding boxes" in w for w in warnings),
              "emission, distributed: the overlapping pieces are reported, in the log (%r) "
              "and in statistics()['warnings'] (%r)" % (said[:160], [w[:60] for w in warnings]))
        check(level > 128, "emission, distributed: the image is wrong in this view (max %d "
              "levels), as the warning says" % level)
        got, serial, said, warnings = exact
        level, wrong = off(got, serial)
        check_ice_t(level, wrong, "emission, on one rank, vs the serial display")
        check("overlapping bounding boxes" not in said and warnings == [],
              "emission, on one rank: no warning (one piece, one rank; %r)" % warnings)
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
