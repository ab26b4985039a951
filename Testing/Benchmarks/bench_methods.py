#!/usr/bin/python3
"""bench_methods.py PHX DATA_DIR [--size N] [--frames K] [--json OUT] [--tolerances T,...]
[--grids NAME,...] - speed and accuracy of every phx render method, side by side in one run.

For each grid (the combustor, the LOX post, gen:shell?twist=30) and K cameras rotating
about the grid's centre (azimuth steps of 360/K degrees, 20 degrees elevation), renders the
optical depth (absorption only, kappa = 1 for files, the generator's kappa for gen:) with
--method reference (triangle faces: the model the GPU methods share, and bilinear faces),
hex, exact, tets and auto (once per --tolerances value, default 1e-4: method "auto:T")
at N x N, and prints per method: the median frame time (reference:
the ray caster's time; GPU methods: classify + upload + draw + read back of a warm frame,
the median of frames 2 and 3 of `--repeat 3`, without the process start, file reading,
context creation or first-frame allocations), RMSE and max error against the
reference with triangle faces (relative to that reference's mean over the covered pixels),
triangles and fragments. Numbers come from phx render's JSON.
"""
import json, os, statistics, sys, tempfile

from phx_bench import errors, orbit, render, reset_camera

GRIDS = [
    ("combustor", ["{data}/combustor/combxyz.bin"]),
    ("lox-post", ["{data}/lox-post/postxyz.bin"]),
    ("gen:shell (twist 30)", ["gen:shell?twist=30&ni=48&nj=16&nk=8"]),
]
METHODS = ["reference-bilinear", "hex", "exact", "tets"]


def main():
    phx, data = sys.argv[1], sys.argv[2]
    size = int(sys.argv[sys.argv.index("--size") + 1]) if "--size" in sys.argv else 512
    frames = int(sys.argv[sys.argv.index("--frames") + 1]) if "--frames" in sys.argv else 5
    out_json = sys.argv[sys.argv.index("--json") + 1] if "--json" in sys.argv else None
    tols = sys.argv[sys.argv.index("--tolerances") + 1] if "--tolerances" in sys.argv else "1e-4"
    only = sys.argv[sys.argv.index("--grids") + 1].split(",") if "--grids" in sys.argv else None
    methods = METHODS + ["auto:" + t for t in tols.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec in GRIDS:
            if only and name not in only:
                continue
            inp = spec[0].format(data=data)
            if not inp.startswith("gen:") and not os.path.exists(inp):
                print("skip %s: no %s" % (name, inp))
                continue
            c0 = reset_camera(phx, inp)
            acc = {m: {"t": [], "rmse": [], "max": [], "tri": 0, "frag": 0} for m in methods + ["reference-triangles"]}
            for k in range(frames):
                cam = orbit(c0, k, frames)
                t, info, ref = render(phx, inp, "reference-triangles", cam, size, os.path.join(tmp, "r.npy"))
                acc["reference-triangles"]["t"].append(t)
                for m in methods:
                    t, info, img = render(phx, inp, m, cam, size, os.path.join(tmp, "m.npy"))
                    rmse, mx = errors(img, ref)
                    a = acc[m]
                    a["t"].append(t)
                    a["rmse"].append(rmse)
                    a["max"].append(mx)
                    a["tri"] = info.get("triangles", 0)
                    a["frag"] = info.get("fragments", 0)
                    if m.startswith("auto:"):
                        a["auto"] = (info["auto_exact_cells"], info["auto_tets_cells"],
                                     info["auto_fans_cells"])
            print("%s, %dx%d, %d rotating frames (errors relative to the mean optical depth):" % (name, size, size, frames))
            for m in ["reference-triangles"] + methods:
                a = acc[m]
                row = {"grid": name, "method": m, "size": size, "frames": frames,
                       "median_seconds": statistics.median(a["t"]),
                       "rmse_rel": statistics.mean(a["rmse"]) if a["rmse"] else 0.0,
                       "max_rel": max(a["max"]) if a["max"] else 0.0,
                       "triangles": a["tri"], "fragments": a["frag"]}
                if m.startswith("auto:"):
                    row["auto_exact_cells"], row["auto_tets_cells"], row["auto_fans_cells"] = a["auto"]
                rows.append(row)
                print("  %-20s %8.3f s   rmse %.2e   max %.2e   triangles %9d   fragments %10d%s" % (
                    m, row["median_seconds"], row["rmse_rel"], row["max_rel"], row["triangles"], row["fragments"],
                    "   exact/tets/fans cells %d/%d/%d" % a["auto"] if "auto" in a else ""))
    if out_json:
        with open(out_json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
