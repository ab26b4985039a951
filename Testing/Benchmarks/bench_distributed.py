#!/usr/bin/python3
"""bench_distributed.py - "Projected Hexahedra" on MPI ranks: frame time and peak memory per
rank against the rank count, for the distributed exact order (regions and halos), the
gather onto one rank, and ParaView's own Volume representation, in one run.

Scene: gen:shell?twist=30 of --cells cells (`phx export`, read by ParaView's XML reader,
which splits it across the ranks), a transfer function over its density (points), 256x256,
the camera turning by 360/F degrees between F frames. Each rank times its pv.Render calls
(the median of all but the first is the frame time; the slowest rank's is reported) and
reads its own peak RSS at the end. The redistribution, once per data change, is reported
on its own (redistribute_seconds). The screenshot of each run is compared with the
1-rank screenshot of the same representation: ParaView's 8-bit compositing residual per
rank count (max levels, share of the pixels off by more than 2 levels).
    xvfb-run -a /usr/bin/python3 Testing/Benchmarks/bench_distributed.py --build build \\
        --markdown out.md --json out.json --plot docs/images/distributed.png
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

MODES = {"distributed": "Distributed (exact order)", "one-rank": "On one rank (exact order)",
         "pv-volume": None}
SIZE = 256


def worker(spec_path):
    """Under pvbatch --symmetric, on every rank: render, time, write this rank's result."""
    from paraview import simple as pv
    from vtkmodules.vtkParallelCore import vtkMultiProcessController
    with open(spec_path) as f:
        spec = json.load(f)
    rank = vtkMultiProcessController.GetGlobalController().GetLocalProcessId()
    source = pv.XMLStructuredGridReader(FileName=[spec["vts"]])
    view = pv.CreateView("RenderView")
    view.ViewSize = [SIZE, SIZE]
    view.OrientationAxesVisibility = 0
    view.Background = [0, 0, 0]
    if "UseColorPaletteForBackground" in view.ListProperties():
        view.UseColorPaletteForBackground = 0
    if spec["mode"] != "pv-volume":
        pv.LoadPlugin(spec["plugin"], remote=False, ns=globals())
    display = pv.Show(source, view)
    display.SetRepresentationType("Volume" if spec["mode"] == "pv-volume" else "Projected Hexahedra")
    if spec["mode"] != "pv-volume":
        display.ParallelRendering = MODES[spec["mode"]]
    pv.ColorBy(display, ("POINTS", "density"))
    lut = pv.GetColorTransferFunction("density")
    lut.ApplyPreset("Cool to Warm", True)
    # The whole grid's range on every rank: under --symmetric, RescaleTransferFunctionTo-
    # DataRange would take each rank's own piece's, and the ranks would draw different
    # transfer functions.
    lut.AutomaticRescaleRangeMode = "Never"
    lut.RescaleTransferFunction(*spec["range"])
    pv.GetOpacityTransferFunction("density").Points = [spec["range"][0], 0.0, 0.5, 0.0,
                                                       spec["range"][1], 0.6, 0.5, 0.0]
    display.ScalarOpacityUnitDistance = 0.3
    pv.ResetCamera(view)
    cam = view.GetActiveCamera()
    cam.Elevation(25)
    cam.OrthogonalizeViewUp()
    times = []
    for frame in range(spec["frames"]):
        t0 = time.perf_counter()
        pv.Render(view)
        times.append(time.perf_counter() - t0)
        cam.Azimuth(360.0 / spec["frames"])
    pv.SaveScreenshot(spec["png"], view, ImageResolution=[SIZE, SIZE])
    stats = {}
    if spec["mode"] != "pv-volume":
        import projected_hexahedra_paraview
        stats = projected_hexahedra_paraview.statistics(display)
    result = {"times": times, "peak_rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
              "held_cells": float(stats.get("held_cells", stats.get("cells", 0))),
              "redistribute_seconds": float(stats.get("seconds", {}).get("redistribute", 0))}
    with open("%s.rank%d" % (spec["result"], rank), "w") as f:
        json.dump(result, f)
    pv.Disconnect()


def density_range(vts):
    from vtkmodules.vtkIOXML import vtkXMLStructuredGridReader
    reader = vtkXMLStructuredGridReader()
    reader.SetFileName(vts)
    reader.Update()
    return list(reader.GetOutput().GetPointData().GetArray("density").GetRange())


