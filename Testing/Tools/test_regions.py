"""test_regions.py PHX - phx render --region: a grid drawn box by box is the grid drawn whole.

The bounds of gen:shell are cut by a kd-tree of 4 boxes, its planes through the middle of
cells, so that many cells are cut. Each box is rendered on its own with --region, and
the 4 images are blended front to back in the kd-tree's visibility order (at each split,
the side holding the eye first; for a parallel view, the side the rays enter first):
I = I_front + T_front I_back, T = T_front T_back. A box's transmittance T comes from two
renders, T = I(background 1) - I(background 0). For emission (constant cells) the blend
must be the whole render up to fp32 rounding; for a transfer function, whose segments
are pre-integrated from their ends' values, it must be as close to the reference as the
whole render; for absorption the boxes' optical depths must add up to the whole.
Scenes: emission and a transfer function, hex and exact thickness, a parallel view, a
perspective one and a camera inside the grid. Also: a box that holds the whole grid
changes nothing, a box beside the grid draws nothing, and bad boxes exit 2.
Prints "N checks, M failed"; exits 1 on a failure.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

PHX = sys.argv[1]
GRID = "gen:shell"
# gen:shell's bounds (-1, 1, -0.5, 1, 0, 1), padded by 1: the fans of a cell at the
# silhouette may reach a little past the grid's bounds (the representation's outer boxes
# are open, phx_gl_frame.region's +-inf).
BOUNDS = (-2.0, 2.0, -1.5, 2.0, -1.0, 2.0)
# kd-tree: x at 0.13 first, then y at 0.31 on the low side and z at 0.47 on the high side.
SPLIT = (0, 0.13, (1, 0.31, None, None), (2, 0.47, None, None))
VIEWS = {
    "parallel": ["--position", "3.2,2.1,-2.5", "--focal-point", "0,0.25,0.5", "--parallel-scale", "1.2"],
    "perspective": ["--position", "-2.6,1.9,3.1", "--focal-point", "0,0.25,0.5", "--view-angle", "40"],
    # The eye in the shell's wall (x = -0.9 lies inside the grid), looking along it.
    "inside": ["--position", "-0.1,0.95,0.5", "--focal-point", "-0.9,0.3,0.5", "--view-angle", "70"],
}
checks = fails = 0


def check(ok, what):
    global checks, fails
    checks += 1
    if not ok:
        fails += 1
        print("FAIL: " + what)


def leaves(node, box):
    """The kd-tree's boxes, each with the path of (axis, plane, side) that made it."""
    if node is None:
        return [(box, ())]
    axis, plane, low, high = node
    lo_box, hi_box = list(box), list(box)
    lo_box[2 * axis + 1] = plane
    hi_box[2 * axis] = plane
    return ([(b, ((axis, plane, 0),) + p) for b, p in leaves(low, lo_box)] +
            [(b, ((axis, plane, 1),) + p) for b, p in leaves(high, hi_box)])


def front_to_back(boxes, eye, direction):
    """The boxes in visibility order: at each split the eye's side first (perspective), or
    the side the rays enter first (parallel: direction, the view's)."""
    def key(item):
        k = []
        for axis, plane, side in item[1]:
            near = (0 if direction[axis] > 0 else 1) if direction is not None else (
                0 if eye[axis] < plane else 1)
            k.append(0 if side == near else 1)
        return k
    return [b for b, _ in sorted(boxes, key=key)]


