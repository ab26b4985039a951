"""Projected Hexahedra: volume rendering of curvilinear grids for VTK.

    from projected_hexahedra import vtkProjectedHexahedraMapper, vtkEXRImageWriter

The classes come from the wrapped module vtkRenderingProjectedHexahedra, next to this
file; import vtkmodules (the VTK that this package was built against) alongside.
"""
from vtkmodules.vtkCommonCore import VTK_DOUBLE, VTK_FLOAT

from .vtkRenderingProjectedHexahedra import *  # noqa: F401,F403


def render_statistics(mapper):
    """What the mapper's last frame did, as a plain dict.

    Reads mapper.GetLastRenderStatistics(), a vtkFieldData with one array per
    statistic (the case counts of the paper's results table, "cells", "triangles",
    "fragments", "sort_mode", the "*_seconds" of each phase; see
    vtkProjectedHexahedraMapper.h), and returns {array name: value} where a value is:

    - for an array of one tuple, that tuple: a scalar for one component, a tuple of
      scalars for several;
    - for any other number of tuples, a list of them, each a scalar or a tuple;
    - each scalar a str for a string array, an int for an integer array and a float
      for a floating-point one (the mapper stores its counts in double arrays, so
      counts come as floats holding whole numbers).

    The dict is empty before the first frame and after a frame that failed.
    """
    return _field_data_dict(mapper.GetLastRenderStatistics())


def _field_data_dict(fd):
    out = {}
    for i in range(fd.GetNumberOfArrays()):
        a = fd.GetAbstractArray(i)
        out[a.GetName()] = _array_value(a)
    return out


def _array_value(a):
    comps = max(a.GetNumberOfComponents(), 1)
    n = a.GetNumberOfTuples()
    if a.IsA("vtkStringArray"):
        get = a.GetValue
    elif a.IsA("vtkDataArray"):
        # GetComponent returns a double whatever the array's type; give integers back
        # as int so that an id or a count array reads as it was stored.
        cast = float if a.GetDataType() in (VTK_FLOAT, VTK_DOUBLE) else int

        def get(k):
            return cast(a.GetComponent(k // comps, k % comps))
    else:
        # Any other array (a vtkVariantArray): each value as its string.
        def get(k):
            return a.GetVariantValue(k).ToString()

    tuples = [tuple(get(t * comps + c) for c in range(comps)) for t in range(n)]
    if comps == 1:
        tuples = [t[0] for t in tuples]
    return tuples[0] if n == 1 else tuples
