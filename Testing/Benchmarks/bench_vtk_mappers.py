#!/usr/bin/python3
"""bench_vtk_mappers.py [options] - speed and accuracy of vtkProjectedHexahedraMapper against
VTK's unstructured-grid volume mappers (issue 6), all in one run.

Run it under an X server (VTK's offscreen windows still need one here):

    xvfb-run -a /usr/bin/python3 Testing/Benchmarks/bench_vtk_mappers.py \\
        --json /tmp/bench_vtk.json --markdown /tmp/bench_vtk.md [--images DIR] [--plot P.png]

Grids (--grids): the combustor (PLOT3D, Density, Testing/Data/combustor_density.tf.json),
the LOX post (PLOT3D, StagnationEnergy, Testing/Data/lox_energy.tf.json) and gen:shell
(`phx export 'gen:shell' -o shell.vts`, point array density, a transfer function made here
over its data range). Each grid is rendered with the same transfer function by every mapper:

  phx-hex-fans    vtkProjectedHexahedraMapper, hexahedra, SetThicknessModeToFans
  phx-hex-exact   vtkProjectedHexahedraMapper, hexahedra, SetThicknessModeToFragmentExact
  phx-tets-fans   vtkProjectedHexahedraMapper, SetCellModeToTetrahedra, fans
  vtk-pt          vtkProjectedTetrahedraMapper            } each fed the vtkDataSetTriangleFilter
  vtk-zsweep      vtkUnstructuredGridVolumeZSweepMapper    } output of the same grid, as users
  vtk-raycast     vtkUnstructuredGridVolumeRayCastMapper   } must do today (timed separately)

(--mappers picks a subset.) Every (mapper, grid) runs in its own subprocess (this script with
--worker), so that its peak memory (getrusage ru_maxrss) is its own. The worker opens a
SIZE x SIZE offscreen window (black background, no other props, no multisampling), renders
it once empty (context creation, not timed), adds the volume, resets the camera on the
grid's bounds (view angle 30, looking from azimuth -60 / elevation 25 degrees, view-up +z)
and renders FRAMES frames, the camera turning by Azimuth(360 / FRAMES) about the view-up
between frames. Frame time = wall clock around renderWindow.Render() + WaitForCompletion()
(glFinish); the image is read afterwards (vtkWindowToImageFilter, not re-rendering). The
first frame includes the mapper's one-off work (upload, tables, shader compiles); "median"
is over the warm frames 1..FRAMES-1. The VTK mappers' automatic image sample distance is
turned off (ImageSampleDistance 1: every pixel), so all mappers draw full resolution.

Accuracy: the frame-0 camera (ResetCamera's position, focal point, view-up, view angle)
goes to `phx render --method reference --model tf` (the CPU ray caster, bilinear faces,
--tf-tolerance 1e-4). RMSE (screen) compares the 8-bit on-screen RGB of frame 0 (/255)
with the reference radiance clamped to [0, 1]; RMSE (float) compares our mapper's
GetFloatImage() "Radiance" (rows flipped: VTK's row 0 is the bottom) with the unclamped
reference. Both are over all pixels and the 3 channels.

Memory: peak MB = ru_maxrss of the worker (python + VTK + data + GL context + mapper);
mapper MB = ru_maxrss minus the RSS just after the data were read (so for the VTK mappers
it includes the tetrahedralized copy, and for all the context's and llvmpipe's buffers).

For our mapper the per-phase times of GetLastRenderStatistics() are kept per frame and
their medians over the warm frames reported (gather, upload, sort, classify, draw, read,
composite, total; triangles, fragments).
"""
import argparse
import json
import math
import os
import platform
import resource
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))

MAPPERS = [
    # key, label, kind, options
    ("phx-hex-fans", "PHX hexahedra, fans", "phx", {"cell": "hexahedra", "thickness": "fans"}),
    ("phx-hex-exact", "PHX hexahedra, fragment-exact", "phx", {"cell": "hexahedra", "thickness": "exact"}),
    ("phx-tets-fans", "PHX tetrahedra, fans", "phx", {"cell": "tetrahedra", "thickness": "fans"}),
    ("vtk-pt", "vtkProjectedTetrahedraMapper", "vtk", {"class": "vtkProjectedTetrahedraMapper"}),
    ("vtk-zsweep", "vtkUnstructuredGridVolumeZSweepMapper", "vtk",
     {"class": "vtkUnstructuredGridVolumeZSweepMapper"}),
    ("vtk-raycast", "vtkUnstructuredGridVolumeRayCastMapper", "vtk",
     {"class": "vtkUnstructuredGridVolumeRayCastMapper"}),
]
MAPPER_BY_KEY = {m[0]: m for m in MAPPERS}
GRIDS = ["combustor", "lox-post", "gen-shell"]
PHASES = ["gather", "upload", "sort", "classify", "draw", "read", "composite", "total"]
VIEW_ANGLE = 30.0
AZIMUTH0, ELEVATION0 = -60.0, 25.0  # the frame-0 view direction (degrees), view-up +z


