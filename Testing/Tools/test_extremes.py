#!/usr/bin/python3
"""test_extremes.py PHX [--only REGEX] [--methods M,M] [--json OUT] [--keep DIR] [--list]

Analytic scenes at the numerical extremes of real CFD and radiography grids (far from the
origin, tiny, boundary-layer aspect ratios, slivers, the camera inside the grid, degenerate
eyes, extreme views, opaque media, a million cells), rendered by every method of
`phx render --model xray --quantity optical-depth` and compared with the analytic optical
depth: each grid is a lattice of planar cells filling a box (a parallelepiped), with uniform
kappa, so a pixel's optical depth is kappa times the chord of its ray inside the box for
t >= 0. The chord is computed here in double with numpy (slab method, in the box's own
affine coordinates), from the pixel rays phx_raycast_pixel_ray defines (phx_ref.h), and
never from phx's output.

Per scene and method it measures err = the 99.9th percentile of |image - analytic| over the
pixels, divided by the analytic maximum, the NaN and Inf pixels, an all-zero image, the
exit status and whatever phx wrote on stderr under --quiet (a warning). It prints a markdown
table (scene by method) and, with --json, writes every number. It exits 1 when a result
breaks its bound: TOLERANCE per method, or the scene's entry in LIMITS (part 3), the
measured state of a (scene, method) pair known not to meet TOLERANCE today; a limit can
only be tightened as fixes land, and the report says which ones could be.

Layout: part 1 the scenes, part 2 the pixel rays and the analytic chord, part 3 the bounds,
part 4 running phx and checking.
"""
import argparse, json, math, os, re, shutil, subprocess, sys, tempfile, time
import numpy as np

METHODS = ("reference", "hex", "exact", "tets")

# ===================================================================== part 1: scenes
#
# A scene is a box geometry, kappa, a camera (vtkCamera's position, focal point and view-up,
# with a parallel scale or a view angle) and an image size. The box is origin + E @ f for f in
# [0, 1]^3, E's columns the box's three edges; the lattice's planes sit at the fractions
# fi, fj, fk along them (uniform unless graded), so every cell is a planar parallelepiped
# and the grid fills the box exactly.

DIR = np.array([0.31, 0.42, 1.0]) / np.linalg.norm([0.31, 0.42, 1.0])  # generic: no ties


def tag(x):
    """1e4, 1e-6: a power of ten as scene names write it."""
    m, e = ("%.0e" % x).split("e")
    return "%se%d" % (m, int(e))


