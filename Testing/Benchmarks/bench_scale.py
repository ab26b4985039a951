#!/usr/bin/python3
"""bench_scale.py [options] - how time and memory of every `phx render` method grow with
the number of cells, from 1e4 to 5e7 cells of gen:shell?twist=30, in one run.

    /usr/bin/python3 Testing/Benchmarks/bench_scale.py --json out/bench-scale/scale.json \\
        --markdown out/bench-scale/scale.md --plot docs/images/scale.png

Grid: gen:shell?twist=30 with ni:nj:nk = 6:2:1 (the generator's own 24x8x4 shape), nk the
cube root of cells/12 rounded, so each --sizes entry is met to within a few per cent (the
real count is reported). Image: SIZE x SIZE (512), absorption only (--model xray, the
generator's kappa), one camera for every size: the bench_vtk_mappers.py view (azimuth -60,
elevation 25 degrees, view-up +z, view angle 30) at the distance of VTK's ResetCamera on the
grid's bounds (centre and radius read from `phx stats` of the smallest grid; the shell's
bounds do not depend on its resolution).

Per (method, size), one fresh `phx render` process (tets up to --slow-max-cells, 1e7 by
default): --method hex, exact, tets with
--repeat REPEAT (the warm medians of its JSON: frame, classify, upload, draw, read), or
--method reference (its ray-casting time). Peak RSS is that process's own ru_maxrss (from
os.wait4 on it alone). The machine is protected three ways: phx's --max-memory; before a
run the peak RSS is estimated as the previous size's peak RSS per cell times the cells
(larger than the truth where fixed costs dominate, so it errs on the safe side) and a run
whose estimate exceeds --max-rss is skipped, not started; and a running process whose RSS
passes --max-rss is killed. Runs that fail, time out (--timeout) or are killed are recorded
with their stderr and the benchmark goes on; a method's larger sizes are then skipped.
--max-seconds caps the whole benchmark: a run whose estimated wall time (the previous
size's, scaled by the cells) does not fit in what is left is skipped.

In VTK, for sizes up to --vtk-max-cells, bench_vtk_mappers.py's worker renders the same
grid (exported to .vts) with vtkProjectedHexahedraMapper (hexahedra, fans) and with
vtkProjectedTetrahedraMapper on vtkDataSetTriangleFilter's output, with its camera (the
one above) and its transfer function over `density` (VTK's mapper has no absorption-only
model), FRAMES frames; the ratio is their warm-frame medians.
"""
import argparse
import json
import math
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
import bench_vtk_mappers as bvm  # noqa: E402 - the VTK workers and machine description

METHODS = ["hex", "exact", "tets", "reference"]
GPU_METHODS = {"hex", "exact", "tets"}
# Comparison modes that stop at --slow-max-cells: tets draws up to 2.4x hex's triangles
# (14 s a frame at 1e7 cells on llvmpipe). exact goes on: at scale its cells are drawn by
# their pixel centres, on the CPU, and only those drawn by their fans read their points
# (compact above 4.2e6 cells).
SLOW_METHODS = {"tets"}
SIZES = [1e4, 4e4, 1.6e5, 6.4e5, 2.5e6, 1e7, 2.5e7, 5e7]
PHASES = ["classify", "upload", "draw", "read"]
SHELL = "gen:shell?twist=30"
VTK_MAPPERS = ["phx-hex-fans", "vtk-pt"]


def shell_dims(cells):
    """(ni, nj, nk) of the 6:2:1 shell nearest to `cells` cells."""
    k = max(1, int(round((cells / 12.0) ** (1.0 / 3.0))))
    return 6 * k, 2 * k, k


def shell_spec(dims):
    return "%s&ni=%d&nj=%d&nk=%d" % (SHELL, dims[0], dims[1], dims[2])


def parse_bytes(text):
    """'12G', '800M', '1.5e9' -> bytes."""
    t = text.strip().upper()
    mult = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}.get(t[-1:], 1)
    if t[-1:] in "KMG":
        t = t[:-1]
    try:
        v = float(t) * mult
    except ValueError:
        raise argparse.ArgumentTypeError("not a size in bytes (suffix K, M or G): %r" % text)
    if v <= 0:
        raise argparse.ArgumentTypeError("must be positive: %r" % text)
    return int(v)


