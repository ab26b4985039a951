#!/usr/bin/python3
"""test_bench_trade.py PHX BUILD - bench_trade.py itself, on a built-in grid of 96 cells
(no timing assertions): its error measure on hand-worked images, its placing of auto's
points against the fixed modes' front, and one run whose output is well formed and whose
errors are against the reference: the reference run again scores 0, hex does not, auto at
T = 1 is hex, an RMSE recomputed here from phx's own images agrees, and the mapper's
level 1 (another renderer of the same fans) scores as phx's hex. Needs an X server for the
mapper (the CTest run is under xvfb-run).
"""
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import bench_trade  # noqa: E402
from phx_bench import errors, orbit, reset_camera  # noqa: E402

FAILS = []
GRID = "gen:shell?twist=30&ni=12&nj=4&nk=2"


def check(cond, what):
    print("%s: %s" % ("ok" if cond else "FAIL", what))
    if not cond:
        FAILS.append(what)


def unit():
    # 4 covered pixels of depth 2, one of them off by 0.4, and a stray pixel of 1 outside:
    # RMSE over the covered pixels sqrt(0.4^2 / 4) = 0.2, over the mean 2: 0.1; max 1 / 2.
    ref = np.zeros((4, 4))
    ref[1:3, 1:3] = 2.0
    img = ref.copy()
    img[1, 1] += 0.4
    img[0, 0] = 1.0
    rmse, mx = errors(img, ref)
    check(abs(rmse - 0.1) < 1e-12 and abs(mx - 0.5) < 1e-12, "errors(): rmse 0.1, max 0.5 (got %g, %g)" % (rmse, mx))
    check(errors(ref, ref) == (0.0, 0.0), "errors(ref, ref) is 0")

    def row(method, rmse, t):
        return {"grid": "g", "method": method, "series": bench_trade.series_of(method), "rmse_rel": rmse,
                "median_seconds": t}
    rows = [row("hex", 1e-3, 1.0), row("exact", 1e-5, 10.0), row("auto:1e-3", 1e-4, 2.0),
            row("auto:1e-2", 1e-3, 1.05), row("auto:1", 2e-3, 3.0), row("auto:0", 1e-6, 20.0)]
    bench_trade.place(rows, 0.1)
    got = [r.get("front") for r in rows]
    check(got == [None, None, "below", "on", "above", "below"],
          "place(): below / on (within 10%% of hex) / above (hex better and faster) / below (none as accurate): %s"
          % got)
    check(rows[4]["front_method"] == "hex" and rows[2]["front_method"] == "exact",
          "place(): the fastest fixed mode at least as accurate")
    got = bench_trade.summary(rows)
    check(got == ["g: auto below the front at T = 1e-3, 0; on the front at T = 1e-2; above the front at T = 1"],
          "summary(): %s" % got)
    check(bench_trade.front([(1e-3, 1.0), (1e-5, 10.0), (2e-3, 3.0)]) == [(1e-5, 10.0), (1e-3, 1.0)],
          "front(): the dominated point dropped, sorted by error")


def run(phx, build):
    with tempfile.TemporaryDirectory() as tmp:
        js, md, png = (os.path.join(tmp, "t." + e) for e in ("json", "md", "png"))
        cmd = [sys.executable, os.path.join(HERE, "bench_trade.py"), "--phx", phx, "--build", build,
               "--grids", GRID, "--size", "48", "--frames", "1", "--repeat", "2",
               "--methods", "reference-triangles,reference-bilinear,hex,exact", "--tolerances", "1,0",
               "--levels", "1,2", "--json", js, "--markdown", md, "--plot", png]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        check(r.returncode == 0, "bench_trade exits 0 (got %d: %s)" % (r.returncode, r.stderr.strip()[-400:]))
        if r.returncode:
            return
        with open(js) as f:
            rows = {row["method"]: row for row in json.load(f)["rows"]}
        want = ["reference", "reference-triangles", "reference-bilinear", "hex", "exact", "auto:1", "auto:0",
                "level:1", "level:2"]
        check(sorted(rows) == sorted(want), "one row per method: %s" % sorted(rows))
        check(all(row["median_seconds"] > 0 and math.isfinite(row["rmse_rel"]) for row in rows.values()),
              "every row has a time and a finite error")
        check(rows["reference-triangles"]["rmse_rel"] == 0 and rows["reference-triangles"]["max_rel"] == 0,
              "the reference against itself: 0")
        hexe = rows["hex"]["rmse_rel"]
        check(hexe > 1e-4, "hex against the reference: %.3g, not 0" % hexe)
        check(rows["reference-bilinear"]["rmse_rel"] > 0, "bilinear faces against triangle faces: not 0")
        check(rows["auto:1"]["rmse_rel"] == hexe, "auto at T = 1 is hex")
        check(rows["auto:0"]["rmse_rel"] < 0.1 * hexe and rows["exact"]["rmse_rel"] < 0.1 * hexe,
              "auto at T = 0 and exact: within a tenth of hex's error")
        check(rows["auto:1"].get("front") in ("on", "below", "above") and rows["auto:1"]["auto_exact_cells"] == 0,
              "auto rows placed against the front, with their cell counts")
        # The same images made here, and the RMSE worked here: the bench compared hex with
        # the reference of the same camera.
        cam = orbit(reset_camera(phx, GRID), 0, 1)
        imgs = {}
        for m, extra in (("ref", ["--method", "reference", "--face-model", "triangles"]), ("hex", ["--method", "hex"])):
            out = os.path.join(tmp, m + ".npy")
            subprocess.run([phx, "render", GRID, "--quiet", "--model", "xray", "--quantity", "optical-depth",
                            "--size", "48x48", "-o", out, "--view-angle", "30",
                            "--position", ",".join(repr(v) for v in cam["position"]),
                            "--focal-point", ",".join(repr(v) for v in cam["focal_point"]),
                            "--view-up", "0,1,0"] + extra, check=True, capture_output=True)
            imgs[m] = np.load(out)[:, :, 0].astype(np.float64)
        cov = imgs["ref"] > 0
        mine = np.sqrt(np.mean((imgs["hex"][cov] - imgs["ref"][cov]) ** 2)) / imgs["ref"][cov].mean()
        check(abs(mine - hexe) <= 1e-9 * mine, "hex's RMSE recomputed from phx's images: %.6g vs %.6g" % (mine, hexe))
        # The mapper draws the same fans in its own window; its image is flipped to phx's rows.
        l1, l2 = rows["level:1"]["rmse_rel"], rows["level:2"]["rmse_rel"]
        check(abs(l1 - hexe) <= 0.05 * hexe, "the mapper's level 1 scores as phx's hex: %.4g vs %.4g" % (l1, hexe))
        check(l2 > l1, "level 2 is coarser: %.4g > %.4g" % (l2, l1))
        with open(md) as f:
            lines = f.read().splitlines()
        check(len(lines) == 2 + len(want) and all(ln.count("|") == 7 for ln in lines),
              "the markdown table: a header and one row per method, 6 columns")
        with open(png, "rb") as f:
            check(f.read(8) == b"\x89PNG\r\n\x1a\n", "the plot is a PNG")
    bad = subprocess.run([sys.executable, os.path.join(HERE, "bench_trade.py"), "--grids", "nosuchgrid"],
                         capture_output=True, text=True)
    check(bad.returncode == 2 and "unknown grid 'nosuchgrid'" in bad.stderr, "an unknown grid: one line, exit 2")


def main():
    unit()
    run(sys.argv[1], sys.argv[2])
    if FAILS:
        print("%d failure(s)" % len(FAILS))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