def render(tmp, name, args):
    out = os.path.join(tmp, name + ".npy")
    p = subprocess.run([PHX, "render", GRID, "-o", out, "--size", "96x80", "--quiet"] + args,
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise RuntimeError("phx render %s: exit %d: %s" % (" ".join(args), p.returncode, p.stderr))
    return np.load(out).astype(np.float64), json.loads(p.stdout)


def region_arg(box):
    return ["--region", ",".join("%.17g" % v for v in box)]


def main():
    boxes = leaves(SPLIT, list(BOUNDS))
    with tempfile.TemporaryDirectory() as tmp:
        for view, vargs in VIEWS.items():
            pos = np.array([float(v) for v in vargs[1].split(",")])
            focal = np.array([float(v) for v in vargs[3].split(",")])
            direction = (focal - pos) if view == "parallel" else None
            order = front_to_back(boxes, pos, direction)
            for model in ("emission", "tf"):
                margs = ["--model", "emission"] if model == "emission" else []
                for method in ("hex", "exact"):
                    args = margs + vargs + ["--method", method]
                    what = "%s, %s, %s" % (view, model, method)
                    whole, _ = render(tmp, "whole", args + ["--background", "0"])
                    radiance = np.zeros_like(whole)
                    through = np.ones_like(whole)
                    for k, box in enumerate(order):
                        i0, _ = render(tmp, "b%d" % k, args + region_arg(box) + ["--background", "0"])
                        i1, _ = render(tmp, "c%d" % k, args + region_arg(box) + ["--background", "1"])
                        radiance += through * i0
                        through *= i1 - i0
                    scale = max(float(np.abs(whole).max()), 1e-30)
                    diff = np.abs(radiance - whole)
                    err, off = float(diff.max()), float((diff > 1e-6 * scale).mean())
                    print("%s: boxes blended vs whole: max %.2g, %.2f%% of the pixels off by "
                          "more than 1e-6" % (what, err, 100 * off))
                    if model == "emission":
                        # Constant cells: cutting a segment changes nothing but rounding. A
                        # few rays graze a curved cell, where its segment is not one
                        # interval (measured: up to 4 pixels of 7680, 2.4e-5).
                        check(scale > 0.05 and err <= 5e-5 * scale and off <= 0.002,
                              "%s: the 4 boxes blended are the whole image: max error %.3g "
                              "(<= 5e-5 of %.3g), %.2f%% of the pixels off by more than 1e-6 "
                              "(<= 0.2%%)" % (what, err, scale, 100 * off))
                    else:
                        # Pre-integration takes kappa and C linear between a segment's ends:
                        # cut at a box's face, it samples the function there too, so the
                        # blend moves within the model's error, towards the reference.
                        ref, _ = render(tmp, "ref", margs + vargs + [
                            "--method", "reference", "--face-model", "triangles", "--background", "0"])
                        e_whole = float(np.sqrt(((whole - ref) ** 2).mean()))
                        e_blend = float(np.sqrt(((radiance - ref) ** 2).mean()))
                        check(scale > 0.05 and err <= 0.01 and e_blend <= e_whole + 1e-4,
                              "%s: the 4 boxes blended are the whole image within the model's "
                              "error: max %.3g (<= 0.01), RMSE against the reference %.3g (the "
                              "whole render's %.3g)" % (what, err, e_blend, e_whole))
            # Absorption: the boxes' optical depths add up.
            xargs = ["--model", "xray", "--quantity", "optical-depth"] + vargs
            whole, _ = render(tmp, "whole", xargs)
            total = sum(render(tmp, "x%d" % k, xargs + region_arg(b))[0]
                        for k, (b, _) in enumerate(boxes))
            err = float(np.abs(total - whole).max())
            check(whole.max() > 0.1 and err <= 2e-5 * whole.max(),
                  "%s, xray: the boxes' optical depths add up to the whole: max error %.3g" % (
                      view, err))
        # The reference, once: the blended boxes are as close to it as the whole render.
        args = ["--model", "emission", "--background", "0"] + VIEWS["perspective"]
        ref, _ = render(tmp, "ref", args + ["--method", "reference", "--face-model", "triangles"])
        whole, _ = render(tmp, "whole", args + ["--method", "exact"])
        check(np.abs(whole - ref).max() <= 1e-3,
              "perspective, emission, exact: the whole render is the reference's within 1e-3 "
              "(%.3g)" % np.abs(whole - ref).max())
        # Boxes that change nothing, and boxes that draw nothing.
        big, _ = render(tmp, "big", args + ["--method", "exact"] + region_arg((-5, 5, -5, 5, -5, 5)))
        check(np.abs(big - whole).max() <= 1e-6 * max(1.0, whole.max()),
              "a box holding the whole grid changes nothing (%.3g)" % np.abs(big - whole).max())
        none, rep = render(tmp, "none", args + ["--method", "hex"] + region_arg((2, 3, 2, 3, 2, 3)))
        check(np.abs(none).max() == 0.0 and rep.get("fragments", 1) >= 0,
              "a box beside the grid draws nothing (max %.3g)" % np.abs(none).max())
        for bad in ("0,1,0,1,0", "1,0,0,1,0,1", "0,1,0,1,0,nan", "0,1,0,1,0,1,2"):
            p = subprocess.run([PHX, "render", GRID, "-o", os.path.join(tmp, "x.npy"),
                                "--region", bad], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
            check(p.returncode == 2 and p.stderr.count("\n") == 1 and "--region" in p.stderr,
                  "--region %s exits 2 with one line (%d, %r)" % (bad, p.returncode, p.stderr))
        p = subprocess.run([PHX, "render", GRID, "-o", os.path.join(tmp, "x.npy"), "--method",
                            "reference"] + region_arg(BOUNDS), stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
        check(p.returncode == 2, "--region with --method reference exits 2 (%d)" % p.returncode)
    print("%d checks, %d failed" % (checks, fails))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
