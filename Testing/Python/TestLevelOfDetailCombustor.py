"""The levels of detail on a real grid: the combustor's density through its preset
(Testing/Data/combustor_density.tf.json), 512x512, bench_reuse.py's camera and 4 views 30
degrees apart.

1. Levels 2 and 4 (SetLevelOfDetail, AutoAdjustLevelOfDetailOff) against the full frame
   of the same view: radiance RMSE over all pixels and channels at most 0.05, the
   interactive target (level 4 with its point data sampled at the kept points missed it:
   0.056 over these views).
2. The lattices of levels 2 and 4 built with numpy, apart from the mapper
   (Testing/Benchmarks/lod_fits.py's coarse_lattice and fitted): every 2nd or 4th grid
   line and the last, the density the least-squares fit of the fine points by the coarse
   lattice's trilinear field (numpy's lstsq along each grid line, one axis after the
   other, with the hat functions of the kept lines as the basis), clamped to the fine
   density's range. Drawn at level 1 by a second mapper, each gives its level's image
   (RMSE at most 1e-4: float rounding of the fitted density).

/usr/bin/python3 TestLevelOfDetailCombustor.py DATA_DIR, with the build's
lib/python3/dist-packages on PYTHONPATH, under an X server. Exit 0 pass, 1 fail, 125 skip.
"""
import os
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkVolume, vtkVolumeProperty
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 (the OpenGL render window)

from projected_hexahedra import vtkProjectedHexahedraMapper

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(REPO, "Testing", "Benchmarks"))
from bench_vtk_mappers import frame0_camera, load_grid, tf_from_preset  # noqa: E402
from lod_fits import coarse_lattice, fitted  # noqa: E402
from phxtest import SKIP, check, exit_code  # noqa: E402


def fitted_lattice(grid, level):
    """The coarse lattice of `level` as described in the module's doc."""
    return coarse_lattice(grid, level, fitted, clamp=True)


def main(data):
    grid = load_grid({"format": "plot3d", "xyz": os.path.join(data, "combustor", "combxyz.bin"),
                      "q": os.path.join(data, "combustor", "combq.bin"), "scalars": "Density"})
    ctf, otf, unit = tf_from_preset(os.path.join(REPO, "Testing", "Data", "combustor_density.tf.json"))

    def mapper_of(g):
        m = vtkProjectedHexahedraMapper()
        m.SetInputData(g)
        m.SetScalarModeToUsePointFieldData()
        m.SelectScalarArray("Density")
        m.AutoAdjustLevelOfDetailOff()
        return m

    mapper = mapper_of(grid)
    mine = {level: mapper_of(fitted_lattice(grid, level)) for level in (2, 4)}
    prop = vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(unit)
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren = vtkRenderer()
    ren.AddVolume(vol)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    win.SetSize(512, 512)
    win.AddRenderer(ren)
    if not mapper.IsRenderSupported(win):
        print("skip: %s" % mapper.GetUnsupportedReason())
        return SKIP
    bounds = grid.GetBounds()
    cam = frame0_camera(ren, bounds)

    def radiance(m, level=1):
        vol.SetMapper(m)
        m.SetLevelOfDetail(level)
        win.Render()
        drawn = m.GetLastRenderStatistics().GetAbstractArray("level_of_detail").GetTuple1(0)
        check(drawn == level, "level %d drawn (%g)" % (level, drawn))
        return vtk_to_numpy(m.GetFloatImage().GetPointData().GetArray("Radiance")).astype(np.float64).copy()

    rmse = {2: [], 4: []}
    for view in range(4):
        cam.Azimuth(30.0)
        ren.ResetCameraClippingRange(bounds)
        full = radiance(mapper, 1)
        for level in (2, 4):
            drawn = radiance(mapper, level)
            rmse[level].append(float(np.sqrt(np.mean((drawn - full) ** 2))))
            d = float(np.sqrt(np.mean((radiance(mine[level], 1) - drawn) ** 2)))
            check(d <= 1e-4, "view %d: level %d against the lattice built here: RMSE %.2e (limit 1e-4)"
                  % (view, level, d))
    for level, v in rmse.items():
        check(max(v) <= 0.05, "level %d against the full frame: RMSE max %.4f, mean %.4f (limit 0.05)"
              % (level, max(v), sum(v) / len(v)))
    return exit_code()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