def run(args, tmp, vts, plugin, mode, ranks):
    spec = {"vts": vts, "plugin": plugin, "mode": mode, "frames": args.frames,
            "range": density_range(vts),
            "png": os.path.join(tmp, "%s-%d.png" % (mode, ranks)),
            "result": os.path.join(tmp, "%s-%d.json" % (mode, ranks))}
    path = spec["result"] + ".spec"
    with open(path, "w") as f:
        json.dump(spec, f)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cmd = [args.pvbatch, os.path.abspath(__file__), "--worker", path]
    if ranks > 1:
        cmd = [args.mpiexec, "--oversubscribe", "-n", str(ranks)] + cmd[:1] + ["--symmetric"] + cmd[1:]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       env=env, timeout=1800)
    rows = []
    for r in range(ranks):
        try:
            with open("%s.rank%d" % (spec["result"], r)) as f:
                rows.append(json.load(f))
        except OSError:
            sys.stderr.write(p.stdout[-3000:])
            raise RuntimeError("%s on %d ranks: rank %d wrote no result (exit %d)" % (
                mode, ranks, r, p.returncode))
    frame = max(statistics.median(row["times"][1:]) for row in rows)
    return {"mode": mode, "ranks": ranks, "frame_seconds": frame,
            "first_seconds": max(row["times"][0] for row in rows),
            "peak_rss_max": max(row["peak_rss"] for row in rows),
            "held_cells_max": max(row["held_cells"] for row in rows),
            "redistribute_seconds": max(row["redistribute_seconds"] for row in rows),
            "png": spec["png"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--cells", type=int, default=110592, help="cells of the grid (96x48x24)")
    ap.add_argument("--ranks", default="1,2,3,4")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--pvbatch", default="/usr/bin/pvbatch")
    ap.add_argument("--mpiexec", default="/usr/bin/mpiexec")
    ap.add_argument("--markdown")
    ap.add_argument("--json")
    ap.add_argument("--plot")
    ap.add_argument("--worker")
    args = ap.parse_args()
    if args.worker:
        worker(args.worker)
        return None  # no sys.exit under pvbatch --symmetric (see TestParallel.py)
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "Python"))
    import numpy as np
    import phxtest
    plugin = os.path.abspath(os.path.join(
        args.build, "lib/paraview-5.11/plugins/ProjectedHexahedra/ProjectedHexahedra.so"))
    phx = os.path.abspath(os.path.join(args.build, "bin/phx"))
    # ni:nj:nk = 4:2:1, as close to the cells asked as whole cells allow.
    nk = max(1, round((args.cells / 8.0) ** (1.0 / 3.0)))
    dims = (4 * nk, 2 * nk, nk)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        vts = os.path.join(tmp, "shell.vts")
        phxtest.run_phx(phx, ["export", "gen:shell?twist=30&ni=%d&nj=%d&nk=%d" % dims, "-o", vts])
        cells = dims[0] * dims[1] * dims[2]
        for mode in args.modes.split(","):
            base = None
            for ranks in [int(r) for r in args.ranks.split(",")]:
                row = run(args, tmp, vts, plugin, mode, ranks)
                img = phxtest.read_png(row.pop("png"))[..., :3].astype(np.float64)
                base = img if base is None else base
                diff = np.abs(img - base)
                row["max_levels"] = float(diff.max())
                row["off_share"] = float((diff > 2).any(axis=2).mean())
                row["cells"] = cells
                rows.append(row)
                print("%-11s %d ranks: frame %.3f s (first %.2f s), peak RSS %.0f MB a rank, "
                      "held %d cells, redistribute %.2f s, vs 1 rank: max %d levels, %.2f%% "
                      "off by > 2" % (mode, ranks, row["frame_seconds"], row["first_seconds"],
                                       row["peak_rss_max"] / 2**20, row["held_cells_max"],
                                       row["redistribute_seconds"], row["max_levels"],
                                       100 * row["off_share"]), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"cells": cells, "dims": dims, "size": SIZE, "frames": args.frames,
                       "rows": rows}, f, indent=1)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write("| representation | ranks | frame (slowest rank) | peak RSS (largest rank) "
                    "| cells held (largest rank) | redistribution | vs 1 rank: max levels, "
                    "pixels off by > 2 |\n|---|---|---|---|---|---|---|\n")
            for r in rows:
                f.write("| %s | %d | %.3f s | %.0f MB | %s | %s | %d, %.2f%% |\n" % (
                    r["mode"], r["ranks"], r["frame_seconds"], r["peak_rss_max"] / 2**20,
                    "%d" % r["held_cells_max"] if r["mode"] != "pv-volume" else "-",
                    "%.2f s" % r["redistribute_seconds"] if r["mode"] == "distributed" else "-",
                    r["max_levels"], 100 * r["off_share"]))
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
        for mode in args.modes.split(","):
            rs = [r for r in rows if r["mode"] == mode]
            a.plot([r["ranks"] for r in rs], [r["frame_seconds"] for r in rs], "o-", label=mode)
            b.plot([r["ranks"] for r in rs], [r["peak_rss_max"] / 2**20 for r in rs], "o-", label=mode)
        a.set_xlabel("MPI ranks (2 cores, oversubscribed)")
        a.set_ylabel("frame time, slowest rank (s)")
        b.set_xlabel("MPI ranks (2 cores, oversubscribed)")
        b.set_ylabel("peak RSS, largest rank (MB)")
        a.legend()
        a.set_title("%d cells, %dx%d, llvmpipe" % (cells, SIZE, SIZE), fontsize=9)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
    return 0


if __name__ == "__main__":
    code = main()
    if code is not None:
        sys.exit(code)
