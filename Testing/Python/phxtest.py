"""phxtest: what the Python tests share (the mapper's, the plugin's).

check() records a failure and prints it; camera_args() turns a camera into phx options;
float_image() reads a mapper's float image as phx writes images; write_preset() writes the colour and opacity nodes as a ParaView preset for `phx render
--tf`; run_phx() runs the tool and parses its JSON; reference() renders with phx to a
.npy and loads it; compare() measures two float images; compare_png() measures a
screenshot against its baseline. Exit codes: 0 pass, 1 fail, 125 skip.
"""
import json
import os
import shutil
import subprocess
import tempfile

import numpy as np

SKIP = 125
failures = []


def check(ok, what):
    print("%s: %s" % ("ok" if ok else "FAIL", what), flush=True)
    if not ok:
        failures.append(what)
    return ok


def exit_code():
    if failures:
        print("%d check(s) failed:\n  %s" % (len(failures), "\n  ".join(failures)))
        return 1
    return 0


def _vec(v):
    return ",".join(repr(float(x)) for x in v)  # full precision


def camera_args(position, focal_point, view_up, view_angle=30.0, parallel_scale=None,
                size=None):
    """phx render's camera options; parallel_scale set means a parallel projection."""
    args = ["--position", _vec(position), "--focal-point", _vec(focal_point),
            "--view-up", _vec(view_up)]
    if parallel_scale is not None:
        args += ["--parallel-scale", repr(float(parallel_scale))]
    else:
        args += ["--view-angle", repr(float(view_angle))]
    if size is not None:
        args += ["--size", "%dx%d" % tuple(size)]
    return args


def vtk_camera_args(cam, size=None):
    return camera_args(cam.GetPosition(), cam.GetFocalPoint(), cam.GetViewUp(),
                       cam.GetViewAngle(),
                       cam.GetParallelScale() if cam.GetParallelProjection() else None, size)


def write_preset(path, color_nodes, opacity_nodes, unit_distance, name="phxtest"):
    """color_nodes: (x, r, g, b); opacity_nodes: (x, alpha), midpoint 0.5, sharpness 0."""
    preset = [{
        "Name": name,
        "ColorSpace": "RGB",
        "RGBPoints": [float(v) for node in color_nodes for v in node],
        "Points": [float(v) for x, a in opacity_nodes for v in (x, a, 0.5, 0.0)],
        "ScalarOpacityUnitDistance": float(unit_distance),
    }]
    with open(path, "w") as f:
        json.dump(preset, f, indent=1)


def run_phx(phx, args):
    r = subprocess.run([phx] + args, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("%s %s: exit %d: %s" % (phx, " ".join(args), r.returncode,
                                                   r.stderr.strip()))
    return json.loads(r.stdout) if r.stdout.strip().startswith("{") else {}


def reference(phx, input_path, args, method="reference"):
    """`phx render INPUT ARGS --method METHOD` as a float64 array (H, W[, bands]),
    row 0 at the top."""
    tmp = tempfile.mkdtemp(prefix="phxtest-")
    try:
        out = os.path.join(tmp, "ref.npy")
        run_phx(phx, ["render", input_path, "--method", method, "--quiet", "-o", out] + args)
        return np.load(out).astype(np.float64)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def compare(got, ref):
    """(RMSE, max abs error) over every pixel and band; None when the shapes differ (a
    single band may be (H, W) or (H, W, 1))."""
    if got is None or ref is None:
        return None
    squeeze = lambda a: a[..., 0] if a.ndim == 3 and a.shape[2] == 1 else a  # noqa: E731
    got, ref = squeeze(np.asarray(got)), squeeze(np.asarray(ref))
    if got.shape != ref.shape:
        print("shapes differ: %s and %s" % (got.shape, ref.shape))
        return None
    d = np.asarray(got, np.float64) - np.asarray(ref, np.float64)
    return float(np.sqrt((d ** 2).mean())), float(np.abs(d).max())


def float_image(mapper, name, size):
    """The mapper's GetFloatImage() array NAME as float64 (H, W) for one component or
    (H, W, C), row 0 at the top as phx writes; None (and what there is, printed) when the
    array is missing or the image is not SIZE (width, height)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    img = mapper.GetFloatImage()
    w, h, _ = img.GetDimensions()
    arr = img.GetPointData().GetArray(name)
    if arr is None or (w, h) != tuple(size):
        pd = img.GetPointData()
        print("float image: %dx%d, arrays %s" % (
            w, h, [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())]))
        return None
    a = vtk_to_numpy(arr).astype(np.float64).reshape(h, w, -1)[::-1]
    return a[..., 0] if a.shape[2] == 1 else a


def read_png(path):
    """An 8-bit PNG as a (H, W, C) uint8 array, row 0 at the top (VTK's reader)."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars())
    return a.reshape(h, w, -1)[::-1]


def compare_png(shot, baseline, max_rmse=2.0, max_bad_fraction=0.002, bad_level=16):
    """A screenshot against its baseline (8-bit levels): RMSE at most max_rmse levels, and
    at most max_bad_fraction of the pixels off by more than bad_level. A missing
    baseline fails, and the screenshot is left next to the test's output to review."""
    if not os.path.isfile(baseline):
        return check(False, "baseline %s exists (candidate: %s)" % (baseline, shot))
    a, b = read_png(shot)[..., :3].astype(np.float64), read_png(baseline)[..., :3].astype(np.float64)
    if not check(a.shape == b.shape, "screenshot %s has the baseline's size %s" % (
            a.shape, b.shape)):
        return False
    d = np.abs(a - b)
    rmse = float(np.sqrt((d ** 2).mean()))
    bad = float((d.max(axis=2) > bad_level).mean())
    return check(rmse <= max_rmse and bad <= max_bad_fraction,
                 "screenshot vs %s: RMSE %.3f levels (<= %.1f), %.4f%% pixels off by > %d "
                 "(<= %.2f%%)" % (os.path.basename(baseline), rmse, max_rmse, 100 * bad,
                                  bad_level, 100 * max_bad_fraction))
