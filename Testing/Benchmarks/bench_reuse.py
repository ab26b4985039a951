#!/usr/bin/python3
"""bench_reuse.py [options] - what a frame of vtkProjectedHexahedraMapper costs when less
changes: a transfer-function edit against a camera move, and an interactive (level of
detail) frame against a still one, with the interactive frame's error.

Run it under an X server (VTK's offscreen windows still need one here):

    xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" /usr/bin/python3 \\
        Testing/Benchmarks/bench_reuse.py [--json out.json]

The grid is the combustor (PLOT3D, Density, Testing/Data/combustor_density.tf.json), in a
SIZE x SIZE offscreen window (black, no multisampling), the camera as bench_vtk_mappers.py
sets it (view angle 30, azimuth -60, elevation 25, ResetCamera). Frame time = wall clock
around renderWindow.Render() + WaitForCompletion(), median over FRAMES frames after two
warm-up frames.

  camera move   Azimuth(1 degree) before each frame;
  TF edit       the camera still; before each frame the opacity function's nodes are
                scaled by 0.9 or 1/0.9 in turn (their scalars kept, so no cell the last
                frame culled becomes visible) and the colour of its first node changed;
                such edits in a row composite the segments the first of them kept;
  first edit    the first TF edit after a camera move (the move's frame untimed): it
                redraws the kept fans and keeps their segments;
  camera move keeping, first edit keeping
                the same two with SetKeepSegmentsToOnMove: each move's frame keeps its
                segments, and the first edit after it composites them;
  still         DesiredUpdateRate 0.0001 (vtkRenderWindowInteractor's StillUpdateRate),
                the camera moving as in "camera move";
  interactive   DesiredUpdateRate RATE (default 20, VTK's interactive rate is 15), the
                same camera path.

Each level of detail (SetLevelOfDetail, AutoAdjustLevelOfDetailOff): its frame time as
"camera move", and its error: the GetFloatImage() radiance of a frame drawn at that level
against the full frame of the same camera, RMSE over all pixels and the 3 channels (the
radiance is in [0, 1] for this preset), the quantity cxx.TestLevelOfDetail bounds; over 4
views 30 degrees apart.
"""
import argparse
import json
import os
import statistics
import sys
import time

PHASES = ("gather", "upload", "sort", "classify", "draw", "read", "composite", "total")
REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.dirname(__file__))