def frame0_camera(ren, bounds):
    """Sets ren's camera to the benchmarks' first view of bounds: VIEW_ANGLE, looking at
    their centre from AZIMUTH0, ELEVATION0 (view-up +z), at the distance of VTK's
    ResetCamera; returns the camera."""
    cam = ren.GetActiveCamera()
    cam.SetViewAngle(VIEW_ANGLE)
    c = [0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]), 0.5 * (bounds[4] + bounds[5])]
    az, el = math.radians(AZIMUTH0), math.radians(ELEVATION0)
    cam.SetFocalPoint(*c)
    cam.SetPosition(c[0] + math.cos(el) * math.cos(az), c[1] + math.cos(el) * math.sin(az),
                    c[2] + math.sin(el))
    cam.SetViewUp(0, 0, 1)
    ren.ResetCamera(bounds)
    return cam


def rss_mb():
    """The current resident set size (VmRSS) in MB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def cpu_snapshot():
    """(busy CPU seconds of the whole machine, CPU seconds of this process, wall clock)."""
    tick = os.sysconf("SC_CLK_TCK")
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    busy = (sum(v[:8]) - v[3] - v[4]) / tick  # all but idle and iowait (guest is in user)
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return busy, ru.ru_utime + ru.ru_stime, time.perf_counter()


def foreign_load(a, b):
    """The CPUs' time spent on other processes between two snapshots, as a fraction of all
    the CPUs' time (0: the machine was ours alone)."""
    wall = b[2] - a[2]
    if wall <= 0:
        return 0.0
    return max(0.0, ((b[0] - a[0]) - (b[1] - a[1])) / (wall * (os.cpu_count() or 1)))


def maxrss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KB on Linux


# ----------------------------------------------------------------------------- worker


def tf_from_preset(path):
    """A ParaView colour-map preset (the format phx --tf reads) as VTK functions."""
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction

    with open(path) as f:
        p = json.load(f)
    if isinstance(p, list):
        p = p[0]
    ctf = vtkColorTransferFunction()
    ctf.SetColorSpaceToRGB()
    rgb = p["RGBPoints"]
    for i in range(0, len(rgb), 4):
        ctf.AddRGBPoint(rgb[i], rgb[i + 1], rgb[i + 2], rgb[i + 3])
    otf = vtkPiecewiseFunction()
    pts = p.get("Points")
    if pts:
        for i in range(0, len(pts), 4):
            otf.AddPoint(pts[i], pts[i + 1], pts[i + 2], pts[i + 3])
    else:
        otf.AddPoint(rgb[0], 0.0)
        otf.AddPoint(rgb[-4], 1.0)
    return ctf, otf, float(p.get("ScalarOpacityUnitDistance", 1.0))


def load_grid(spec):
    """The grid as a vtkStructuredGrid with spec['scalars'] as its active point scalars."""
    if spec["format"] == "plot3d":
        from vtkmodules.vtkIOParallel import vtkMultiBlockPLOT3DReader

        r = vtkMultiBlockPLOT3DReader()
        r.SetAutoDetectFormat(1)
        r.SetXYZFileName(spec["xyz"])
        r.SetQFileName(spec["q"])
        r.Update()
        grid = r.GetOutput().GetBlock(0)
    else:
        from vtkmodules.vtkIOXML import vtkXMLStructuredGridReader

        r = vtkXMLStructuredGridReader()
        r.SetFileName(spec["file"])
        r.Update()
        grid = r.GetOutput()
    if grid is None or grid.GetNumberOfCells() == 0:
        raise RuntimeError("no cells read from %s" % spec)
    if grid.GetPointData().GetArray(spec["scalars"]) is None:
        raise RuntimeError("no point array %s" % spec["scalars"])
    grid.GetPointData().SetActiveScalars(spec["scalars"])
    return grid


def gl_info(window):
    info = {}
    try:
        caps = window.ReportCapabilities()
        for line in caps.splitlines():
            for key in ("vendor", "renderer", "version"):
                tag = "OpenGL %s string:" % key
                if line.strip().startswith(tag):
                    info["gl_" + key] = line.split(":", 1)[1].strip()
    except Exception as e:  # noqa: BLE001 - optional information
        info["gl_error"] = str(e)
    return info


def field_stats(fd):
    out = {}
    for i in range(fd.GetNumberOfArrays()):
        a = fd.GetAbstractArray(i)
        if a is None or a.GetNumberOfTuples() < 1:
            continue
        v = a.GetVariantValue(0)
        try:
            out[a.GetName()] = float(v.ToDouble()) if v.IsNumeric() else v.ToString()
        except Exception:  # noqa: BLE001
            out[a.GetName()] = str(v)
    return out


