#!/usr/bin/python3
"""test_bench_scale.py PHX - bench_scale.py's guards, on grids of a few hundred cells (no
timing assertions): the grid sizes, the memory estimate, and that a run too large for
--max-rss is skipped, a run passing --max-rss is killed, a run past --timeout is stopped,
a failing run keeps its stderr, --max-seconds skips what does not fit, exact and tets
stop at --slow-max-cells, and the JSON,
markdown and plot are written; the benchmark exits 0 through all of them.
"""
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import bench_scale  # noqa: E402

FAILS = []


def check(cond, what):
    print("%s: %s" % ("ok" if cond else "FAIL", what))
    if not cond:
        FAILS.append(what)


def bench(phx, tmp, name, *extra):
    js = os.path.join(tmp, name + ".json")
    cmd = [sys.executable, os.path.join(HERE, "bench_scale.py"), "--phx", phx, "--vtk-max-cells", "0",
           "--json", js] + list(extra)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, "%s: exit 0 (got %d: %s)" % (name, r.returncode, r.stderr.strip()[-300:]))
    with open(js) as f:
        return json.load(f)


def main():
    phx = sys.argv[1]
    # 12 k^3 cells with k the rounded cube root of cells / 12, worked by hand
    check(bench_scale.shell_dims(1e4) == (54, 18, 9), "1e4 cells -> 54x18x9")
    check(bench_scale.shell_dims(5e7) == (966, 322, 161), "5e7 cells -> 966x322x161")
    check(bench_scale.shell_dims(1) == (6, 2, 1), "1 cell -> 6x2x1")
    check(bench_scale.estimate({"cells": 100, "peak_rss_bytes": 1000}, 500, "peak_rss_bytes") == 5000,
          "estimate: 10 bytes per cell times 500 cells")
    check(bench_scale.estimate({}, 500, "peak_rss_bytes") is None, "estimate: nothing to go on")
    check(bench_scale.parse_bytes("1.5G") == 1.5 * 2 ** 30 and bench_scale.parse_bytes("800M") == 800 << 20,
          "parse_bytes with suffixes")

    with tempfile.TemporaryDirectory() as tmp:
        # 96 cells, then 1e12 cells: its estimate from the 96 cells' RSS is far above 2 GB
        png, md = os.path.join(tmp, "a.png"), os.path.join(tmp, "a.md")
        rep = bench(phx, tmp, "estimate", "--methods", "reference", "--sizes", "100,1e12", "--max-rss", "2G",
                    "--plot", png, "--markdown", md)
        a, b = rep["results"]
        check(a["status"] == "ok" and a["cells"] == 96 and a["peak_rss_bytes"] > 0 and a["frame_seconds"] > 0,
              "96 cells rendered, with its peak RSS and frame time")
        want = a["peak_rss_bytes"] / 96 * b["cells"] / 1e9
        check(b["status"] == "skipped" and b["reason"] == "estimated %.1f GB" % want and "command" not in b,
              "1e12 cells skipped, not started: %s (want estimated %.1f GB)" % (b.get("reason"), want))
        with open(png, "rb") as f:
            check(f.read(8) == b"\x89PNG\r\n\x1a\n", "the plot is a PNG")
        with open(md) as f:
            text = f.read()
        check("| 96 | reference |" in text and "estimated %.1f GB" % want in text, "the markdown has both rows")

        # an OSMesa context alone needs more than 40 MB: killed by the watchdog, and the
        # next size skipped
        rep = bench(phx, tmp, "killed", "--methods", "hex", "--sizes", "100,200", "--max-rss", "40M")
        a, b = rep["results"]
        check(a["status"] == "killed" and a["reason"] == "RSS passed --max-rss (42 MB)", "hex under 40 MB: %s" % a.get("reason"))
        check(b["status"] == "skipped" and b["reason"] == "a smaller size killed", "then the next size skipped")

        rep = bench(phx, tmp, "timeout", "--methods", "reference", "--sizes", "1e4", "--timeout", "0.01")
        check(rep["results"][0]["status"] == "timeout", "--timeout 0.01: %s" % rep["results"][0]["status"])

        # phx refuses a 17000-pixel image: exit status and stderr kept
        rep = bench(phx, tmp, "failed", "--methods", "reference", "--sizes", "100", "--size", "17000")
        a = rep["results"][0]
        check(a["status"] == "failed" and a["exit_code"] != 0 and any("size" in ln for ln in a.get("stderr", [])),
              "a failing phx: %s %s" % (a.get("reason"), a.get("stderr")))

        # tets stops at --slow-max-cells; hex goes on (96 and 2592 cells)
        rep = bench(phx, tmp, "slow", "--methods", "hex,tets", "--sizes", "100,2000",
                    "--slow-max-cells", "500")
        r = {(x["method"], x["cells"]): x for x in rep["results"]}
        check(r[("tets", 96)]["status"] == "ok" and r[("hex", 2592)]["status"] == "ok",
              "below --slow-max-cells tets renders, and hex beyond it")
        check(r[("tets", 2592)]["status"] == "skipped" and
              r[("tets", 2592)]["reason"] == "above --slow-max-cells 500",
              "tets above it skipped: %s" % r[("tets", 2592)].get("reason"))

        rep = bench(phx, tmp, "budget", "--methods", "hex,reference", "--sizes", "100", "--max-seconds", "1e-6")
        check(all(r["status"] == "skipped" and r["reason"] == "no time left of --max-seconds" for r in rep["results"]),
              "--max-seconds 1e-6 skips every run")
    if FAILS:
        print("%d failure(s)" % len(FAILS))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