def rotation(axis, angle):
    """Rodrigues' rotation matrix about axis by angle (radians)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


ROT = rotation((1, 2, 3), 0.7)


def graded(n, first):
    """n + 1 plane fractions in [0, 1] whose first cell is `first` thick and the rest grow
    geometrically (a boundary layer's wall-normal spacing)."""
    lo, hi = 1.0, 2.0
    while (first * (hi ** n - 1) / (hi - 1)) < 1:
        hi *= 2
    for _ in range(200):  # bisect the growth ratio so that the cells add up to 1
        r = 0.5 * (lo + hi)
        lo, hi = (r, hi) if first * (r ** n - 1) / (r - 1) < 1 else (lo, r)
    f = np.concatenate([[0.0], np.cumsum(first * r ** np.arange(n))])
    return f / f[-1]


def box(size=(1.0, 1.0, 1.0), n=(4, 4, 4), offset=(0.0, 0.0, 0.0), rot=None, fk=None):
    e = np.diag(np.asarray(size, float))
    if rot is not None:
        e = rot @ e
    fr = [np.linspace(0.0, 1.0, c + 1) for c in n]
    if fk is not None:
        fr[2] = fk
    return {"origin": np.asarray(offset, float), "edges": e, "fractions": fr}


def centre(g):
    return g["origin"] + g["edges"] @ np.full(3, 0.5)


def radius(g):
    return 0.5 * np.linalg.norm(g["edges"] @ np.ones(3))


def framed(g, parallel, direction=DIR, dist=3.0, margin=1.1, up=(0.0, 1.0, 0.0)):
    """A camera dist bounding radii from the box's centre along direction, framing the box."""
    c, r = centre(g), radius(g)
    cam = {"position": c + dist * r * np.asarray(direction), "focal": c, "up": np.asarray(up, float)}
    if parallel:
        cam["parallel_scale"] = margin * r
    else:
        cam["view_angle"] = 2 * math.degrees(math.atan(margin / math.sqrt(dist * dist - 1)))
    return cam


def looking(position, focal, parallel_scale=None, view_angle=None, up=(0.0, 1.0, 0.0)):
    cam = {"position": np.asarray(position, float), "focal": np.asarray(focal, float),
           "up": np.asarray(up, float)}
    if parallel_scale is not None:
        cam["parallel_scale"] = parallel_scale
    else:
        cam["view_angle"] = view_angle
    return cam


def scene(name, g, cam, kappa=1.0, size=(96, 96), methods=METHODS, slow=False, what=""):
    """methods: the ones this scene runs (--methods narrows them further)."""
    return {"name": name, "geometry": g, "camera": cam, "kappa": kappa, "size": size,
            "methods": methods, "slow": slow, "what": what}


def scenes():
    out = []
    both = (("persp", False), ("par", True))
    # Far from the origin: fp32 keeps 7 digits, so world coordinates at 1e7 leave nothing of
    # a unit cell (DESIGN.md: subtract a local origin in double first).
    for off in (1e4, 1e6, 1e7, 1e8):
        g = box(offset=(off, 0.5 * off, -0.25 * off))
        for kind, par in both:
            out.append(scene("far-%s-%s" % (tag(off), kind), g, framed(g, par),
                             what="unit box of 4^3 cells at %g" % off))
    g = box(offset=(1e6, 0.5e6, -0.25e6), rot=ROT)
    out.append(scene("far-1e6-rot-persp", g, framed(g, False), what="rotated unit box at 1e6"))
    for off in (1e2, 1e4):
        g = box(size=(1e-3,) * 3, offset=(off, -off, 0.5 * off), rot=ROT)
        for kind, par in both:
            out.append(scene("far-mm-%s-%s" % (tag(off), kind), g, framed(g, par),
                             what="rotated 1e-3 box at %g" % off))
    # Small geometry: absolute tolerances break first (1e-15 is below any fixed epsilon).
    for s in (1e-11, 1e-15, 1e-18):
        g = box(size=(s,) * 3, offset=(0.3 * s, -0.2 * s, 0.1 * s), rot=ROT)
        for kind, par in both:
            out.append(scene("small-%s-%s" % (tag(s), kind), g, framed(g, par),
                             what="rotated box of size %g" % s))
    # Boundary-layer aspect: 4^3 cells 1e6 times longer than thick, rays crossing the thin
    # direction at about 60 degrees from its normal.
    across = np.array([0.75, 0.35, 0.45]) / np.linalg.norm([0.75, 0.35, 0.45])
    g = box(size=(1.0, 1.0, 1e-6))
    for kind, par in both:
        out.append(scene("aspect-1e6-%s" % kind, g, framed(g, par, direction=across),
                         what="1 x 1 x 1e-6 slab of 4^3 cells, oblique"))
    g = box(size=(1.0, 1.0, 1e-6), rot=ROT)
    out.append(scene("aspect-1e6-rot-persp", g, framed(g, False, direction=across),
                     what="the same slab rotated"))
    # A graded boundary layer inside a unit box: first cell 1e-6 thick, the rest growing.
    g = box(n=(4, 4, 12), fk=graded(12, 1e-6))
    for kind, par in both:
        out.append(scene("bl-graded-1e-6-%s" % kind, g, framed(g, par),
                         what="unit box, k spacing graded from 1e-6"))
    # Slivers: one layer of cells t thick, kappa 1/t (optical depth of order 1).
    for t in (1e-6, 1e-9):
        g = box(size=(1.0, 1.0, t), n=(4, 4, 1))
        for kind, par in both:
            out.append(scene("sliver-%s-%s" % (tag(t), kind), g, framed(g, par, direction=across),
                             kappa=1.0 / t, what="4x4x1 cells %g thick, kappa 1/%g" % (t, t)))
    # The camera inside the grid (unit box, 4^3 cells: planes at multiples of 0.25).
    g = box()
    out.append(scene("inside-eye-persp", g, looking((0.4, 0.55, 0.3), (1.0, 0.8, 0.9), view_angle=60),
                     what="eye inside a cell"))
    out.append(scene("inside-plane-par", g, looking((0.5, 0.45, 0.37), (0.7, 0.55, 1.37),
                                                    parallel_scale=0.8),
                     what="camera plane through the grid"))
    out.append(scene("eye-on-vertex-persp", g, looking((0.5, 0.5, 0.5), (1.0, 0.8, 0.9), view_angle=60),
                     what="eye on a grid vertex"))
    out.append(scene("eye-on-edge-persp", g, looking((0.5, 0.5, 0.4), (1.0, 0.8, 0.9), view_angle=60),
                     what="eye on a grid edge"))
    out.append(scene("eye-on-face-persp", g, looking((0.5, 0.4, 0.3), (1.0, 0.8, 0.9), view_angle=60),
                     what="eye on a grid face"))
    # Extreme views: a 1e-3 degree telescope from 10 away on the corner nearest the eye
    # (three faces meet in the image) and on a silhouette corner,
    # and a parallel view 2000 units high, where the box is smaller than a pixel (9x9, so
    # the centre ray hits it and the 99.9th percentile is nearly the maximum).
    for where, corner in (("near", (1.0, 1.0, 1.0)), ("silhouette", (1.0, 0.0, 1.0))):
        c = np.array(corner)
        out.append(scene("narrow-1e-3deg-%s-persp" % where, g, looking(c + 10 * DIR, c, view_angle=1e-3),
                         what="view angle 1e-3 degrees on the %s corner" % where))
    out.append(scene("subpixel-par", g, looking(centre(g) + 3 * DIR, centre(g), parallel_scale=1e3),
                     size=(9, 9), what="parallel scale 1e3: the box is below a pixel"))
    # Opaque medium.
    out.append(scene("opaque-1e4-persp", g, framed(g, False), kappa=1e4, what="kappa 1e4"))
    # A million cells: about a pixel each at 64x64, so fp32 sums of ~170 segments a ray.
    # Tets take 40 s here (5 million of them on llvmpipe) and exact 18 s: left out.
    g = box(n=(100, 100, 100))
    out.append(scene("cells-1e6-persp", g, framed(g, False), size=(64, 64),
                     methods=("reference", "hex"), slow=True, what="100^3 cells"))
    # Combinations.
    g = box(size=(1.0, 1.0, 1e-4), offset=(1e6, 0.5e6, -0.25e6), rot=ROT)
    for kind, par in both:
        out.append(scene("far-1e6-aspect-1e4-%s" % kind, g, framed(g, par, direction=across),
                         what="rotated 1 x 1 x 1e-4 slab at 1e6"))
    g = box(size=(1.0, 1.0, 1e-6), n=(4, 4, 1), offset=(1e4, 1e4, 1e4))
    out.append(scene("far-1e4-sliver-1e-6-persp", g, framed(g, False, direction=across), kappa=1e6,
                     what="1e-6 sliver at 1e4, kappa 1e6"))
    g = box(size=(1.0, 1.0, 1e-6))
    out.append(scene("inside-aspect-1e6-persp", g,
                     looking((0.37, 0.41, 0.3e-6), (1.0, 0.9, 0.6e-6), view_angle=60), kappa=1e6,
                     what="eye inside a 1e-6 slab, looking along it"))
    return out


# ======================================================= part 2: rays and the analytic chord

def view_basis(cam):
    """phx_view_init (Module/core/view.c): forward, right = forward x up, up = right x forward."""
    f = cam["focal"] - cam["position"]
    f = f / np.linalg.norm(f)
    r = np.cross(f, cam["up"])
    r = r / np.linalg.norm(r)
    u = np.cross(r, f)
    return f, r, u / np.linalg.norm(u)


def pixel_rays(cam, width, height, rel_to):
    """phx_raycast_pixel_ray for every pixel (row 0 at the top, as the .npy stores it):
    origins relative to rel_to (so no digits are lost far from the origin) and directions,
    both (height, width, 3)."""
    f, r, u = view_basis(cam)
    i = np.arange(width)[None, :, None]
    j = np.arange(height)[:, None, None]
    sx = (2.0 * i + 1.0 - width) / height
    sy = (height - 2.0 * j - 1.0) / height
    eye = cam["position"] - rel_to
    if "parallel_scale" in cam:
        s = cam["parallel_scale"]
        o = eye + s * (sx * r + sy * u)
        d = np.broadcast_to(f, o.shape)
    else:
        s = math.tan(cam["view_angle"] * 0.5 * math.pi / 180.0)
        d = f + s * (sx * r + sy * u)
        d = d / np.linalg.norm(d, axis=2, keepdims=True)
        o = np.broadcast_to(eye, d.shape)
    return o, d


def analytic(sc):
    """kappa times the length of each pixel ray inside the box for t >= 0 (slab method in
    the box's affine coordinates, where the box is [0, 1]^3)."""
    g, (w, h) = sc["geometry"], sc["size"]
    o, d = pixel_rays(sc["camera"], w, h, g["origin"])
    inv = np.linalg.inv(g["edges"])
    uo, ud = o @ inv.T, d @ inv.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (0.0 - uo) / ud, (1.0 - uo) / ud
        near, far = np.minimum(t0, t1), np.maximum(t0, t1)
    parallel_to = ud == 0  # such a ray is inside the slab everywhere or nowhere
    inside = (uo >= 0) & (uo <= 1)
    near = np.where(parallel_to, np.where(inside, -np.inf, np.inf), near)
    far = np.where(parallel_to, np.where(inside, np.inf, -np.inf), far)
    tn = np.maximum(near.max(axis=2), 0.0)
    tf = far.min(axis=2)
    return sc["kappa"] * np.maximum(tf - tn, 0.0) * np.linalg.norm(d, axis=2)


# ================================================================= part 3: the bounds

TOLERANCE = {"reference": 1e-4, "exact": 1e-4, "hex": 1e-4, "tets": 5e-4}

# A LIMITS entry passes a result measured to be worse than TOLERANCE today at no more than
# LIMIT_SLACK times its measured err (Mesa versions round differently), with its NaN/Inf
# count, an empty image or a failed run as measured. Tighten or delete an entry when a fix
# lands; the report lists entries the results already beat.
LIMIT_SLACK = 1.25


def limit(err=None, nonfinite=0, empty=False, fails=False, warned=False, why=""):
    """warned: the frame must say so at run time (the JSON's "warning", which phx prints on
    stderr without --quiet): a limit nobody is told of is a silent wrong image."""
    return {"err": err, "nonfinite": nonfinite, "empty": empty, "fails": fails,
            "warned": warned, "why": why}


LIMITS = {
    # Measured after the local-frame GPU path (OSMesa llvmpipe, Mesa 22.3.6): what still
    # misses TOLERANCE, and why (docs/accuracy.md, "At the extremes").
    ('narrow-1e-3deg-silhouette-persp', 'exact'): limit(0.0073, warned=True, why='exact: a 1e-3 degree view over 96 pixels; fp32 places the rays relative to each cell to 2^-24 of its distance, a third of a pixel here, which moves the silhouettes by as much; warned at run time (ray_pixels > 1/256)'),
}


# =========================================================== part 4: running and checking

def write_vts(path, sc):
    try:
        from vtkmodules.vtkCommonCore import vtkPoints
        from vtkmodules.vtkCommonDataModel import vtkStructuredGrid
        from vtkmodules.vtkIOXML import vtkXMLStructuredGridWriter
        from vtkmodules.util.numpy_support import numpy_to_vtk
    except ImportError:
        from vtk import vtkPoints, vtkStructuredGrid, vtkXMLStructuredGridWriter
        from vtk.util.numpy_support import numpy_to_vtk
    g = sc["geometry"]
    fi, fj, fk = g["fractions"]
    fr = np.stack(np.meshgrid(fi, fj, fk, indexing="ij"), axis=-1).transpose(2, 1, 0, 3)
    pts = g["origin"] + fr.reshape(-1, 3) @ g["edges"].T  # i fastest, in double
    grid = vtkStructuredGrid()
    grid.SetDimensions(len(fi), len(fj), len(fk))
    p = vtkPoints()
    p.SetData(numpy_to_vtk(np.ascontiguousarray(pts), deep=1))
    grid.SetPoints(p)
    k = numpy_to_vtk(np.full(grid.GetNumberOfCells(), sc["kappa"], dtype=np.float64), deep=1)
    k.SetName("kappa")
    grid.GetCellData().AddArray(k)
    w = vtkXMLStructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(grid)
    # Inline base64, never appended: VTK 9.2 cannot read appended data under the reparse
    # deferral of Debian's newer expat.
    w.SetDataModeToBinary()
    if not w.Write():
        raise SystemExit("FAIL: cannot write %s" % path)


def vec(v):
    return ",".join(repr(float(x)) for x in v)


def render(phx, vts, sc, method, out):
    cam = sc["camera"]
    args = [phx, "render", vts, "--model", "xray", "--quantity", "optical-depth",
            "--extinction-array", "kappa", "-o", out, "--size", "%dx%d" % sc["size"],
            "--method", method, "--position", vec(cam["position"]),
            "--focal-point", vec(cam["focal"]), "--view-up", vec(cam["up"]), "--quiet"]
    if "parallel_scale" in cam:
        args += ["--parallel-scale", repr(float(cam["parallel_scale"]))]
    else:
        args += ["--view-angle", repr(float(cam["view_angle"]))]
    t = time.time()
    try:
        r = subprocess.run(args, capture_output=True, text=True, timeout=600)
        rc, stdout, stderr = r.returncode, r.stdout, r.stderr
    except subprocess.TimeoutExpired:
        rc, stdout, stderr = 124, "", "timed out after 600 s\n"
    res = {"rc": rc, "stderr": stderr.strip(), "seconds": round(time.time() - t, 3),
           "command": " ".join(args)}
    try:
        res["phx"] = json.loads(stdout) if stdout.strip() else None
    except ValueError:
        res["phx"] = None
        res["stdout"] = stdout
    return res


def measure(res, out, ana):
    if res["rc"] != 0 or not os.path.exists(out):
        res.update(err=None, max_err=None, nan=None, inf=None, empty=None)
        return
    img = np.load(out).astype(np.float64)
    img = img[:, :, 0] if img.ndim == 3 else img
    if img.shape != ana.shape:
        raise SystemExit("FAIL: %s is %s, expected %s" % (out, img.shape, ana.shape))
    scale = ana.max()
    diff = np.abs(np.where(np.isfinite(img), img, 0.0) - ana) / scale
    res.update(err=float(np.percentile(diff, 99.9)), max_err=float(diff.max()),
               nan=int(np.isnan(img).sum()), inf=int(np.isinf(img).sum()),
               empty=bool(not np.any(np.isfinite(img) & (img != 0))),
               analytic_max=float(scale))


def judge(name, method, res):
    """(ok, why) against TOLERANCE or the LIMITS entry; and whether the entry is stale."""
    lim = LIMITS.get((name, method))
    bad, stale = [], False
    if res["rc"] != 0:
        if not (lim and lim["fails"]):
            bad.append("exit %d" % res["rc"])
        return not bad, bad, False
    if lim and lim["fails"]:
        stale = True
    allowed = lim["nonfinite"] if lim else 0
    if res["nan"] + res["inf"] > allowed:
        bad.append("%d NaN/Inf > %d" % (res["nan"] + res["inf"], allowed))
    if res["empty"] and not (lim and lim["empty"]):
        bad.append("empty image")
    bound = TOLERANCE[method]
    if lim and lim["err"] is not None:
        bound = max(bound, LIMIT_SLACK * lim["err"])
    res["bound"] = bound
    if not res["err"] <= bound:
        bad.append("err %.3g > %.3g" % (res["err"], bound))
    if lim and lim["warned"] and not (res.get("phx") or {}).get("warning"):
        bad.append("no run-time warning")
    if lim and res["err"] <= TOLERANCE[method] and res["nan"] + res["inf"] == 0 and not res["empty"]:
        stale = True
    return not bad, bad, stale


def cell(res, ok):
    if res["rc"] != 0:
        s = "exit %d" % res["rc"]
    else:
        s = "%.1e" % res["err"]
        if res["nan"]:
            s += " NaN:%d" % res["nan"]
        if res["inf"]:
            s += " Inf:%d" % res["inf"]
        if res["empty"]:
            s += " empty"
    if res["stderr"]:
        s += " warn"
    if (res.get("phx") or {}).get("warning"):
        s += " warned"
    if res.get("limit"):
        s += " (limit %.2g)" % res["bound"] if "bound" in res else " (limit: fails)"
    return s + ("" if ok else " **FAIL**")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("phx")
    ap.add_argument("--only", help="run the scenes whose name matches this regex")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated subset")
    ap.add_argument("--json", help="write every result here")
    ap.add_argument("--keep", help="keep the .vts and .npy files in this directory")
    ap.add_argument("--skip-slow", action="store_true", help="leave out the million-cell scene")
    ap.add_argument("--list", action="store_true", help="list the scenes and exit")
    a = ap.parse_args()
    methods = [m for m in a.methods.split(",") if m]
    for m in methods:
        if m not in METHODS:
            ap.error("--methods: unknown method '%s' (use %s)" % (m, ", ".join(METHODS)))
    todo = [s for s in scenes() if (not a.only or re.search(a.only, s["name"]))
            and not (a.skip_slow and s["slow"])]
    if a.list:
        for s in todo:
            print("%-28s %s" % (s["name"], s["what"]))
        return 0
    if not todo:
        ap.error("--only '%s' matches no scene (see --list)" % a.only)
    names = {s["name"] for s in scenes()}
    for key in LIMITS:  # a typo in the table would otherwise silently bound nothing
        if key[0] not in names or key[1] not in METHODS:
            raise SystemExit("FAIL: LIMITS entry %s names no scene or method" % (key,))
    try:
        import vtkmodules  # noqa: F401
    except ImportError:
        try:
            import vtk  # noqa: F401
        except ImportError:
            print("skip: no VTK Python in %s" % sys.executable)
            return 77

    tmp = a.keep or tempfile.mkdtemp(prefix="phx-extremes-")
    os.makedirs(tmp, exist_ok=True)
    results, fails, stale = {}, [], []
    t0 = time.time()
    try:
        for sc in todo:
            vts = os.path.join(tmp, sc["name"] + ".vts")
            write_vts(vts, sc)
            ana = analytic(sc)
            if not ana.max() > 0:
                raise SystemExit("FAIL: scene %s: no pixel ray meets the box" % sc["name"])
            row = {"what": sc["what"], "size": list(sc["size"]), "kappa": sc["kappa"],
                   "cells": int(np.prod([len(f) - 1 for f in sc["geometry"]["fractions"]])),
                   "methods": {}}
            for m in [m for m in methods if m in sc["methods"]]:
                out = os.path.join(tmp, "%s.%s.npy" % (sc["name"], m))
                res = render(a.phx, vts, sc, m, out)
                measure(res, out, ana)
                ok, why, st = judge(sc["name"], m, res)
                res.update(ok=ok, why=why, limit=LIMITS.get((sc["name"], m)))
                if not ok:
                    fails.append("%s / %s: %s" % (sc["name"], m, "; ".join(why)))
                if st:
                    stale.append("%s / %s" % (sc["name"], m))
                row["methods"][m] = res
                print("%-28s %-9s %s (%.2f s)%s" % (sc["name"], m, cell(res, ok), res["seconds"],
                                                    (": " + res["stderr"].splitlines()[0][:160])
                                                    if res["stderr"] else ""), flush=True)
            results[sc["name"]] = row
    finally:
        if not a.keep:
            shutil.rmtree(tmp, ignore_errors=True)

    print("\n| scene | " + " | ".join(methods) + " |")
    print("|---|" + "---|" * len(methods))
    for name, row in results.items():
        print("| %s | %s |" % (name, " | ".join(cell(row["methods"][m], row["methods"][m]["ok"])
                                               if m in row["methods"] else "-" for m in methods)))
    print("\nerr: 99.9th percentile of |image - analytic| / max(analytic); warn: phx wrote on "
          "stderr under --quiet; warned: the frame's run-time warning (JSON); tolerance %s" % ", ".join("%s %g" % kv for kv in TOLERANCE.items()))
    print("%d scenes, %d renders in %.0f s" % (len(results), sum(len(r["methods"]) for r in results.values()),
                                               time.time() - t0))
    if stale:
        print("LIMITS entries the results now beat (tighten them):\n  " + "\n  ".join(stale))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"tolerance": TOLERANCE, "limit_slack": LIMIT_SLACK, "methods": methods,
                       "scenes": results, "fails": fails, "stale_limits": stale}, f, indent=1)
    if fails:
        print("FAIL:\n  " + "\n  ".join(fails))
        return 1
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