def worker(spec_path):
    """One (mapper, grid): render the frames, write spec['result'] (JSON) and the images."""
    with open(spec_path) as f:
        spec = json.load(f)
    sys.path.insert(0, spec["pythonpath"])
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkRenderingCore import (vtkRenderer, vtkRenderWindow, vtkVolume,
                                             vtkVolumeProperty, vtkWindowToImageFilter)
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 - the OpenGL factories
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
    import vtkmodules.vtkRenderingVolume as vtkRenderingVolume

    res = {"grid": spec["grid"], "mapper": spec["mapper"], "rss_after_import_mb": rss_mb(),
           "loadavg_start": list(os.getloadavg())}
    key, label, kind, opts = MAPPER_BY_KEY[spec["mapper"]]
    size = spec["size"]

    t0 = time.perf_counter()
    grid = load_grid(spec["input"])
    res["load_seconds"] = time.perf_counter() - t0
    res["rss_after_load_mb"] = rss_mb()
    res["maxrss_after_load_mb"] = maxrss_mb()
    res["cells"] = grid.GetNumberOfCells()
    res["points"] = grid.GetNumberOfPoints()
    bounds = grid.GetBounds()
    res["bounds"] = list(bounds)
    res["scalar_range"] = list(grid.GetPointData().GetScalars().GetRange())

    if kind == "phx":
        from projected_hexahedra import vtkProjectedHexahedraMapper

        import projected_hexahedra

        libs = [os.path.join(os.path.dirname(projected_hexahedra.__file__), "vtkRenderingProjectedHexahedra.so"),
                os.path.join(spec["pythonpath"], "..", "..", "libvtkRenderingProjectedHexahedra.so")]
        res["mapper_library_mtimes"] = {os.path.normpath(p): time.ctime(os.path.getmtime(p))
                                        for p in libs if os.path.exists(p)}
        mapper = vtkProjectedHexahedraMapper()
        mapper.SetInputData(grid)
        mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectScalarArray(spec["input"]["scalars"])
        mapper.SetOpticalModelToTransferFunction()
        if opts["cell"] == "tetrahedra":
            mapper.SetCellModeToTetrahedra()
        else:
            mapper.SetCellModeToHexahedra()
        if opts["thickness"] == "exact":
            mapper.SetThicknessModeToFragmentExact()
        else:
            mapper.SetThicknessModeToFans()
        res["rss_after_tets_mb"] = res["rss_after_load_mb"]
    else:
        from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter

        t0 = time.perf_counter()
        tri = vtkDataSetTriangleFilter()
        tri.SetInputData(grid)
        tri.Update()
        tets = tri.GetOutput()
        res["tetrahedralize_seconds"] = time.perf_counter() - t0
        res["tets"] = tets.GetNumberOfCells()
        res["rss_after_tets_mb"] = rss_mb()
        tets.GetPointData().SetActiveScalars(spec["input"]["scalars"])
        mapper = getattr(vtkRenderingVolume, opts["class"])()
        mapper.SetInputData(tets)
        mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectScalarArray(spec["input"]["scalars"])
        if hasattr(mapper, "SetAutoAdjustSampleDistances"):
            mapper.SetAutoAdjustSampleDistances(0)
            mapper.SetImageSampleDistance(1.0)
    res["mapper_class"] = mapper.GetClassName()

    ctf, otf, unit = tf_from_preset(spec["tf"])
    prop = vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(unit)
    prop.ShadeOff()
    prop.SetInterpolationTypeToLinear()
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    ren = vtkRenderer()
    ren.SetBackground(0, 0, 0)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    win.SetSize(size, size)
    win.AddRenderer(ren)
    win.Render()  # the context, before the volume: not part of any frame
    res["rss_after_context_mb"] = rss_mb()
    res.update(gl_info(win))
    if kind == "phx":
        res["render_supported"] = bool(mapper.IsRenderSupported(win))
        if not res["render_supported"]:
            res["unsupported_reason"] = mapper.GetUnsupportedReason()
    ren.AddVolume(volume)

    cam = frame0_camera(ren, bounds)
    res["camera0"] = {"position": list(cam.GetPosition()), "focal_point": list(cam.GetFocalPoint()),
                      "view_up": list(cam.GetViewUp()), "view_angle": cam.GetViewAngle(),
                      "parallel": bool(cam.GetParallelProjection())}

    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.ShouldRerenderOff()
    grab.ReadFrontBufferOn()

    frames = spec["frames"]
    step = 360.0 / frames
    times, per_frame = [], []
    snap0 = cpu_snapshot()
    for k in range(frames):
        if k:
            cam.Azimuth(step)
        ren.ResetCameraClippingRange(bounds)
        t0 = time.perf_counter()
        win.Render()
        win.WaitForCompletion()
        times.append(time.perf_counter() - t0)
        if kind == "phx":
            per_frame.append(field_stats(mapper.GetLastRenderStatistics()))
        if k == 0:
            grab.Modified()
            grab.Update()
            im = grab.GetOutput()
            w, h, _ = im.GetDimensions()
            rgb = vtk_to_numpy(im.GetPointData().GetScalars()).reshape(h, w, -1)[::-1, :, :3]
            np.save(spec["screen_npy"], np.ascontiguousarray(rgb))
            res["screen_lit_fraction"] = float((rgb.max(axis=2) > 2).mean())
            if kind == "phx":
                fi = mapper.GetFloatImage()
                fw, fh, _ = fi.GetDimensions()
                rad = vtk_to_numpy(fi.GetPointData().GetArray("Radiance")).reshape(fh, fw, -1)[::-1]
                np.save(spec["float_npy"], np.ascontiguousarray(rad.astype(np.float32)))
    snap1 = cpu_snapshot()
    res["frames_cpu_seconds"] = snap1[1] - snap0[1]
    res["foreign_cpu_fraction"] = foreign_load(snap0, snap1)
    res["frame_seconds"] = times
    res["first_seconds"] = times[0]
    res["median_seconds"] = statistics.median(times[1:]) if frames > 1 else times[0]
    if per_frame:
        res["stats_frames"] = per_frame
        warm = per_frame[1:] if frames > 1 else per_frame
        med = {}
        for name in [p + "_seconds" for p in PHASES] + ["triangles", "fragments", "cells",
                                                         "culled_empty", "culled_frustum",
                                                         "tets_emitted", "fan_fallbacks",
                                                         "degenerate", "nonconvex"]:
            vals = [f[name] for f in warm if isinstance(f.get(name), float)]
            if vals:
                med[name] = statistics.median(vals)
        med["sort_mode"] = per_frame[0].get("sort_mode")
        res["stats_median"] = med
        res["stats_first"] = per_frame[0]
    res["loadavg_end"] = list(os.getloadavg())
    res["maxrss_mb"] = maxrss_mb()
    res["mapper_mb"] = res["maxrss_mb"] - res["rss_after_load_mb"]
    with open(spec["result"], "w") as f:
        json.dump(res, f, indent=1)
    return 0


