"""phx_bench.py - what the speed-and-accuracy benchmarks share (bench_methods.py,
bench_trade.py): the camera orbit, one `phx render` of the optical depth by any method,
and its error against the CPU reference with triangle faces.

The error convention: RMSE and max of |image - reference| over the pixels the reference
covers (optical depth > 0), relative to the reference's mean optical depth there.
"""
import json
import math
import subprocess

import numpy as np


def reset_camera(phx, inp):
    """The camera `phx` derives from the grid's bounds (vtkRenderer::ResetCamera's)."""
    r = subprocess.run([phx, "stats", inp, "--threads", "1"], capture_output=True, text=True)
    if r.returncode:
        raise SystemExit("phx stats %s: %s" % (inp, r.stderr.strip()))
    return json.loads(r.stdout)["camera"]


def orbit(c0, k, frames):
    """Camera k of `frames` turning about the grid's centre: azimuth steps of 360/frames
    degrees, 20 degrees elevation, at the reset camera's distance, y up."""
    fp = np.array(c0["focal_point"], dtype=np.float64)
    dist = np.linalg.norm(np.array(c0["position"]) - fp)
    az, el = 2 * math.pi * k / frames, math.radians(20)
    pos = fp + dist * np.array([math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)])
    return {"position": pos.tolist(), "focal_point": fp.tolist(), "view_up": [0.0, 1.0, 0.0], "view_angle": 30.0}


def render(phx, inp, method, cam, size, out, repeat=3):
    """One `phx render` of the optical depth (absorption only, kappa = 1 for files, the
    generator's kappa for gen:) at size x size. method: reference (triangle faces),
    reference-bilinear, hex, exact, tets or auto:T. Returns (seconds, JSON, image): the
    reference's ray-casting time, or a GPU method's classify + upload + draw + read back
    of its warm frames (the medians of frames 2..repeat, without the process start,
    file reading, context creation or first-frame allocations)."""
    args = [phx, "render", inp, "--quiet", "--model", "xray", "--quantity", "optical-depth", "--size",
            "%dx%d" % (size, size), "-o", out,
            "--position", ",".join("%.17g" % v for v in cam["position"]),
            "--focal-point", ",".join("%.17g" % v for v in cam["focal_point"]),
            "--view-up", ",".join("%.17g" % v for v in cam["view_up"]),
            "--view-angle", "%.17g" % cam.get("view_angle", 30.0)]
    if method.startswith("reference"):
        args += ["--method", "reference", "--face-model",
                 "bilinear" if method.endswith("bilinear") else "triangles"]
    elif method.startswith("auto:"):
        args += ["--method", "auto", "--tolerance", method[5:], "--repeat", str(repeat)]
    else:
        args += ["--method", method, "--repeat", str(repeat)]
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit("%s: %s" % (" ".join(args), r.stderr.strip()))
    info = json.loads(r.stdout)
    if method.startswith("reference"):
        t = info["seconds"]
    else:
        t = info["classify_seconds"] + info["upload_seconds"] + info["draw_seconds"] + info["read_seconds"]
    return t, info, np.load(out)[:, :, 0].astype(np.float64)


def errors(img, ref):
    """(RMSE, max error) of img against ref, relative to ref's mean over its covered pixels
    (the RMSE over those pixels; the max over all, so that stray coverage counts)."""
    mask = ref > 0
    scale = ref[mask].mean() if mask.any() else 1.0
    d = np.abs(np.asarray(img, dtype=np.float64) - ref)
    rmse = math.sqrt((d[mask] ** 2).mean()) / scale if mask.any() else 0.0
    return rmse, float(d.max()) / scale
