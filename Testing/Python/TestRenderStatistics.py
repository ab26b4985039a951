"""projected_hexahedra.render_statistics: the mapper's vtkFieldData as a plain dict.

1. Field data built here, of every shape the docstring names (one value, several tuples,
   several components; double, float, integer and string arrays), against the dict
   written out by hand.
2. A real frame (a 2x3x4 box of hexahedra, absorption only): the dict against the field
   data itself, array by array; empty before the first frame.

/usr/bin/python3 TestRenderStatistics.py, with the build's lib/python3/dist-packages on
PYTHONPATH. Exit 0 pass, 1 fail, 125 skip (the context cannot run the mapper).
"""
import sys

from vtkmodules.vtkCommonCore import (vtkDoubleArray, vtkFloatArray, vtkIdTypeArray,
                                      vtkIntArray, vtkPoints, vtkStringArray)
from vtkmodules.vtkCommonDataModel import vtkFieldData, vtkStructuredGrid
from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkVolume
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 (the OpenGL render window)

from projected_hexahedra import render_statistics, vtkProjectedHexahedraMapper

SKIP = 125
failures = []


def check(what, got, want):
    ok = got == want and type(got) is type(want)
    print("%s %s: %r" % ("ok" if ok else "FAIL", what, got))
    if not ok:
        print("    want %r" % (want,))
        failures.append(what)


class FieldDataHolder:
    """Stands for a mapper: render_statistics only calls GetLastRenderStatistics()."""

    def __init__(self, fd):
        self.fd = fd

    def GetLastRenderStatistics(self):
        return self.fd


def add(fd, cls, name, comps, values):
    a = cls()
    a.SetName(name)
    if cls is vtkStringArray:
        for v in values:
            a.InsertNextValue(v)
    else:
        a.SetNumberOfComponents(comps)
        for v in values:
            a.InsertNextValue(v)
    fd.AddArray(a)


def shapes():
    fd = vtkFieldData()
    add(fd, vtkDoubleArray, "one_double", 1, [2.5])
    add(fd, vtkIntArray, "one_int", 1, [7])
    add(fd, vtkStringArray, "one_string", 1, ["mpvo"])
    add(fd, vtkDoubleArray, "three_doubles", 1, [1.0, -2.0, 0.25])
    add(fd, vtkFloatArray, "two_pairs", 2, [1.5, 2.5, 3.5, 4.5])
    add(fd, vtkIdTypeArray, "one_triple", 3, [4, 5, 6])
    add(fd, vtkStringArray, "two_strings", 1, ["a", "b"])
    add(fd, vtkDoubleArray, "empty", 1, [])
    check("every shape", render_statistics(FieldDataHolder(fd)), {
        "one_double": 2.5,
        "one_int": 7,
        "one_string": "mpvo",
        "three_doubles": [1.0, -2.0, 0.25],
        "two_pairs": [(1.5, 2.5), (3.5, 4.5)],
        "one_triple": (4, 5, 6),
        "two_strings": ["a", "b"],
        "empty": [],
    })


def box(nx, ny, nz):
    grid = vtkStructuredGrid()
    grid.SetDimensions(nx + 1, ny + 1, nz + 1)
    pts = vtkPoints()
    for k in range(nz + 1):
        for j in range(ny + 1):
            for i in range(nx + 1):
                pts.InsertNextPoint(i, j, k)
    grid.SetPoints(pts)
    kappa = vtkDoubleArray()
    kappa.SetName("kappa")
    kappa.SetNumberOfTuples(grid.GetNumberOfCells())
    kappa.Fill(0.5)
    grid.GetCellData().AddArray(kappa)
    return grid


def frame():
    grid = box(2, 3, 4)
    mapper = vtkProjectedHexahedraMapper()
    mapper.SetInputData(grid)
    mapper.SetOpticalModelToAbsorptionOnly()
    mapper.SetExtinctionArrayName("kappa")
    check("before the first frame", render_statistics(mapper), {})
    volume = vtkVolume()
    volume.SetMapper(mapper)
    ren = vtkRenderer()
    ren.AddVolume(volume)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(64, 48)
    win.AddRenderer(ren)
    ren.GetActiveCamera().SetPosition(5, -4, 9)
    ren.ResetCamera()
    if not mapper.IsRenderSupported(win):
        print("skip (125): %s" % mapper.GetUnsupportedReason())
        return SKIP
    win.Render()

    fd = mapper.GetLastRenderStatistics()
    stats = render_statistics(mapper)
    # The field data read directly: every array holds one value (vtkProjectedHexahedraMapper.h).
    want = {}
    for i in range(fd.GetNumberOfArrays()):
        a = fd.GetAbstractArray(i)
        want[a.GetName()] = (a.GetValue(0) if a.IsA("vtkStringArray")
                             else float(a.GetTuple1(0)))
    check("the frame's statistics against its field data", stats, want)
    check("cells", stats.get("cells"), float(grid.GetNumberOfCells()))
    check("sort_mode (absorption only needs no order)", stats.get("sort_mode"), "none")
    return 0


def main():
    shapes()
    rc = frame()
    if rc == SKIP:
        return SKIP
    if failures:
        print("FAIL: %d checks: %s" % (len(failures), ", ".join(failures)))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
