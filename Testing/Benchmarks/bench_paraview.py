#!/usr/bin/python3
"""bench_paraview.py [--build B] [--size N] [--frames F] [--markdown OUT.md] - the plugin's
"Projected Hexahedra" against ParaView's own "Volume" representation of structured grids
(which tetrahedralizes them and draws the tetrahedra with vtkProjectedTetrahedraMapper),
in pvbatch, same grid, camera and transfer function, in one run.

Grids: the combustor (Density, Testing/Data/combustor_density.tf.json) and the LOX post
(StagnationEnergy, Testing/Data/lox_energy.tf.json), read by ParaView's PLOT3D reader
(for Volume, through MergeBlocks: ParaView 5.11's Volume fails on the reader's multiblock).
Each (grid, representation) runs in its own pvbatch (this file with --worker): an NxN
view, black background; the camera reset on the grid, turned to azimuth -60, elevation
25; F frames, the camera turning by 360/F degrees between them. Frame time = wall clock
around Render(view) (ParaView finishes the frame before returning). "first" includes the
one-off work (ParaView's tetrahedralization for Volume; the upload and shader compiles for
ours); "median" is over the warm frames. Accuracy: the frame-0 screenshot (8-bit, /255)
against `phx render --method reference` (the CPU ray caster) with that camera and
transfer function, clamped to [0, 1]: RMSE over all pixels and channels.
Run under an X server:
    xvfb-run -a /usr/bin/python3 Testing/Benchmarks/bench_paraview.py --build build
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
GRIDS = {
    "combustor": ("combustor", "combxyz.bin", "combq.bin", "Density", "combustor_density.tf.json"),
    "lox-post": ("lox-post", "postxyz.bin", "postq.bin", "StagnationEnergy", "lox_energy.tf.json"),
}
REPRESENTATIONS = ["Projected Hexahedra", "Volume"]


def worker(spec_path):
    """In pvbatch: render the frames, write the timings, the camera and frame 0."""
    from paraview import simple as pv
    import phxparaview
    with open(spec_path) as f:
        spec = json.load(f)
    with open(spec["tf"]) as f:
        preset = json.load(f)
    preset = preset[0] if isinstance(preset, list) else preset
    pv.LoadPlugin(spec["plugin"], remote=False, ns=globals())
    source = pv.PLOT3DReader(FileName=spec["xyz"], QFileName=[spec["q"]])
    if spec["representation"] == "Volume":
        # ParaView 5.11's Volume fails on the reader's multiblock of structured grids
        # ("Can not execute simple algorithm vtkStructuredGridVolumeRepresentation without
        # output ports"): merged into one unstructured grid first, as users must.
        source = pv.MergeBlocks(Input=source)
    view = phxparaview.new_view(spec["size"], spec["size"])
    display = pv.Show(source, view)
    display.SetRepresentationType(spec["representation"])
    pv.ColorBy(display, ("POINTS", spec["scalars"]))
    lut = pv.GetColorTransferFunction(spec["scalars"])
    lut.AutomaticRescaleRangeMode = "Never"
    lut.ColorSpace = "RGB"
    lut.RGBPoints = preset["RGBPoints"]
    pv.GetOpacityTransferFunction(spec["scalars"]).Points = preset["Points"]
    display.ScalarOpacityUnitDistance = preset.get("ScalarOpacityUnitDistance", 1.0)
    view.ResetCamera()
    cam = pv.GetActiveCamera()
    cam.Azimuth(-60)
    cam.Elevation(25)
    cam.OrthogonalizeViewUp()
    view.ResetCamera()
    camera = {"position": list(view.CameraPosition), "focal_point": list(view.CameraFocalPoint),
              "view_up": list(view.CameraViewUp), "view_angle": view.CameraViewAngle}
    times = []
    for frame in range(spec["frames"]):
        t0 = time.perf_counter()
        pv.Render(view)
        times.append(time.perf_counter() - t0)
        if frame == 0:
            pv.SaveScreenshot(spec["screenshot"], view, ImageResolution=[spec["size"]] * 2)
        cam.Azimuth(360.0 / spec["frames"])
    with open(spec["result"], "w") as f:
        json.dump({"times": times, "camera": camera}, f)
    pv.Disconnect()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--data", default=os.path.join(REPO, "..", "shared", "data"))
    ap.add_argument("--size", type=int, default=400)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--markdown")
    ap.add_argument("--json")
    ap.add_argument("--worker")
    args = ap.parse_args()
    if args.worker:
        worker(args.worker)
        return None  # pvbatch: no sys.exit (see Testing/ParaView/TestRepresentation.py)
    sys.path.insert(0, os.path.join(HERE, "..", "Python"))
    import numpy as np
    import phxtest
    build = os.path.abspath(args.build)
    plugin = os.path.join(build, "lib/paraview-5.11/plugins/ProjectedHexahedra/ProjectedHexahedra.so")
    phx = os.path.join(build, "bin", "phx")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.join(HERE, "..", "ParaView"), os.path.join(HERE, "..", "Python")]))
    report = []
    with tempfile.TemporaryDirectory(prefix="bench_paraview-") as tmp:
        for gname, (folder, xyz, q, scalars, tf) in GRIDS.items():
            xyz, q = (os.path.join(args.data, folder, n) for n in (xyz, q))
            tf = os.path.join(REPO, "Testing", "Data", tf)
            ref = None
            for rep in REPRESENTATIONS:
                base = os.path.join(tmp, "%s-%s" % (gname, rep.replace(" ", "")))
                spec = {"plugin": plugin, "xyz": xyz, "q": q, "scalars": scalars, "tf": tf,
                        "representation": rep, "size": args.size, "frames": args.frames,
                        "screenshot": base + ".png", "result": base + ".json"}
                with open(base + ".spec.json", "w") as f:
                    json.dump(spec, f)
                r = subprocess.run(["pvbatch", os.path.abspath(__file__), "--worker",
                                    base + ".spec.json"], env=env, capture_output=True,
                                   text=True, timeout=1200)
                if not os.path.exists(spec["result"]):
                    print("%s / %s failed: %s" % (gname, rep, r.stderr[-1500:]), file=sys.stderr)
                    continue
                with open(spec["result"]) as f:
                    res = json.load(f)
                if ref is None:  # the same camera for both representations
                    cam = res["camera"]
                    ref = phxtest.reference(phx, xyz, [
                        "--q", q, "--model", "tf", "--scalars", scalars, "--tf", tf,
                        "--tf-tolerance", "1e-4"] + phxtest.camera_args(
                            cam["position"], cam["focal_point"], cam["view_up"],
                            cam["view_angle"], None, (args.size, args.size)))
                shot = phxtest.read_png(spec["screenshot"])[..., :3] / 255.0
                m = phxtest.compare(shot, np.clip(ref, 0.0, 1.0))
                row = {"grid": gname, "representation": rep, "first": res["times"][0],
                       "median": statistics.median(res["times"][1:]),
                       "rmse": m[0] if m else None, "camera": res["camera"]}
                report.append(row)
                print("%s, %s: first %.3f s, median %.3f s, RMSE %s" % (
                    gname, rep, row["first"], row["median"],
                    "%.4f" % row["rmse"] if m else "n/a"), flush=True)
    lines = ["| grid | representation | first frame (s) | median frame (s) | speed vs Volume | RMSE vs reference |",
             "|---|---|---|---|---|---|"]
    for row in report:
        base = [r for r in report if r["grid"] == row["grid"] and r["representation"] == "Volume"]
        ratio = base[0]["median"] / row["median"] if base else float("nan")
        lines.append("| %s | %s | %.3f | %.3f | %.2fx | %s |" % (
            row["grid"], row["representation"], row["first"], row["median"], ratio,
            "%.4f" % row["rmse"] if row["rmse"] is not None else "n/a"))
    text = "%dx%d, %d frames, pvbatch (ParaView 5.11) on Mesa llvmpipe\n\n%s\n" % (
        args.size, args.size, args.frames, "\n".join(lines))
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    return 0


if __name__ == "__main__":
    code = main()
    if code is not None:
        sys.exit(code)
