#!/usr/bin/python3
"""bench_trade.py [options] - speed against accuracy: every phx render method, auto at
several tolerances and the mapper's levels of detail, on the real grids, with the Pareto
plot (frame time against error) and a markdown table. `make bench-trade` runs it:

    xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" /usr/bin/python3 \\
        Testing/Benchmarks/bench_trade.py --plot docs/images/trade.png --markdown OUT.md

What is measured, per grid and per camera (--frames cameras turning about the grid's
centre, as bench_methods.py's):

- the image: the optical depth (absorption only, kappa = 1 for files, the generator's
  kappa for gen: grids) at SIZE x SIZE;
- the error: against `phx render --method reference --face-model triangles` (the CPU ray
  caster in double precision, with the faces the GPU methods share), RMSE over the
  covered pixels relative to the reference's mean optical depth (phx_bench.errors);
  the mean over the cameras;
- the frame time: `phx render --repeat R`'s warm frames (classify + upload + draw + read
  back, the median of frames 2..R, R = 6), then the median over the cameras; the reference's is
  its ray casting.
- the levels of detail (--levels 1,2,4), which only the VTK mapper draws (the phx tool
  has no coarse lattices): vtkProjectedHexahedraMapper in AbsorptionOnly with a cell
  array kappa = 1 (or the grid's own kappa), Fans, SetLevelOfDetail(L) with
  AutoAdjustLevelOfDetailOff, in an offscreen window of the same size and camera; its
  OpticalDepth float image against the same reference; its frame time the wall clock
  around Render() + WaitForCompletion(), median of R frames after one warm-up, the camera
  turning by 0.5 degrees and back between frames so that no frame reuses the last one's
  fans (the error frame is at the camera itself). Its level 1 is drawn too, so that the
  levels compare with a full frame of the same renderer: VTK's window and phx's OSMesa
  context are different GL contexts, so these times are their own series.

Auto's points against the fixed modes (hex, exact, tets): a point is `above` the front
when a fixed mode is at least as accurate and more than NOISE (--noise, 0.1) faster,
`below` when no fixed mode is at least as accurate and as fast, `on` otherwise (within
the timing noise of a fixed mode that is as accurate).
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
from phx_bench import errors, orbit, render, reset_camera  # noqa: E402

GRIDS = [("combustor", "combustor/combxyz.bin"),
         ("lox-post", "lox-post/postxyz.bin"),
         ("s-duct", "cfl3d-sduct/sduct.new.x.bin"),
         ("5blocks-cgns", "cgns-5blocks/5blocks.cgns")]
FIXED = ("hex", "exact", "tets")
TOLERANCES = "1e-2,3e-3,1e-3,3e-4,1e-4"


def series_of(method):
    return method.split(":")[0]


# ---- the levels of detail, through the VTK mapper -------------------------------------

def vtk_input(phx, inp, tmp):
    """The grid as VTK reads it (what phx's loader reads, through the same VTK readers),
    with a cell array kappa = 1 where it has none (phx's kappa for files)."""
    from vtkmodules.vtkCommonCore import vtkDoubleArray
    from vtkmodules.vtkCommonDataModel import vtkStructuredGrid

    if inp.startswith("gen:"):
        path = os.path.join(tmp, "gen.vts")
        r = subprocess.run([phx, "export", inp, "-o", path], capture_output=True, text=True)
        if r.returncode:
            raise SystemExit("phx export %s: %s" % (inp, r.stderr.strip()))
        inp = path
    if inp.endswith(".vts"):
        from vtkmodules.vtkIOXML import vtkXMLStructuredGridReader
        reader = vtkXMLStructuredGridReader()
        reader.SetFileName(inp)
    elif inp.endswith(".cgns"):
        from vtkmodules.vtkIOCGNSReader import vtkCGNSReader
        reader = vtkCGNSReader()
        reader.SetFileName(inp)
        reader.UpdateInformation()
        reader.EnableAllBases()
    else:
        from vtkmodules.vtkIOParallel import vtkMultiBlockPLOT3DReader
        reader = vtkMultiBlockPLOT3DReader()
        reader.SetAutoDetectFormat(1)
        reader.SetXYZFileName(inp)
    reader.Update()
    data = reader.GetOutputDataObject(0)
    blocks = [data] if isinstance(data, vtkStructuredGrid) else []
    if not blocks:
        it = data.NewIterator()
        it.InitTraversal()
        while not it.IsDoneWithTraversal():
            b = it.GetCurrentDataObject()
            if isinstance(b, vtkStructuredGrid) and b.GetNumberOfCells() > 0:
                blocks.append(b)
            it.GoToNextItem()
    for b in blocks:
        if b.GetCellData().GetArray("kappa") is None:
            k = vtkDoubleArray()
            k.SetName("kappa")
            k.SetNumberOfTuples(b.GetNumberOfCells())
            k.Fill(1.0)
            b.GetCellData().AddArray(k)
    return data, sum(b.GetNumberOfCells() for b in blocks)


class LevelRenderer:
    """One offscreen window and mapper per grid: the optical depth at a level and camera."""

    def __init__(self, data, size):
        from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkVolume, vtkVolumeProperty
        import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
        from projected_hexahedra import vtkProjectedHexahedraMapper

        self.mapper = vtkProjectedHexahedraMapper()
        self.mapper.SetInputData(data)
        self.mapper.SetOpticalModelToAbsorptionOnly()
        self.mapper.SetExtinctionArrayName("kappa")
        self.mapper.SetThicknessModeToFans()
        self.mapper.AutoAdjustLevelOfDetailOff()
        self.volume = vtkVolume()
        self.volume.SetMapper(self.mapper)
        self.volume.SetProperty(vtkVolumeProperty())
        self.ren = vtkRenderer()
        self.win = vtkRenderWindow()
        self.win.SetOffScreenRendering(1)
        self.win.SetMultiSamples(0)
        self.win.SetSize(size, size)
        self.win.AddRenderer(self.ren)
        self.ren.AddVolume(self.volume)
        self.bounds = self.mapper.GetBounds()

    def frame(self, cam, turn=0.0):
        c = self.ren.GetActiveCamera()
        c.SetPosition(*cam["position"])
        c.SetFocalPoint(*cam["focal_point"])
        c.SetViewUp(*cam["view_up"])
        c.SetViewAngle(cam.get("view_angle", 30.0))
        if turn:
            c.Azimuth(turn)
        self.ren.ResetCameraClippingRange(self.bounds)
        t0 = time.perf_counter()
        self.win.Render()
        self.win.WaitForCompletion()
        return time.perf_counter() - t0

    def level(self, lev, cam, repeat):
        """(median frame seconds, optical depth with row 0 at the top as phx writes it)."""
        from vtkmodules.util.numpy_support import vtk_to_numpy
        self.mapper.SetLevelOfDetail(lev)
        self.frame(cam, 0.5)
        ts = []
        for i in range(repeat):
            ts.append(self.frame(cam, 0.5 if (repeat - 1 - i) % 2 else 0.0))
        st = self.mapper.GetLastRenderStatistics()
        drawn = st.GetAbstractArray("level_of_detail").GetTuple1(0)
        if drawn != lev:
            raise SystemExit("bench_trade: level %d asked, %g drawn" % (lev, drawn))
        img = self.mapper.GetFloatImage()
        w, h, _ = img.GetDimensions()
        tau = vtk_to_numpy(img.GetPointData().GetArray("OpticalDepth")).reshape(h, w, -1)[:, :, 0]
        return statistics.median(ts), tau[::-1].astype(np.float64)


# ---- the run ---------------------------------------------------------------------------

def measure(args, name, inp, tmp):
    methods = args.methods
    c0 = reset_camera(args.phx, inp)
    cams = [orbit(c0, k, args.frames) for k in range(args.frames)]
    acc = {}

    def add(m, t, rmse, mx, info=None):
        a = acc.setdefault(m, {"t": [], "rmse": [], "max": []})
        a["t"].append(t)
        a["rmse"].append(rmse)
        a["max"].append(mx)
        if info and m.startswith("auto:"):
            a["cells"] = (info["auto_exact_cells"], info["auto_fans_cells"],
                          info.get("auto_tets_cells", 0))

    lr, cells = None, None
    if args.levels:
        data, cells = vtk_input(args.phx, inp, tmp)
        lr = LevelRenderer(data, args.size)
    refs = []
    for cam in cams:
        t, info, ref = render(args.phx, inp, "reference", cam, args.size, os.path.join(tmp, "ref.npy"))
        add("reference", t, 0.0, 0.0)
        refs.append(ref)
        for m in methods:
            t, info, img = render(args.phx, inp, m, cam, args.size, os.path.join(tmp, "m.npy"), args.repeat)
            add(m, t, *errors(img, ref), info=info)
        for lev in args.levels:
            t, img = lr.level(lev, cam, args.repeat)
            add("level:%d" % lev, t, *errors(img, ref))
    rows = []
    for m, a in acc.items():
        row = {"grid": name, "input": inp, "method": m, "series": series_of(m), "size": args.size,
               "frames": args.frames, "repeat": args.repeat,
               "median_seconds": statistics.median(a["t"]),
               "rmse_rel": statistics.mean(a["rmse"]), "max_rel": max(a["max"])}
        if "cells" in a:
            row["auto_exact_cells"], row["auto_fans_cells"], row["auto_tets_cells"] = a["cells"]
        rows.append(row)
    place(rows, args.noise)
    return rows


def place(rows, noise):
    """Each auto row's place against the fixed modes' front (see the module's doc)."""
    fixed = [r for r in rows if r["series"] in FIXED]
    for r in rows:
        if r["series"] != "auto" or not fixed:
            continue
        better = [f for f in fixed if f["rmse_rel"] <= r["rmse_rel"]]
        fastest = min(better, key=lambda f: f["median_seconds"]) if better else None
        if fastest is None or fastest["median_seconds"] >= r["median_seconds"]:
            r["front"] = "below"
        elif fastest["median_seconds"] * (1 + noise) >= r["median_seconds"]:
            r["front"] = "on"
        else:
            r["front"] = "above"
        r["front_method"] = fastest["method"] if fastest else None
        r["front_seconds"] = fastest["median_seconds"] if fastest else None


def front(points):
    """The fixed modes' Pareto front: (error, time) points that no other point is at least
    as good as in both, by error."""
    keep = [p for p in points if not any(q != p and q[0] <= p[0] and q[1] <= p[1] for q in points)]
    return sorted(keep)


COLOURS = {"hex": "tab:blue", "exact": "tab:red", "tets": "tab:green", "auto": "tab:orange",
           "level": "tab:purple", "reference": "black"}


def plot(rows, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grids = list(dict.fromkeys(r["grid"] for r in rows))
    n = len(grids)
    cols = 2 if n > 1 else 1
    fig, axes = plt.subplots((n + cols - 1) // cols, cols, figsize=(6.2 * cols, 4.6 * ((n + cols - 1) // cols)),
                             squeeze=False)
    floor = 1e-7   # errors of 0 (exact agreement) drawn at the axis' floor
    for ax, g in zip(axes.flat, grids):
        rs = [r for r in rows if r["grid"] == g and r["series"] != "reference"]
        for s in ("hex", "exact", "tets", "auto", "level"):
            pts = [r for r in rs if r["series"] == s]
            if not pts:
                continue
            if s in ("auto", "level"):
                pts.sort(key=lambda r: float(r["method"].split(":")[1]), reverse=(s == "auto"))
            x = [max(r["rmse_rel"], floor) for r in pts]
            y = [r["median_seconds"] for r in pts]
            label = {"auto": "auto (T from %s to %s)" % (pts[0]["method"][5:], pts[-1]["method"][5:]),
                     "level": "mapper, Fans, levels of detail"}.get(s, s)
            ax.plot(x, y, "o-" if s in ("auto", "level") else "s", color=COLOURS[s], label=label, ms=6)
            if s in ("auto", "level"):
                for r, xi, yi in zip(pts, x, y):
                    tag = ("T=" if s == "auto" else "L") + r["method"].split(":")[1]
                    ax.annotate(tag, (xi, yi), textcoords="offset points", xytext=(4, 4), fontsize=7,
                                color=COLOURS[s])
        fr = front([(max(r["rmse_rel"], floor), r["median_seconds"]) for r in rs if r["series"] in FIXED])
        if fr:
            xs, ys = [p[0] for p in fr], [p[1] for p in fr]
            right = max(max(r["rmse_rel"] for r in rs) * 3, xs[-1] * 3)
            ax.step(xs + [right], ys + [ys[-1]], where="post", color="grey", ls="--", lw=1,
                    label="front of the fixed modes")
        ref = [r for r in rows if r["grid"] == g and r["series"] == "reference"]
        if ref:
            ax.axhline(ref[0]["median_seconds"], color="black", lw=0.8, ls=":",
                       label="CPU reference's time (%.2f s)" % ref[0]["median_seconds"])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("RMSE against the reference / mean optical depth")
        ax.set_ylabel("frame time [s]")
        ax.set_title(g, fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=7, loc="best")
    for ax in list(axes.flat)[n:]:
        ax.set_axis_off()
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def markdown(rows):
    out = ["| grid | method | frame (s) | RMSE | max | against the fixed front |",
           "|---|---|---:|---:|---:|---|"]
    for r in rows:
        where = ""
        if "front" in r:
            where = r["front"]
            if r["front_method"]:
                where += " (%s: %.3f s)" % (r["front_method"], r["front_seconds"])
        if "auto_exact_cells" in r:
            n = r["auto_exact_cells"] + r["auto_fans_cells"] + r.get("auto_tets_cells", 0)
            where += "; of %d drawn cells %d exact, %d as tets" % (n, r["auto_exact_cells"],
                                                                   r.get("auto_tets_cells", 0))
        out.append("| %s | %s | %.3f | %.2e | %.2e | %s |" % (r["grid"], r["method"], r["median_seconds"],
                                                           r["rmse_rel"], r["max_rel"], where))
    return "\n".join(out) + "\n"


def summary(rows):
    """One line per grid: where auto's points lie against the fixed modes' front."""
    out = []
    for g in dict.fromkeys(r["grid"] for r in rows):
        auto = [r for r in rows if r["grid"] == g and "front" in r]
        if not auto:
            continue
        count = {k: [r["method"][5:] for r in auto if r["front"] == k] for k in ("below", "on", "above")}
        out.append("%s: auto %s" % (g, "; ".join("%s the front at T = %s" % (k, ", ".join(v))
                                                  for k, v in count.items() if v)))
    return out


def parse(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--phx", default=os.path.join(REPO, "build", "bin", "phx"), help="the phx tool (build/bin/phx)")
    ap.add_argument("--build", default=os.path.join(REPO, "build"), help="the build tree, for the VTK module")
    ap.add_argument("--data", default=os.environ.get("PHX_DATA_DIR", os.path.join(REPO, "..", "shared", "data")))
    ap.add_argument("--grids", help="comma-separated: names (%s) or gen: specs; default all"
                    % ", ".join(g for g, _ in GRIDS))
    ap.add_argument("--size", type=int, default=512, help="image width and height (512)")
    ap.add_argument("--frames", type=int, default=2, help="cameras per grid (2)")
    # 6: on the small grids frames 2 and 3 still carry the vertex buffers' first uploads
    # (5blocks.cgns: 0.2 s against 0.02 s from frame 4 on); the median of frames 2..6 is
    # past them.
    ap.add_argument("--repeat", type=int, default=6, help="frames per measurement; the median of frames 2.. (6)")
    ap.add_argument("--methods", default="hex,exact,tets",
                    help="fixed methods (hex,exact,tets), besides auto; also reference-triangles (the reference "
                    "run again, as a method: a check) and reference-bilinear")
    ap.add_argument("--tolerances", default=TOLERANCES, help="auto's tolerances (%s); 'none' for no auto" % TOLERANCES)
    ap.add_argument("--levels", default="1,2,4", help="the mapper's levels of detail (1,2,4); 'none' to leave them out")
    ap.add_argument("--noise", type=float, default=0.1, help="timing noise allowed 'on' the front (0.1)")
    ap.add_argument("--json", help="write the rows here")
    ap.add_argument("--markdown", help="write the table here")
    ap.add_argument("--plot", help="write the Pareto plot here (PNG)")
    args = ap.parse_args(argv)
    if args.frames < 1 or args.repeat < 2 or args.size < 1:
        ap.error("--frames must be >= 1, --repeat >= 2 (its first frame is cold), --size >= 1")
    args.methods = [m for m in args.methods.split(",") if m]
    for m in args.methods:
        if m not in FIXED + ("reference-triangles", "reference-bilinear"):
            ap.error("unknown method %r (hex, exact, tets, reference-triangles, reference-bilinear)" % m)
    if args.tolerances != "none":
        for t in args.tolerances.split(","):
            try:
                float(t)
            except ValueError:
                ap.error("bad tolerance %r" % t)
            args.methods.append("auto:" + t)
    args.levels = [] if args.levels == "none" else [int(v) for v in args.levels.split(",")]
    if any(v not in (1, 2, 4) for v in args.levels):
        ap.error("levels are 1, 2 and 4")
    names = dict(GRIDS)
    args.inputs = []
    for g in (args.grids.split(",") if args.grids else [g for g, _ in GRIDS]):
        if g.startswith("gen:"):
            args.inputs.append((g, g))
        elif g in names:
            args.inputs.append((g, os.path.join(args.data, names[g])))
        else:
            ap.error("unknown grid %r (%s, or gen:...)" % (g, ", ".join(names)))
    return args


def main(argv):
    args = parse(argv)
    if args.levels:
        sys.path.insert(0, os.path.join(args.build, "lib", "python3", "dist-packages"))
    t0 = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, inp in args.inputs:
            if not inp.startswith("gen:") and not os.path.exists(inp):
                raise SystemExit("bench_trade: no %s (--data)" % inp)
            rs = measure(args, name, inp, tmp)
            rows += rs
            print("%s, %dx%d, %d cameras, %d frames each (%.0f s so far):" % (
                name, args.size, args.size, args.frames, args.repeat, time.perf_counter() - t0))
            for r in rs:
                print("  %-10s %8.3f s   rmse %.2e   max %.2e  %s" % (r["method"], r["median_seconds"], r["rmse_rel"],
                                                                   r["max_rel"], r.get("front", "")))
    total = time.perf_counter() - t0
    print("\n".join(summary(rows)))
    print("total %.0f s" % total)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"total_seconds": total, "command": " ".join(sys.argv), "rows": rows}, f, indent=1)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(markdown(rows))
    if args.plot:
        plot(rows, args.plot, "optical depth, %dx%d, %d cameras; errors against the CPU reference (triangle faces)"
             % (args.size, args.size, args.frames))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
