"""phxparaview: what the ParaView scripts share (TestRepresentation.py, TestParallel.py,
TestClientServer.py, Testing/Benchmarks/bench_parallel.py): a plain render view, the
gen:shell camera, phx's camera options from a view, a display's mapper and its case names,
the plugin's statistics of a display and the cells they account for, a display set to "Projected Hexahedra" with an
absorption model, and a warning log."""
from paraview import simple as pv
from vtkmodules.vtkCommonCore import vtkOutputWindow

import phxtest

# The camera of the paper's shell figures (and of `make demo`).
SHELL_CAMERA = ((2.2, -2.6, 2.4), (0.0, 0.3, 0.5), (0.0, 0.0, 1.0))


def new_view(width, height):
    """A render view of that size, black, without the orientation axes."""
    view = pv.CreateRenderView()
    view.ViewSize = [width, height]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = [0.0, 0.0, 0.0]
    return view


def set_camera(view, position, focal_point, view_up):
    view.CameraPosition = list(position)
    view.CameraFocalPoint = list(focal_point)
    view.CameraViewUp = list(view_up)


def view_camera_args(view, size):
    """phx render's camera options (and --size), read from the view proxy's properties."""
    parallel = view.CameraParallelProjection
    return phxtest.camera_args(view.CameraPosition, view.CameraFocalPoint, view.CameraViewUp,
                               view.CameraViewAngle,
                               view.CameraParallelScale if parallel else None, size)


def mapper_of(display):
    """This process's vtkProjectedHexahedraMapper behind a display (the actor has it from
    the display's first render on)."""
    import projected_hexahedra  # noqa: F401 (the mapper's Python class)
    active = display.GetClientSideObject().GetActiveRepresentation()
    return active.GetActor().GetMapper()


def case_names():
    """The mapper's case names, in the order of its statistics (the mapper's own list,
    through its Python class, not the plugin)."""
    from projected_hexahedra import vtkProjectedHexahedraMapper
    return [vtkProjectedHexahedraMapper.GetCaseName(k)
            for k in range(vtkProjectedHexahedraMapper.GetNumberOfCases())]


def statistics(display):
    """projected_hexahedra_paraview.statistics(display): the plugin's module, importable
    once the plugin is loaded into this process."""
    import projected_hexahedra_paraview
    return projected_hexahedra_paraview.statistics(display)


def cells_accounted(stats):
    """(classified, accounted): the cells a statistics() dict counts in its cases, and those
    with the culled ones and the cells drawn by their centres, which add up to its "cells"."""
    classified = sum(stats["cases"].values())
    return classified, classified + sum(stats.get(k, 0) for k in (
        "culled_empty", "culled_frustum", "subpixel_culled", "centre_cells"))


def use_model(display, model, extinction="kappa", emission="emission"):
    """model "absorption" (Absorption only) or "emission" (Emission + absorption) on the
    cell arrays given."""
    display.ExtinctionArray = ["CELLS", extinction]
    if model == "absorption":
        display.OpticalModel = "Absorption only"
    else:
        display.OpticalModel = "Emission + absorption"
        display.EmissionArray = ["CELLS", emission]


class WarningLog:
    """The warnings and errors of this process, as the output window announces them (it
    still prints them): mark() now, since(mark) the text given after it."""

    def __init__(self):
        self.texts = []

        def on_text(obj, event, text):
            self.texts.append("%s: %s" % (event, text))
        on_text.CallDataType = "string0"
        self._callback = on_text  # kept alive with the log
        for event in ("WarningEvent", "ErrorEvent"):
            vtkOutputWindow.GetInstance().AddObserver(event, on_text)

    def mark(self):
        return len(self.texts)

    def since(self, mark):
        return "".join(self.texts[mark:])