# ----------------------------------------------------------------------------- parent


def write_png(path, rgb):
    """An 8-bit RGB array (rows top first) as a PNG, with zlib only."""
    import numpy as np

    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w = rgb.shape[:2]
    raw = b"".join(b"\x00" + rgb[j].tobytes() for j in range(h))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def to8(img):
    import numpy as np

    return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def git_describe():
    try:
        head = subprocess.run(["git", "-C", REPO, "rev-parse", "HEAD"], capture_output=True,
                              text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", REPO, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except OSError:
        return None


def shell_tf(vts, scalars, out):
    """A preset for gen:shell over its data range: the combustor preset's shape rescaled,
    with a unit distance of 1/16 of the bounding-box diagonal."""
    from vtkmodules.vtkIOXML import vtkXMLStructuredGridReader

    r = vtkXMLStructuredGridReader()
    r.SetFileName(vts)
    r.Update()
    g = r.GetOutput()
    if g is None or g.GetPointData().GetArray(scalars) is None:
        raise RuntimeError("no point array %s read from %s" % (scalars, vts))
    lo, hi = g.GetPointData().GetArray(scalars).GetRange()
    b = g.GetBounds()
    diag = math.sqrt((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2)
    s = lambda t: lo + t * (hi - lo)  # noqa: E731
    preset = [{
        "Name": "gen:shell density (bench_vtk_mappers)",
        "ColorSpace": "RGB",
        "RGBPoints": [s(0.0), 0.231, 0.298, 0.753, s(0.4), 0.865, 0.865, 0.865,
                      s(0.7), 0.95, 0.75, 0.25, s(1.0), 0.706, 0.016, 0.150],
        "Points": [s(0.0), 0.0, 0.5, 0.0, s(0.2), 0.05, 0.5, 0.0, s(0.6), 0.35, 0.5, 0.0,
                   s(1.0), 0.9, 0.5, 0.0],
        "ScalarOpacityUnitDistance": diag / 16.0,
    }]
    with open(out, "w") as f:
        json.dump(preset, f, indent=1)
    return [lo, hi], diag


def grid_specs(args, tmp):
    """name -> {input, tf, phx_input (args for phx render)} for the grids asked for."""
    d = args.data
    specs = {}
    for name in args.grids:
        if name == "combustor":
            xyz, q = os.path.join(d, "combustor", "combxyz.bin"), os.path.join(d, "combustor", "combq.bin")
            specs[name] = {"input": {"format": "plot3d", "xyz": xyz, "q": q, "scalars": "Density"},
                           "tf": os.path.join(REPO, "Testing", "Data", "combustor_density.tf.json"),
                           "phx_input": [xyz, "--q", q], "files": [xyz, q]}
        elif name == "lox-post":
            xyz, q = os.path.join(d, "lox-post", "postxyz.bin"), os.path.join(d, "lox-post", "postq.bin")
            specs[name] = {"input": {"format": "plot3d", "xyz": xyz, "q": q, "scalars": "StagnationEnergy"},
                           "tf": os.path.join(REPO, "Testing", "Data", "lox_energy.tf.json"),
                           "phx_input": [xyz, "--q", q], "files": [xyz, q]}
        elif name == "gen-shell":
            vts = os.path.join(tmp, "shell.vts")
            r = subprocess.run([args.phx, "export", args.shell, "-o", vts], capture_output=True, text=True)
            if r.returncode or not os.path.exists(vts):
                print("skip gen-shell: `phx export %s` failed: %s" % (args.shell, (r.stderr or r.stdout).strip()),
                      file=sys.stderr)
                continue
            tf = os.path.join(tmp, "shell.tf.json")
            rng, diag = shell_tf(vts, "density", tf)
            specs[name] = {"input": {"format": "vts", "file": vts, "scalars": "density"}, "tf": tf,
                           "phx_input": [vts], "files": [], "generator": args.shell,
                           "tf_range": rng, "tf_unit_distance": diag / 16.0}
        else:
            raise SystemExit("unknown grid %s (use %s)" % (name, ", ".join(GRIDS)))
        missing = [f for f in specs[name]["files"] if not os.path.exists(f)]
        if missing:
            print("skip %s: missing %s" % (name, ", ".join(missing)), file=sys.stderr)
            del specs[name]
    return specs


def run_worker(args, tmp, gname, g, mkey):
    base = os.path.join(tmp, "%s.%s" % (gname, mkey))
    spec = {"grid": gname, "mapper": mkey, "input": g["input"], "tf": g["tf"], "size": args.size,
            "frames": args.frames, "pythonpath": args.pythonpath, "result": base + ".json",
            "screen_npy": base + ".screen.npy", "float_npy": base + ".float.npy"}
    with open(base + ".spec.json", "w") as f:
        json.dump(spec, f)
    t0 = time.perf_counter()
    env = dict(os.environ)
    env["PYTHONPATH"] = args.pythonpath + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    try:
        r = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", base + ".spec.json"],
                           capture_output=True, text=True, timeout=args.timeout, env=env)
        rc, err = r.returncode, r.stderr
    except subprocess.TimeoutExpired as e:
        rc, err = "timeout", (e.stderr.decode() if isinstance(e.stderr, bytes) else (e.stderr or ""))
    wall = time.perf_counter() - t0
    if rc == 0 and os.path.exists(spec["result"]):
        with open(spec["result"]) as f:
            res = json.load(f)
    else:
        res = {"grid": gname, "mapper": mkey, "error": "worker exit %s" % rc}
    res["worker_wall_seconds"] = wall
    err_lines = [ln for ln in err.splitlines() if ln.strip()]
    if err_lines:
        res["stderr_tail"] = err_lines[-20:]
        res["stderr_errors"] = sum(1 for ln in err_lines if "ERROR" in ln)
        res["stderr_warnings"] = sum(1 for ln in err_lines if "Warning" in ln or "WARN" in ln)
    res["screen_npy"], res["float_npy"] = spec["screen_npy"], spec["float_npy"]
    return res


def run_reference(args, g, cam, out):
    fmt = lambda v: ",".join("%.17g" % x for x in v)  # noqa: E731
    cmd = ([args.phx, "render"] + g["phx_input"] +
           ["--quiet", "--model", "tf", "--method", "reference", "--scalars", g["input"]["scalars"],
            "--tf", g["tf"], "--position", fmt(cam["position"]), "--focal-point", fmt(cam["focal_point"]),
            "--view-up", fmt(cam["view_up"]), "--view-angle", "%.17g" % cam["view_angle"],
            "--size", "%dx%d" % (args.size, args.size), "--tf-tolerance", "%g" % args.tf_tolerance,
            "-o", out])
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode:
        raise RuntimeError("%s: %s" % (" ".join(cmd), r.stderr.strip()))
    info = json.loads(r.stdout)
    info["wall_seconds"] = wall
    info["command"] = cmd
    return info


def fmt_num(v, f):
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f % v


def markdown(report):
    lines = []
    m = report["machine"]
    lines.append("Benchmark: %dx%d, %d frames (camera Azimuth %.0f deg per frame), %s; %s, %d CPUs; %s" % (
        report["size"], report["size"], report["frames"], 360.0 / report["frames"],
        "warm-frame median", m.get("cpu"), m.get("cpus"), m.get("gl_renderer", "GL ?")))
    lines.append("")
    lines.append("| grid | mapper | median s/frame | first s | peak MB | mapper MB | RMSE (screen) | RMSE (float) "
                 "| speed-up vs vtkProjectedTetrahedraMapper |")
    lines.append("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in report["results"]:
        label = MAPPER_BY_KEY[r["mapper"]][1]
        if "error" in r:
            lines.append("| %s | %s | %s | | | | | | |" % (r["grid"], label, r["error"]))
            continue
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["grid"], label, fmt_num(r["median_seconds"], "%.4f"), fmt_num(r["first_seconds"], "%.3f"),
            fmt_num(r["maxrss_mb"], "%.0f"), fmt_num(r["mapper_mb"], "%.0f"),
            fmt_num(r.get("rmse_screen"), "%.4f"), fmt_num(r.get("rmse_float"), "%.4f"),
            fmt_num(r.get("speedup_vs_pt"), "%.2fx")))
    lines.append("")
    lines.append("One-off tetrahedralization for VTK's mappers (vtkDataSetTriangleFilter; not in their frame "
                 "times) and the CPU reference:")
    lines.append("")
    lines.append("| grid | hexahedra | tetrahedra | tetrahedralize s | reference s (phx, %d thr) | reference mean radiance |"
                 % report["machine"]["cpus"])
    lines.append("| --- | ---: | ---: | ---: | ---: | ---: |")
    for gname, gi in report["grids"].items():
        lines.append("| %s | %s | %s | %s | %s | %s |" % (
            gname, gi.get("cells", "?"), gi.get("tets", "n/a"), fmt_num(gi.get("tetrahedralize_seconds"), "%.3f"),
            fmt_num(gi.get("reference", {}).get("seconds"), "%.1f"), fmt_num(gi.get("reference_mean"), "%.4f")))
    lines.append("")
    lines.append("Where our time goes (median over warm frames of GetLastRenderStatistics(), seconds):")
    lines.append("")
    lines.append("| grid | mode | " + " | ".join(PHASES) + " | Render() | sort | triangles | fragments |")
    lines.append("| --- | --- | " + " | ".join("---:" for _ in PHASES) + " | ---: | --- | ---: | ---: |")
    for r in report["results"]:
        s = r.get("stats_median")
        if not s:
            continue
        lines.append("| %s | %s | %s | %.4f | %s | %.0f | %.0f |" % (
            r["grid"], r["mapper"], " | ".join(fmt_num(s.get(p + "_seconds"), "%.4f") for p in PHASES),
            r["median_seconds"], s.get("sort_mode"), s.get("triangles", float("nan")),
            s.get("fragments", float("nan"))))
    busy = [r for r in report["results"] if r.get("foreign_cpu_fraction", 0) > 0.1]
    if busy:
        lines.append("")
        lines.append("Warning: other processes used the CPUs during the frames of " + ", ".join(
            "%s/%s (%.0f%%)" % (r["grid"], r["mapper"], 100 * r["foreign_cpu_fraction"]) for r in busy) +
            "; their times are inflated.")
    lines.append("")
    lines.append("Total benchmark runtime: %.0f s" % report["total_seconds"])
    return "\n".join(lines) + "\n"