def combustor_scene(data, size):
    """The combustor's density through its preset (Testing/Data/combustor_density.tf.json)
    with vtkProjectedHexahedraMapper, in a SIZE x SIZE offscreen window (no multisampling),
    the camera at bench_vtk_mappers.frame0_camera: a namespace of grid, ctf, otf, mapper,
    volume, renderer, window, camera, bounds. The build's Python package must be on
    sys.path."""
    import types
    from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkVolume, vtkVolumeProperty
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
    from projected_hexahedra import vtkProjectedHexahedraMapper
    from bench_vtk_mappers import frame0_camera, load_grid, tf_from_preset

    grid = load_grid({"format": "plot3d", "xyz": os.path.join(data, "combustor", "combxyz.bin"),
                      "q": os.path.join(data, "combustor", "combq.bin"), "scalars": "Density"})
    ctf, otf, unit = tf_from_preset(os.path.join(REPO, "Testing", "Data", "combustor_density.tf.json"))
    mapper = vtkProjectedHexahedraMapper()
    mapper.SetInputData(grid)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("Density")
    prop = vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(unit)
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren = vtkRenderer()
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    win.SetSize(size, size)
    win.AddRenderer(ren)
    win.Render()
    ren.AddVolume(vol)
    bounds = grid.GetBounds()
    return types.SimpleNamespace(grid=grid, ctf=ctf, otf=otf, mapper=mapper, volume=vol, renderer=ren,
                                 window=win, camera=frame0_camera(ren, bounds), bounds=bounds)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=512, help="window width and height (512)")
    ap.add_argument("--frames", type=int, default=10, help="frames per measurement (10)")
    ap.add_argument("--rate", type=float, default=20.0, help="interactive DesiredUpdateRate (20)")
    ap.add_argument("--build", default=os.path.join(REPO, "build"), help="the build tree")
    ap.add_argument("--data", default=os.environ.get("PHX_DATA_DIR", os.path.join(REPO, "..", "shared", "data")))
    ap.add_argument("--json", help="write the numbers here")
    args = ap.parse_args(argv)
    sys.path.insert(0, os.path.join(args.build, "lib", "python3", "dist-packages"))
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy

    scene = combustor_scene(args.data, args.size)
    grid, ctf, otf, mapper, ren, win, cam, bounds = (
        scene.grid, scene.ctf, scene.otf, scene.mapper, scene.renderer, scene.window, scene.camera,
        scene.bounds)

    def stat(name):
        a = mapper.GetLastRenderStatistics().GetAbstractArray(name)
        return a.GetTuple1(0) if a is not None else None

    def frame(before):
        before()
        ren.ResetCameraClippingRange(bounds)
        t0 = time.perf_counter()
        win.Render()
        win.WaitForCompletion()
        return time.perf_counter() - t0

    def measure(before):
        warm = [frame(before) for _ in range(2)]
        ts, reused, resolved, lod, phases = [], [], [], [], {}
        for _ in range(args.frames):
            ts.append(frame(before))
            reused.append(stat("reused_geometry"))
            resolved.append(stat("resolved_segments"))
            lod.append(stat("level_of_detail"))
            for p in PHASES:
                phases.setdefault(p, []).append(stat(p + "_seconds"))
        return {"median_seconds": statistics.median(ts), "seconds": ts, "reused_geometry": reused,
                "resolved_segments": resolved, "warm_up_seconds": warm, "level_of_detail": lod,
                "phase_median_seconds": {p: statistics.median(v) for p, v in phases.items()}}

    nodes = [[0.0] * 4 for _ in range(otf.GetSize())]
    for i, n in enumerate(nodes):
        otf.GetNodeValue(i, n)
    state = {"k": 0}

    def edit_tf():
        state["k"] += 1
        f = 0.9 if state["k"] % 2 else 1.0
        for i, n in enumerate(nodes):
            otf.SetNodeValue(i, [n[0], n[1] * f, n[2], n[3]])
        v = [0.0] * 6
        ctf.GetNodeValue(0, v)
        v[1] = 0.5 + 0.25 * (state["k"] % 2)
        ctf.SetNodeValue(0, v)

    out = {"size": args.size, "frames": args.frames, "grid": "combustor", "cells": grid.GetNumberOfCells()}
    win.SetDesiredUpdateRate(0.0001)
    out["camera_move"] = measure(lambda: cam.Azimuth(1.0))
    out["tf_edit"] = measure(edit_tf)
    out["tf_edit_over_camera_move"] = out["tf_edit"]["median_seconds"] / out["camera_move"]["median_seconds"]

    # The first edit after a camera move: it redraws the kept fans and keeps their
    # segments, which the edits after it composite without drawing.
    def move_then_edit():
        cam.Azimuth(1.0)
        ren.ResetCameraClippingRange(bounds)
        win.Render()
        win.WaitForCompletion()
        edit_tf()

    out["first_edit"] = measure(move_then_edit)
    cam.Azimuth(-(2.0 + args.frames))  # back to where it was: the runs after keep their views
    out["first_edit_over_camera_move"] = out["first_edit"]["median_seconds"] / out["camera_move"]["median_seconds"]

    # KeepSegments on camera moves: each move's frame keeps its segments, so the first edit
    # after it composites them; the move pays for the keeping.
    if hasattr(mapper, "SetKeepSegmentsToOnMove"):
        mapper.SetKeepSegmentsToOnMove()
        out["camera_move_keeping"] = measure(lambda: cam.Azimuth(1.0))
        out["first_edit_keeping"] = measure(move_then_edit)
        cam.Azimuth(-(4.0 + 2 * args.frames))
        mapper.SetKeepSegmentsToOnEdit()
        cm = out["camera_move"]["median_seconds"]
        out["camera_move_keeping_over_camera_move"] = out["camera_move_keeping"]["median_seconds"] / cm
        out["first_edit_keeping_over_camera_move"] = out["first_edit_keeping"]["median_seconds"] / cm
        out["first_edit_keeping_over_camera_move_keeping"] = (
            out["first_edit_keeping"]["median_seconds"] / out["camera_move_keeping"]["median_seconds"])

    if hasattr(mapper, "SetLevelOfDetail"):
        out["still"] = measure(lambda: cam.Azimuth(1.0))
        win.SetDesiredUpdateRate(args.rate)
        out["interactive"] = measure(lambda: cam.Azimuth(1.0))
        win.SetDesiredUpdateRate(0.0001)
        out["interactive_rate"] = args.rate
        out["interactive_over_still"] = out["interactive"]["median_seconds"] / out["still"]["median_seconds"]
        # Each level's frame time (forced), the camera moving.
        mapper.AutoAdjustLevelOfDetailOff()
        out["level_seconds"] = {}
        for lev in (1, 2, 4):
            mapper.SetLevelOfDetail(lev)
            out["level_seconds"][str(lev)] = measure(lambda: cam.Azimuth(1.0))["median_seconds"]
        # The error of each level against the full frame of the same camera.

        def radiance():
            a = mapper.GetFloatImage().GetPointData().GetArray("Radiance")
            return vtk_to_numpy(a).astype(np.float64).copy()

        levels = {}
        for view in range(4):
            cam.Azimuth(30.0)
            ren.ResetCameraClippingRange(bounds)
            mapper.SetLevelOfDetail(1)
            win.Render()
            full = radiance()
            for lev in (2, 4):
                mapper.SetLevelOfDetail(lev)
                win.Render()
                assert stat("level_of_detail") == lev
                levels.setdefault(str(lev), []).append(float(np.sqrt(np.mean((radiance() - full) ** 2))))
        out["rmse_per_level"] = {k: {"max": max(v), "mean": sum(v) / len(v), "views": v} for k, v in levels.items()}
        mapper.SetLevelOfDetail(1)
        mapper.AutoAdjustLevelOfDetailOn()

    print(json.dumps({k: v for k, v in out.items() if not isinstance(v, dict)}, indent=1))
    for k in ("camera_move", "tf_edit", "first_edit", "camera_move_keeping", "first_edit_keeping",
              "still", "interactive"):
        if k in out:
            print("%-19s median %.4f s  reused %s  resolved %s  level %s  warm-up %s  (%s)" % (
                  k, out[k]["median_seconds"], out[k]["reused_geometry"][-1],
                  out[k]["resolved_segments"][-1], out[k]["level_of_detail"][-1],
                  " ".join("%.4f" % t for t in out[k]["warm_up_seconds"]),
                  " ".join("%s %.4f" % kv for kv in out[k]["phase_median_seconds"].items())))
    if "rmse_per_level" in out:
        for k, v in out["level_seconds"].items():
            print("level %s: median %.4f s (%.2fx level 1)" % (k, v, v / out["level_seconds"]["1"]))
        for k, v in out["rmse_per_level"].items():
            print("level %s: RMSE max %.4f mean %.4f" % (k, v["max"], v["mean"]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