def human_bytes(n):
    return "%.1f GB" % (n / 1e9) if n >= 1e9 else "%.0f MB" % (n / 1e6)


def physical_memory():
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def estimate(prev, cells, key):
    """prev[key] per cell of the previous size of a method, times `cells` (None: no data)."""
    if not prev or not prev.get(key) or not prev.get("cells"):
        return None
    return prev[key] / prev["cells"] * cells


def proc_rss(pid):
    """VmRSS of a running process in bytes (0 when it is gone)."""
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def run_child(cmd, timeout, max_rss, poll=0.05):
    """Runs cmd alone; returns (status, rc, stdout, stderr, peak_rss_bytes, wall_seconds).
    status: ok, failed (non-zero exit), timeout, or killed (RSS above max_rss)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=err, start_new_session=True)
        status = None
        while True:
            pid, wstatus, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if status is None:
                if time.perf_counter() - t0 > timeout:
                    status = "timeout"
                elif proc_rss(p.pid) > max_rss:
                    status = "killed"
                if status:
                    os.killpg(p.pid, signal.SIGKILL)
            time.sleep(poll)
        p.returncode = os.waitstatus_to_exitcode(wstatus)  # keeps Popen from waiting again
        wall = time.perf_counter() - t0
        out.seek(0)
        err.seek(0)
        so, se = out.read().decode(errors="replace"), err.read().decode(errors="replace")
    rc = p.returncode
    if status is None:
        status = "ok" if rc == 0 else "failed"
    return status, rc, so, se, ru.ru_maxrss * 1024, wall  # ru_maxrss is in KB on Linux


def camera(args):
    """The bench_vtk_mappers.py frame-0 view at ResetCamera's distance, from `phx stats`."""
    cmd = [args.phx, "stats", shell_spec(shell_dims(min(args.sizes))), "--threads", "1"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit("bench_scale: %s: %s" % (" ".join(cmd), r.stderr.strip()))
    c = json.loads(r.stdout)["camera"]
    fp = c["focal_point"]
    dist = math.dist(c["position"], fp)
    # ResetCamera puts the eye at radius / sin(angle / 2) from the bounds' centre
    radius = dist * math.sin(math.radians(c["view_angle"]) / 2)
    d = radius / math.sin(math.radians(bvm.VIEW_ANGLE) / 2)
    az, el = math.radians(bvm.AZIMUTH0), math.radians(bvm.ELEVATION0)
    pos = [fp[0] + d * math.cos(el) * math.cos(az), fp[1] + d * math.cos(el) * math.sin(az),
           fp[2] + d * math.sin(el)]
    return {"position": pos, "focal_point": fp, "view_up": [0.0, 0.0, 1.0], "view_angle": bvm.VIEW_ANGLE}


def phx_command(args, method, spec, cam, out):
    fmt = lambda v: ",".join("%.17g" % x for x in v)  # noqa: E731
    cmd = [args.phx, "render", spec, "-o", out, "--quiet", "--model", "xray", "--method", method,
           "--size", "%dx%d" % (args.size, args.size), "--position", fmt(cam["position"]),
           "--focal-point", fmt(cam["focal_point"]), "--view-up", fmt(cam["view_up"]),
           "--view-angle", "%.17g" % cam["view_angle"], "--max-memory", str(args.max_rss)]
    if method in GPU_METHODS:
        cmd += ["--repeat", str(args.repeat)]
    if args.threads:
        cmd += ["--threads", str(args.threads)]
    return cmd


def run_phx(args, method, dims, cam, tmp, prev, t_end):
    """One (method, size): the row of the report."""
    cells = dims[0] * dims[1] * dims[2]
    spec = shell_spec(dims)
    row = {"method": method, "spec": spec, "dims": list(dims), "cells": cells}
    est_rss = estimate(prev, cells, "peak_rss_bytes")
    est_wall = estimate(prev, cells, "wall_seconds")
    row["estimated_rss_bytes"] = est_rss
    row["estimated_wall_seconds"] = est_wall
    left = t_end - time.perf_counter()
    if method in SLOW_METHODS and cells > args.slow_max_cells * 1.05:
        row.update(status="skipped", reason="above --slow-max-cells %g" % args.slow_max_cells)
        return row
    if prev and prev.get("status") not in ("ok", None):
        row.update(status="skipped", reason="a smaller size %s" % prev["status"])
        return row
    if est_rss is not None and est_rss > args.max_rss:
        row.update(status="skipped", reason="estimated %.1f GB" % (est_rss / 1e9))
        return row
    if left <= 0:
        row.update(status="skipped", reason="no time left of --max-seconds")
        return row
    if est_wall is not None and est_wall > left:
        row.update(status="skipped", reason="estimated %.0f s, %.0f s of --max-seconds left" % (est_wall, left))
        return row
    out = os.path.join(tmp, "%s.npy" % method)
    cmd = phx_command(args, method, spec, cam, out)
    row["command"] = cmd
    load0 = os.getloadavg()
    status, rc, so, se, rss, wall = run_child(cmd, min(args.timeout, left), args.max_rss)
    if os.path.exists(out):
        os.remove(out)
    row.update(status=status, exit_code=rc, peak_rss_bytes=rss, wall_seconds=wall,
               rss_bytes_per_cell=rss / cells, loadavg_start=list(load0), loadavg_end=list(os.getloadavg()))
    if status == "timeout":
        row["reason"] = "timed out after %.1f s" % wall
    elif status == "killed":
        row["reason"] = "RSS passed --max-rss (%s)" % human_bytes(args.max_rss)
    elif status == "failed":
        row["reason"] = "exit %s" % rc
    if status != "ok":
        row["stderr"] = se.strip().splitlines()[-20:]
        return row
    try:
        info = json.loads(so)
    except ValueError:
        row.update(status="failed", reason="no JSON on stdout", stderr=se.strip().splitlines()[-20:])
        return row
    row["frame_seconds"] = info["frame_seconds"]
    for p in PHASES:
        if p + "_seconds" in info:
            row[p + "_seconds"] = info[p + "_seconds"]
    for k in ("triangles", "fragments", "segments", "frames", "renderer", "seconds", "cases", "culled_frustum"):
        if k in info:
            row[k] = info[k]
    return row


def run_vtk(args, dims, cam, tmp):
    """bench_vtk_mappers.py's workers on the same grid: {mapper: result}, and the ratio."""
    spec = shell_spec(dims)
    sub = tempfile.mkdtemp(prefix="vtk_", dir=tmp)
    ns = argparse.Namespace(phx=args.phx, data=args.data, grids=["gen-shell"], shell=spec, size=args.size,
                            frames=args.vtk_frames, pythonpath=args.pythonpath, timeout=args.timeout)
    specs = bvm.grid_specs(ns, sub)
    if "gen-shell" not in specs:
        return {"spec": spec, "error": "phx export failed"}
    res = {"spec": spec, "cells": dims[0] * dims[1] * dims[2], "frames": args.vtk_frames}
    for m in VTK_MAPPERS:
        r = bvm.run_worker(ns, sub, "gen-shell", specs["gen-shell"], m)
        keep = {k: r[k] for k in ("error", "median_seconds", "first_seconds", "maxrss_mb", "mapper_mb",
                                  "tets", "tetrahedralize_seconds", "camera0", "stderr_tail",
                                  "foreign_cpu_fraction", "worker_wall_seconds", "gl_renderer") if k in r}
        if "stats_median" in r:
            keep["stats_median"] = r["stats_median"]
        if "camera0" in r:  # the worker's ResetCamera against ours
            keep["camera_difference"] = max(abs(a - b) for k in ("position", "focal_point", "view_up")
                                            for a, b in zip(r["camera0"][k], cam[k]))
        res[m] = keep
    a, b = res.get("phx-hex-fans", {}), res.get("vtk-pt", {})
    if "median_seconds" in a and "median_seconds" in b:
        res["speedup_vs_pt"] = b["median_seconds"] / a["median_seconds"]
    return res


def fmt(v, f):
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else f % v


def markdown(report):
    m = report["machine"]
    lines = ["gen:shell?twist=30 (ni:nj:nk = 6:2:1), %dx%d, --model xray; GPU methods: warm median of "
             "--repeat %d; %s, %d CPUs, %s; peak RSS of each phx process; --max-rss %s" % (
                 report["size"], report["size"], report["repeat"], m.get("cpu"), m.get("cpus"),
                 m.get("gl_renderer", "GL ?"), human_bytes(report["max_rss_bytes"])), ""]
    lines.append("| cells | method | frame s | classify s | upload s | draw s | read s | triangles | peak RSS MB "
                 "| RSS bytes/cell | marginal bytes/cell | status |")
    lines.append("| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for r in report["results"]:
        status = r["status"] if r["status"] == "ok" else "%s: %s" % (r["status"], r.get("reason", ""))
        lines.append("| %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["cells"], r["method"], fmt(r.get("frame_seconds"), "%.3f"),
            *(fmt(r.get(p + "_seconds"), "%.3f") for p in PHASES), fmt(r.get("triangles"), "%d"),
            fmt(r.get("peak_rss_bytes", 0) / 1e6 if r.get("peak_rss_bytes") else None, "%.0f"),
            fmt(r.get("rss_bytes_per_cell"), "%.0f"), fmt(r.get("marginal_bytes_per_cell"), "%.0f"), status))
    ok = {(r["method"], r["cells"]): r for r in report["results"] if r["status"] == "ok"}
    cells = sorted({r["cells"] for r in report["results"]})
    meths = [x for x in report["methods"]]
    lines += ["", "Frame seconds side by side (reference / hex: below 1, the CPU reference is faster):", ""]
    lines.append("| cells | " + " | ".join(meths) + " | reference / hex |")
    lines.append("| ---: | " + " | ".join("---:" for _ in meths) + " | ---: |")
    for c in cells:
        row = [fmt(ok[(x, c)]["frame_seconds"], "%.3f") if (x, c) in ok else "-" for x in meths]
        ratio = (ok[("reference", c)]["frame_seconds"] / ok[("hex", c)]["frame_seconds"]
                 if ("reference", c) in ok and ("hex", c) in ok else None)
        lines.append("| %d | %s | %s |" % (c, " | ".join(row), fmt(ratio, "%.2f")))
    if report["vtk"]:
        lines += ["", "In VTK (bench_vtk_mappers.py's workers, transfer function over density, %d frames, "
                  "warm median):" % report["vtk"][0].get("frames", 0), ""]
        lines.append("| cells | vtkProjectedHexahedraMapper s | vtkProjectedTetrahedraMapper s | speed-up vs PT "
                     "| peak MB (ours / PT) |")
        lines.append("| ---: | ---: | ---: | ---: | --- |")
        for v in report["vtk"]:
            a, b = v.get("phx-hex-fans", {}), v.get("vtk-pt", {})
            lines.append("| %d | %s | %s | %s | %s / %s |" % (
                v.get("cells", 0), a.get("error") or fmt(a.get("median_seconds"), "%.4f"),
                b.get("error") or fmt(b.get("median_seconds"), "%.4f"), fmt(v.get("speedup_vs_pt"), "%.2fx"),
                fmt(a.get("maxrss_mb"), "%.0f"), fmt(b.get("maxrss_mb"), "%.0f")))
    lines += ["", "Total benchmark runtime: %.0f s" % report["total_seconds"]]
    return "\n".join(lines) + "\n"


def plot(report, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for meth in report["methods"]:
        i = METHODS.index(meth)  # the same colour for a method whatever --methods says
        rs = [r for r in report["results"] if r["method"] == meth and r["status"] == "ok"]
        if not rs:
            continue
        x = [r["cells"] for r in rs]
        lab = meth + (" (CPU)" if meth == "reference" else "")
        ax1.loglog(x, [r["frame_seconds"] for r in rs], "o-", color="C%d" % i, label=lab)
        ax2.loglog(x, [r["peak_rss_bytes"] / 1e6 for r in rs], "o-", color="C%d" % i, label=lab)
    for key, lab, st in (("phx-hex-fans", "VTK: vtkProjectedHexahedraMapper", "s--"),
                         ("vtk-pt", "VTK: vtkProjectedTetrahedraMapper", "^--")):
        vs = [v for v in report["vtk"] if "median_seconds" in v.get(key, {})]
        if vs:
            ax1.loglog([v["cells"] for v in vs], [v[key]["median_seconds"] for v in vs], st, color="gray",
                       mfc="white" if key == "vtk-pt" else "gray", label=lab)
            ax2.loglog([v["cells"] for v in vs], [v[key]["maxrss_mb"] for v in vs], st, color="gray",
                       mfc="white" if key == "vtk-pt" else "gray", label=lab)
    ax1.set_xlabel("cells")
    ax1.set_ylabel("seconds per frame (%dx%d)" % (report["size"], report["size"]))
    ax1.set_title("frame time")
    ax2.set_xlabel("cells")
    ax2.set_ylabel("peak RSS of the process (MB)")
    ax2.set_title("memory")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("gen:shell?twist=30, absorption only, %s" % report["machine"].get("gl_renderer", ""), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default=",".join("%g" % s for s in SIZES),
                    help="comma-separated cell counts (%(default)s)")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated subset of: " + ", ".join(METHODS))
    ap.add_argument("--size", type=int, default=512, help="image width and height (512)")
    ap.add_argument("--slow-max-cells", type=float, default=1e7,
                    help="tets stops at this many cells (1e7; hex, exact and the reference go "
                         "on)")
    ap.add_argument("--repeat", type=int, default=3, help="GPU methods: phx --repeat (3)")
    ap.add_argument("--threads", type=int, help="phx --threads (default: phx's, all CPUs)")
    ap.add_argument("--max-rss", type=parse_bytes,
                    help="skip or kill a run above this peak RSS, and phx --max-memory (60%% of the RAM)")
    ap.add_argument("--timeout", type=float, default=900, help="seconds per run (900)")
    ap.add_argument("--max-seconds", type=float, default=float("inf"), help="cap on the whole benchmark")
    ap.add_argument("--vtk-max-cells", type=float, default=4e5,
                    help="the VTK comparison up to this many cells, 0: none (4e5)")
    ap.add_argument("--vtk-frames", type=int, default=5, help="frames per VTK mapper (5)")
    ap.add_argument("--build", default=os.path.join(REPO, "build"), help="the build tree (REPO/build)")
    ap.add_argument("--phx", help="the phx tool (BUILD/bin/phx)")
    ap.add_argument("--pythonpath", help="where projected_hexahedra is (BUILD/lib/python3/dist-packages)")
    ap.add_argument("--data", default=os.path.join(REPO, "..", "shared", "data"), help=argparse.SUPPRESS)
    ap.add_argument("--json", help="write every number here")
    ap.add_argument("--markdown", help="write the tables here")
    ap.add_argument("--plot", help="a PNG: frame time and peak RSS against cells (log-log)")
    args = ap.parse_args(argv)

    t_start = time.perf_counter()
    args.phx = args.phx or os.path.join(args.build, "bin", "phx")
    args.pythonpath = args.pythonpath or os.path.join(args.build, "lib", "python3", "dist-packages")
    args.max_rss = args.max_rss or int(0.6 * physical_memory())
    try:
        args.sizes = sorted(float(s) for s in args.sizes.split(",") if s)
    except ValueError:
        ap.error("--sizes: comma-separated numbers, e.g. 1e4,4e4")
    args.methods = [m for m in args.methods.split(",") if m]
    bad = [m for m in args.methods if m not in METHODS]
    if bad:
        ap.error("unknown method %s (use %s)" % (", ".join(bad), ", ".join(METHODS)))
    if not args.sizes or min(args.sizes) < 1:
        ap.error("--sizes: at least one count >= 1")
    if args.repeat < 2 or args.size < 16 or args.timeout <= 0 or args.vtk_frames < 2:
        ap.error("--repeat >= 2 (a warm frame), --size >= 16, --timeout > 0, --vtk-frames >= 2, please")
    if not os.access(args.phx, os.X_OK):
        ap.error("no phx at %s (build first, or --phx)" % args.phx)
    if args.vtk_max_cells > 0 and not os.environ.get("DISPLAY"):
        print("bench_scale: no DISPLAY, so no VTK comparison (run under xvfb-run -a)", file=sys.stderr)
        args.vtk_max_cells = 0
    t_end = t_start + args.max_seconds

    cam = camera(args)
    report = {"grid": SHELL, "size": args.size, "repeat": args.repeat, "methods": args.methods,
              "camera": cam, "max_rss_bytes": args.max_rss, "timeout_seconds": args.timeout,
              "max_seconds": args.max_seconds if math.isfinite(args.max_seconds) else None,
              "machine": {"cpus": os.cpu_count(), "cpu": bvm.cpu_model(), "platform": platform.platform(),
                          "memory_bytes": physical_memory(), "git": bvm.git_describe(), "phx": args.phx,
                          "loadavg_start": list(os.getloadavg())},
              "command": " ".join([sys.executable] + sys.argv), "results": [], "vtk": []}
    prev = {}
    with tempfile.TemporaryDirectory(prefix="bench_scale_") as tmp:
        for target in args.sizes:
            dims = shell_dims(target)
            for meth in args.methods:
                print("%s %d cells ..." % (meth, dims[0] * dims[1] * dims[2]), end=" ", flush=True, file=sys.stderr)
                row = run_phx(args, meth, dims, cam, tmp, prev.get(meth), t_end)
                row["target_cells"] = target
                p = prev.get(meth)
                if row["status"] == "ok" and p and p.get("status") == "ok" and row["cells"] > p["cells"]:
                    row["marginal_bytes_per_cell"] = ((row["peak_rss_bytes"] - p["peak_rss_bytes"]) /
                                                      (row["cells"] - p["cells"]))
                if row["status"] == "ok":
                    print("%.3f s/frame, %.0f MB (%.0f s)" % (row["frame_seconds"], row["peak_rss_bytes"] / 1e6,
                                                             row["wall_seconds"]), file=sys.stderr)
                    report["machine"].setdefault("gl_renderer", row.get("renderer"))
                else:
                    print("%s: %s" % (row["status"], row.get("reason")), file=sys.stderr)
                    for ln in row.get("stderr", [])[-5:]:
                        print("    " + ln, file=sys.stderr)
                report["results"].append(row)
                if row["status"] != "skipped" or not p:
                    prev[meth] = row
            cells = dims[0] * dims[1] * dims[2]
            if cells <= args.vtk_max_cells:
                if time.perf_counter() > t_end:
                    report["vtk"].append({"spec": shell_spec(dims), "cells": cells, "error": "no --max-seconds left"})
                    continue
                print("VTK %d cells ..." % cells, end=" ", flush=True, file=sys.stderr)
                try:
                    v = run_vtk(args, dims, cam, tmp)
                except Exception as e:  # noqa: BLE001 - recorded, the scaling runs go on
                    v = {"spec": shell_spec(dims), "cells": cells, "error": "%s: %s" % (type(e).__name__, e)}
                print(fmt(v.get("speedup_vs_pt"), "ours %.2fx vtkProjectedTetrahedraMapper") or "failed",
                      file=sys.stderr)
                report["vtk"].append(v)
    report["total_seconds"] = time.perf_counter() - t_start
    report["machine"]["loadavg_end"] = list(os.getloadavg())
    md = markdown(report)
    for path, text in ((args.json, json.dumps(report, indent=1)), (args.markdown, md)):
        if path:
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
            with open(path, "w") as f:
                f.write(text)
    if args.plot:
        os.makedirs(os.path.dirname(os.path.abspath(args.plot)), exist_ok=True)
        plot(report, args.plot)
    print(md, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
