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
import json, math, os, statistics, subprocess, sys, tempfile
import numpy as np

GRIDS = [
    ("combustor", ["{data}/combustor/combxyz.bin"]),
    ("lox-post", ["{data}/lox-post/postxyz.bin"]),
    ("gen:shell (twist 30)", ["gen:shell?twist=30&ni=48&nj=16&nk=8"]),
]
METHODS = ["reference-bilinear", "hex", "exact", "tets"]


def bounds_of(phx, inp):
    r = subprocess.run([phx, "stats", inp, "--threads", "1"], capture_output=True, text=True)
    cam = json.loads(r.stdout)["camera"]
    return cam


def run(phx, inp, method, cam, size, out):
    args = [phx, "render", inp, "--quiet", "--model", "xray", "--quantity", "optical-depth", "--size",
            "%dx%d" % (size, size), "-o", out,
            "--position", ",".join("%.9g" % v for v in cam["position"]),
            "--focal-point", ",".join("%.9g" % v for v in cam["focal_point"]),
            "--view-up", ",".join("%.9g" % v for v in cam["view_up"]), "--view-angle", "30"]
    if method.startswith("reference"):
        args += ["--method", "reference", "--face-model",
                 "bilinear" if method.endswith("bilinear") else "triangles"]
    elif method.startswith("auto:"):
        args += ["--method", "auto", "--tolerance", method[5:], "--repeat", "3"]
    else:
        args += ["--method", method, "--repeat", "3"]
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit("bench_methods: %s: %s" % (" ".join(args), r.stderr.strip()))
    info = json.loads(r.stdout)
    if method.startswith("reference"):
        t = info["seconds"]
    else:
        t = info["classify_seconds"] + info["upload_seconds"] + info["draw_seconds"] + info["read_seconds"]
    return t, info, np.load(out)[:, :, 0].astype(np.float64)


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
            c0 = bounds_of(phx, inp)
            fp = np.array(c0["focal_point"])
            dist = np.linalg.norm(np.array(c0["position"]) - fp)
            acc = {m: {"t": [], "rmse": [], "max": [], "tri": 0, "frag": 0} for m in methods + ["reference-triangles"]}
            for k in range(frames):
                az = 2 * math.pi * k / frames
                el = math.radians(20)
                pos = fp + dist * np.array([math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)])
                cam = {"position": pos.tolist(), "focal_point": fp.tolist(), "view_up": [0, 1, 0]}
                t, info, ref = run(phx, inp, "reference-triangles", cam, size, os.path.join(tmp, "r.npy"))
                acc["reference-triangles"]["t"].append(t)
                mask = ref > 0
                scale = ref[mask].mean() if mask.any() else 1.0
                for m in methods:
                    t, info, img = run(phx, inp, m, cam, size, os.path.join(tmp, "m.npy"))
                    d = np.abs(img - ref)
                    a = acc[m]
                    a["t"].append(t)
                    a["rmse"].append(math.sqrt((d[mask] ** 2).mean()) / scale)
                    a["max"].append(d.max() / scale)
                    a["tri"] = info.get("triangles", 0)
                    a["frag"] = info.get("fragments", 0)
                    if m.startswith("auto:"):
                        a["auto"] = (info["auto_exact_cells"], info["auto_fans_cells"])
            print("%s, %dx%d, %d rotating frames (errors relative to the mean optical depth):" % (name, size, size, frames))
            for m in ["reference-triangles"] + methods:
                a = acc[m]
                row = {"grid": name, "method": m, "size": size, "frames": frames,
                       "median_seconds": statistics.median(a["t"]),
                       "rmse_rel": statistics.mean(a["rmse"]) if a["rmse"] else 0.0,
                       "max_rel": max(a["max"]) if a["max"] else 0.0,
                       "triangles": a["tri"], "fragments": a["frag"]}
                if m.startswith("auto:"):
                    row["auto_exact_cells"], row["auto_fans_cells"] = a["auto"]
                rows.append(row)
                print("  %-20s %8.3f s   rmse %.2e   max %.2e   triangles %9d   fragments %10d%s" % (
                    m, row["median_seconds"], row["rmse_rel"], row["max_rel"], row["triangles"], row["fragments"],
                    "   exact/fans cells %d/%d" % a["auto"] if "auto" in a else ""))
    if out_json:
        with open(out_json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
