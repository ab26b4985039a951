#!/usr/bin/python3
"""lod_fits.py [--size N] [--views N] - the point-data filters a level of detail could use,
compared on the combustor: each coarse lattice (every 2nd or 4th grid line and the last)
is built here with numpy and drawn at level 1 by vtkProjectedHexahedraMapper, next to the
mapper's own levels 2 and 4, against the full frame of the same view.

    xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" /usr/bin/python3 \\
        Testing/Benchmarks/lod_fits.py

Filters of the density at the kept points:
  sampled    the fine value there;
  averaged   the average of the fine points within a quarter of a coarse cell along each
             grid line (weights 1/4, 1/2, 1/4 at level 4; level 2 sampled), the window cut
             at the boundary, one axis after the other (the mapper before FitPointData);
  fitted     the least-squares fit of every fine point by the coarse lattice's trilinear
             field (numpy's lstsq along each grid line with the kept lines' hat functions,
             one axis after the other);
  clamped    fitted, clamped to the fine density's range (the mapper's FitPointData).
The error: radiance RMSE over all pixels and channels (bench_reuse.py's quantity and
preset), over VIEWS views 30 degrees apart from bench_reuse.py's camera; printed per filter
and level as the worst and the mean, then per view.
"""
import argparse
import os
import sys

import numpy as np

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def keep_lines(n, level):
    return np.array(list(range(0, n - 1, level)) + [n - 1])


def sampled(f, axis, keep, level):
    return np.take(f, keep, axis=axis)


def averaged(f, axis, keep, level):
    h, n = level // 4, f.shape[axis]
    out = []
    for i in keep:
        taps = [(i + s, 0.5 if h and abs(s) == h else 1.0) for s in range(-h, h + 1) if 0 <= i + s < n]
        total = sum(w for _, w in taps)
        out.append(sum(w / total * np.take(f, j, axis=axis) for j, w in taps))
    return np.stack(out, axis=axis)


def hats(n, keep):
    phi = np.zeros((n, len(keep)))
    for c in range(len(keep) - 1):
        i = np.arange(keep[c], keep[c + 1] + 1)
        t = (i - keep[c]) / float(keep[c + 1] - keep[c])
        phi[i, c] = 1 - t
        phi[i, c + 1] = t
    return phi


def fitted(f, axis, keep, level):
    lines = np.moveaxis(f, axis, 0)
    coef = np.linalg.lstsq(hats(f.shape[axis], keep), lines.reshape(lines.shape[0], -1), rcond=None)[0]
    return np.moveaxis(coef.reshape((len(keep),) + lines.shape[1:]), 0, axis)


def coarse_lattice(grid, level, filt, clamp=False):
    """The coarse lattice of `level` of a structured grid with point array Density: every
    level-th grid line and the last, the density filtered by filt (sampled, averaged or
    fitted) one axis after the other, clamped to the fine density's range if asked."""
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkStructuredGrid

    nx, ny, nz = grid.GetDimensions()
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64).reshape(nz, ny, nx, 3)
    rho = vtk_to_numpy(grid.GetPointData().GetArray("Density")).astype(np.float64).reshape(nz, ny, nx)
    keep = [keep_lines(n, level) for n in (nx, ny, nz)]
    f = rho
    for axis, kept in ((2, keep[0]), (1, keep[1]), (0, keep[2])):  # numpy axes of i, j, k
        f = filt(f, axis, kept, level)
    if clamp:
        f = np.clip(f, rho.min(), rho.max())
    g = vtkStructuredGrid()
    g.SetDimensions(len(keep[0]), len(keep[1]), len(keep[2]))
    p = vtkPoints()
    p.SetData(numpy_to_vtk(np.ascontiguousarray(pts[np.ix_(keep[2], keep[1], keep[0])].reshape(-1, 3)), deep=1))
    g.SetPoints(p)
    a = numpy_to_vtk(np.ascontiguousarray(f.ravel()), deep=1)
    a.SetName("Density")
    g.GetPointData().AddArray(a)
    return g


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=512, help="window width and height (512)")
    ap.add_argument("--views", type=int, default=8, help="views 30 degrees apart (8)")
    ap.add_argument("--build", default=os.path.join(REPO, "build"), help="the build tree")
    ap.add_argument("--data", default=os.environ.get("PHX_DATA_DIR", os.path.join(REPO, "..", "shared", "data")))
    args = ap.parse_args(argv)
    sys.path.insert(0, os.path.join(args.build, "lib", "python3", "dist-packages"))
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from bench_reuse import combustor_scene

    scene = combustor_scene(args.data, args.size)
    grid, mapper, ren, win, cam, bounds = (scene.grid, scene.mapper, scene.renderer, scene.window,
                                           scene.camera, scene.bounds)
    mapper.AutoAdjustLevelOfDetailOff()
    lattices = {}
    for level in (2, 4):
        lattices[("sampled", level)] = coarse_lattice(grid, level, sampled)
        lattices[("averaged", level)] = coarse_lattice(grid, level, averaged)
        lattices[("fitted", level)] = coarse_lattice(grid, level, fitted)
        lattices[("clamped", level)] = coarse_lattice(grid, level, fitted, clamp=True)

    def radiance(level=1):
        mapper.SetLevelOfDetail(level)
        win.Render()
        return vtk_to_numpy(mapper.GetFloatImage().GetPointData().GetArray("Radiance")).astype(np.float64).copy()

    errors = {}
    for view in range(args.views):
        if view:
            cam.Azimuth(30.0)
        ren.ResetCameraClippingRange(bounds)
        mapper.SetInputData(grid)
        full = radiance()
        for level in (2, 4):
            errors.setdefault(("mapper", level), []).append(float(np.sqrt(np.mean((radiance(level) - full) ** 2))))
        for key, g in lattices.items():
            mapper.SetInputData(g)
            errors.setdefault(key, []).append(float(np.sqrt(np.mean((radiance() - full) ** 2))))
    for (name, level), v in sorted(errors.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        print("level %d %-8s RMSE max %.4f mean %.4f   views %s" % (
            level, name, max(v), sum(v) / len(v), " ".join("%.4f" % x for x in v)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
