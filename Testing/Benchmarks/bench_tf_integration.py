#!/usr/bin/python3
"""bench_tf_integration.py - the transfer-function integrations side by side: error against
the CPU reference and frame time, in one run.

Grid: the combustor (PLOT3D, ../shared/data/combustor), its default preset (`phx render`'s
Cool to Warm over density, opacity 0 to 1), the reset camera. Error: RMSE over all pixels
and channels of the radiance against `phx render --method reference --face-model
triangles` at --size-error (exact thickness, so that only the integration and the scalar
model differ). Time: `--method hex --repeat R` at --size-time, the median warm frame
(classify, upload, draw, read back). Every integration in the same run:
preintegrated, average, pieces (8 and 16), auto at each --tolerances value (at most 8
pieces), with auto's cell counts (tf_whole_cells, tf_cut_cells).
    /usr/bin/python3 Testing/Benchmarks/bench_tf_integration.py --phx build/bin/phx \\
        --markdown out.md --json out.json
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np


def run(phx, inp, args, out):
    r = subprocess.run([phx, "render"] + inp + ["--model", "tf", "--quiet", "-o", out] + args,
                       capture_output=True, text=True)
    if r.returncode:
        raise SystemExit("phx render %s: %s" % (" ".join(args), r.stderr.strip()))
    return json.loads(r.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phx", default="build/bin/phx")
    ap.add_argument("--data", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                   "..", "..", "..", "shared", "data"))
    ap.add_argument("--size-error", type=int, default=256)
    ap.add_argument("--size-time", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--tolerances", default="1e-1,1e-2,1e-3,1e-4")
    ap.add_argument("--markdown")
    ap.add_argument("--json")
    args = ap.parse_args()
    comb = os.path.join(args.data, "combustor")
    if not os.path.isfile(os.path.join(comb, "combxyz.bin")):
        print("bench_tf_integration: no combustor under %s" % args.data)
        return 125
    inp = [os.path.join(comb, "combxyz.bin"), "--q", os.path.join(comb, "combq.bin")]
    modes = [("preintegrated", ["--tf-integration", "preintegrated"]),
             ("average", ["--tf-integration", "average"]),
             ("pieces 8", ["--tf-integration", "pieces", "--tf-samples", "8"]),
             ("pieces 16", ["--tf-integration", "pieces", "--tf-samples", "16"])]
    modes += [("auto %s" % t, ["--tf-integration", "auto", "--tolerance", t])
              for t in args.tolerances.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        ref = os.path.join(tmp, "ref.npy")
        run(args.phx, inp, ["--method", "reference", "--face-model", "triangles",
                            "--size", "%dx%d" % (args.size_error, args.size_error)], ref)
        want = np.load(ref).astype(np.float64)
        for name, extra in modes:
            img = os.path.join(tmp, "img.npy")
            info = run(args.phx, inp, ["--method", "exact", "--size", "%dx%d" % (
                args.size_error, args.size_error)] + extra, img)
            rmse = float(np.sqrt(((np.load(img).astype(np.float64) - want) ** 2).mean()))
            timed = run(args.phx, inp, ["--method", "hex", "--size", "%dx%d" % (
                args.size_time, args.size_time), "--repeat", str(args.repeat)] + extra, img)
            row = {"integration": name, "rmse": rmse, "frame_seconds": timed["frame_seconds"],
                   "draw_seconds": timed["draw_seconds"],
                   "tf_whole_cells": info.get("tf_whole_cells"),
                   "tf_cut_cells": info.get("tf_cut_cells")}
            rows.append(row)
            print("%-14s rmse %.3e  frame %.3f s (draw %.3f s)%s" % (
                name, rmse, row["frame_seconds"], row["draw_seconds"],
                "" if row["tf_cut_cells"] is None else "  cells whole %d, may be cut %d" % (
                    row["tf_whole_cells"], row["tf_cut_cells"])), flush=True)
    base = rows[0]["frame_seconds"]
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"size_error": args.size_error, "size_time": args.size_time,
                       "repeat": args.repeat, "rows": rows}, f, indent=1)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write("| integration | RMSE | frame (s) | / preintegrated | cells whole / may be cut |\n"
                    "|---|---:|---:|---:|---|\n")
            for r in rows:
                f.write("| %s | %.2e | %.3f | %.2f | %s |\n" % (
                    r["integration"], r["rmse"], r["frame_seconds"], r["frame_seconds"] / base,
                    "" if r["tf_cut_cells"] is None else "%d / %d" % (r["tf_whole_cells"],
                                                                     r["tf_cut_cells"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