def plot(report, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    markers = {"combustor": "o", "lox-post": "s", "gen-shell": "^"}
    colors = {m[0]: "C%d" % i for i, m in enumerate(MAPPERS)}
    seen = set()
    for r in report["results"]:
        if "error" in r or r.get("rmse_screen") is None:
            continue
        lab = MAPPER_BY_KEY[r["mapper"]][1] if r["mapper"] not in seen else None
        seen.add(r["mapper"])
        ax.loglog(r["median_seconds"], max(r["rmse_screen"], 1e-5), markers.get(r["grid"], "x"),
                  color=colors[r["mapper"]], label=lab, markersize=8)
    for g, mk in markers.items():
        if g in report["grids"]:
            ax.plot([], [], mk, color="gray", label=g)
    ax.set_xlabel("median seconds per frame (%dx%d)" % (report["size"], report["size"]))
    ax.set_ylabel("RMSE vs CPU reference (screen, 8-bit RGB)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("VTK volume mappers on curvilinear grids")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def montage(images, path, title):
    """All frame-0 images of one grid side by side, labelled (needs matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(images)
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 3.8 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (lab, img) in zip(axes.flat, images):
        ax.imshow(img)
        ax.set_title(lab, fontsize=8)
    fig.suptitle(title)
    fig.tight_layout(h_pad=2.0)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--size", type=int, default=512, help="window width and height (512)")
    ap.add_argument("--frames", type=int, default=10, help="frames per (mapper, grid) (10)")
    ap.add_argument("--mappers", default=",".join(m[0] for m in MAPPERS),
                    help="comma-separated subset of: " + ", ".join(m[0] for m in MAPPERS))
    ap.add_argument("--grids", default=",".join(GRIDS), help="comma-separated subset of: " + ", ".join(GRIDS))
    ap.add_argument("--build", default=os.path.join(REPO, "build"), help="the build tree (REPO/build)")
    ap.add_argument("--phx", help="the phx tool (BUILD/bin/phx)")
    ap.add_argument("--pythonpath", help="where projected_hexahedra is (BUILD/lib/python3/dist-packages)")
    ap.add_argument("--data", default=os.environ.get("PHX_DATA_DIR", os.path.join(REPO, "..", "shared", "data")),
                    help="the test data (PHX_DATA_DIR or REPO/../shared/data)")
    ap.add_argument("--shell", default="gen:shell", help="the generator spec of the shell grid (gen:shell)")
    ap.add_argument("--tf-tolerance", type=float, default=1e-4, help="reference: phx --tf-tolerance (1e-4)")
    ap.add_argument("--timeout", type=float, default=3600, help="seconds per worker (3600)")
    ap.add_argument("--json", help="write every number here")
    ap.add_argument("--markdown", help="also write the markdown tables here")
    ap.add_argument("--images", help="write frame-0 PNGs of every mapper and the reference here")
    ap.add_argument("--plot", help="a PNG plot of time vs RMSE (log-log)")
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args.worker)

    t_start = time.perf_counter()
    import numpy as np

    args.phx = args.phx or os.path.join(args.build, "bin", "phx")
    args.pythonpath = args.pythonpath or os.path.join(args.build, "lib", "python3", "dist-packages")
    args.mappers = [m for m in args.mappers.split(",") if m]
    args.grids = [g for g in args.grids.split(",") if g]
    for m in args.mappers:
        if m not in MAPPER_BY_KEY:
            raise SystemExit("unknown mapper %s (use %s)" % (m, ", ".join(MAPPER_BY_KEY)))
    if args.frames < 1 or args.size < 16:
        raise SystemExit("--frames >= 1 and --size >= 16, please")
    if not os.environ.get("DISPLAY"):
        print("warning: no DISPLAY; run under xvfb-run -a", file=sys.stderr)
    if args.images:
        os.makedirs(args.images, exist_ok=True)

    report = {"size": args.size, "frames": args.frames, "view_angle": VIEW_ANGLE,
              "camera": "ResetCamera on the grid bounds from azimuth %g, elevation %g deg, view-up +z; "
                        "then Azimuth(360/frames) per frame" % (AZIMUTH0, ELEVATION0),
              "frame_time": "wall clock of renderWindow.Render() + WaitForCompletion(); first = frame 0, "
                            "median over frames 1..N-1",
              "rmse": "sqrt(mean over pixels and RGB); screen: 8-bit/255 vs reference clamped to [0,1]; "
                      "float: GetFloatImage Radiance vs reference",
              "machine": {"cpus": os.cpu_count(), "cpu": cpu_model(), "platform": platform.platform(),
                          "python": sys.version.split()[0], "git": git_describe(), "phx": args.phx,
                          "loadavg_start": list(os.getloadavg())},
              "command": " ".join([sys.executable] + sys.argv),
              "grids": {}, "results": []}
    try:
        import vtkmodules

        from vtkmodules.vtkCommonCore import vtkVersion
        report["machine"]["vtk"] = vtkVersion.GetVTKVersionFull()
        report["machine"]["vtkmodules"] = os.path.dirname(vtkmodules.__file__)
    except Exception:  # noqa: BLE001
        pass

    tmp = tempfile.mkdtemp(prefix="bench_vtk_")
    try:
        specs = grid_specs(args, tmp)
        for gname, g in specs.items():
            gi = report["grids"].setdefault(gname, {})
            gi.update({k: g[k] for k in ("tf", "generator", "tf_range", "tf_unit_distance") if k in g})
            gi["input"] = g["input"]
            results = []
            for mkey in args.mappers:
                print("%s / %s ..." % (gname, mkey), end=" ", flush=True, file=sys.stderr)
                res = run_worker(args, tmp, gname, g, mkey)
                print("%s" % (res.get("error") or "median %.4f s, first %.3f s, peak %.0f MB (%.0f s)" % (
                    res["median_seconds"], res["first_seconds"], res["maxrss_mb"], res["worker_wall_seconds"])),
                    file=sys.stderr)
                if "error" in res and res.get("stderr_tail"):
                    print("    " + "\n    ".join(res["stderr_tail"][-8:]), file=sys.stderr)
                results.append(res)
            ok = [r for r in results if "error" not in r]
            if not ok:
                report["results"] += results
                continue
            gi["cells"] = ok[0]["cells"]
            gi["points"] = ok[0]["points"]
            gi["bounds"] = ok[0]["bounds"]
            gi["scalar_range"] = ok[0]["scalar_range"]
            for r in ok:
                if "tets" in r:
                    gi["tets"] = r["tets"]
                    gi.setdefault("tetrahedralize_seconds_all", []).append(r["tetrahedralize_seconds"])
            if "tetrahedralize_seconds_all" in gi:
                gi["tetrahedralize_seconds"] = statistics.median(gi["tetrahedralize_seconds_all"])
            cam = ok[0]["camera0"]
            gi["camera0"] = cam
            for r in ok:  # every worker must have had the same frame-0 camera
                d = max(abs(a - b) for k in ("position", "focal_point", "view_up")
                        for a, b in zip(r["camera0"][k], cam[k]))
                if d > 1e-9 or r["camera0"]["view_angle"] != cam["view_angle"]:
                    r["camera_mismatch"] = d
            print("%s / reference ..." % gname, end=" ", flush=True, file=sys.stderr)
            ref_path = os.path.join(tmp, gname + ".ref.npy")
            gi["reference"] = run_reference(args, g, cam, ref_path)
            print("%.1f s" % gi["reference"]["seconds"], file=sys.stderr)
            ref = np.load(ref_path).astype(np.float64)[:, :, :3]
            refc = np.clip(ref, 0.0, 1.0)
            gi["reference_mean"] = float(ref.mean())
            gi["reference_max"] = float(ref.max())
            gi["reference_lit_fraction"] = float((ref.max(axis=2) > 2.0 / 255).mean())
            imgs = [("CPU reference (phx)", to8(ref))]
            for r in ok:
                scr = np.load(r["screen_npy"]).astype(np.float64) / 255.0
                if scr.shape != refc.shape:
                    r["rmse_error"] = "screen %s vs reference %s" % (scr.shape, refc.shape)
                    continue
                r["rmse_screen"] = float(np.sqrt(((scr - refc) ** 2).mean()))
                r["max_abs_screen"] = float(np.abs(scr - refc).max())
                r["mean_screen"] = float(scr.mean())
                imgs.append((MAPPER_BY_KEY[r["mapper"]][1], (scr * 255 + 0.5).astype(np.uint8)))
                if os.path.exists(r["float_npy"]):
                    fl = np.load(r["float_npy"]).astype(np.float64)[:, :, :3]
                    r["rmse_float"] = float(np.sqrt(((fl - ref) ** 2).mean()))
                    r["max_abs_float"] = float(np.abs(fl - ref).max())
                    r["mean_float"] = float(fl.mean())
                    # how the on-screen image relates to the float one (display path check)
                    r["rmse_screen_vs_float"] = float(np.sqrt(((scr - np.clip(fl, 0, 1)) ** 2).mean()))
                    if args.images:
                        write_png(os.path.join(args.images, "%s.%s.float.png" % (gname, r["mapper"])), to8(fl))
            pt = [r for r in ok if r["mapper"] == "vtk-pt"]
            for r in ok:
                if pt:
                    r["speedup_vs_pt"] = pt[0]["median_seconds"] / r["median_seconds"]
            if args.images:
                write_png(os.path.join(args.images, "%s.reference.png" % gname), to8(ref))
                for r in ok:
                    shutil.copyfile(r["screen_npy"], os.path.join(args.images, "%s.%s.screen.npy" % (gname, r["mapper"])))
                    write_png(os.path.join(args.images, "%s.%s.png" % (gname, r["mapper"])), np.load(r["screen_npy"]))
                try:
                    montage(imgs, os.path.join(args.images, "%s.montage.png" % gname),
                            "%s, frame 0, %dx%d" % (gname, args.size, args.size))
                except ImportError:
                    pass
            report["results"] += results
        for r in report["results"]:
            for k in ("screen_npy", "float_npy"):
                r.pop(k, None)
            if "gl_renderer" in r and "gl_renderer" not in report["machine"]:
                for k in ("gl_vendor", "gl_renderer", "gl_version"):
                    if k in r:
                        report["machine"][k] = r[k]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    report["total_seconds"] = time.perf_counter() - t_start
    report["machine"]["loadavg_end"] = list(os.getloadavg())
    md = markdown(report)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(md)
    if args.plot:
        plot(report, args.plot)
    print(md, flush=True)
    return 1 if any("error" in r for r in report["results"]) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
