#!/usr/bin/env python3
"""Case counts of real grids, as the paper's results table: runs `phx stats` on each grid
with vtkRenderer::ResetCamera's default camera (perspective, 30 degrees, looking down -z)
and prints a Markdown table for README.md. Usage:
    stats_table.py PHX DATA_DIR [--json OUT.json]
"""
import json
import subprocess
import sys

GRIDS = [
    ("combustor", "combustor/combxyz.bin", "combustor/combq.bin"),
    ("blunt fin", "blunt-fin/bluntfinxyz.bin", "blunt-fin/bluntfinq.bin"),
    ("LOX post", "lox-post/postxyz.bin", "lox-post/postq.bin"),
    ("S-duct (2 blocks)", "cfl3d-sduct/sduct.new.x.bin", None),
    ("delta wing (CGNS)", "cgns-delta-wing/delta_vertex.cgns.gz", None),
]
KEYS = ["standard", "alt_a", "alt_b", "alt_c", "alt_d", "count2", "count4", "count0",
        "degenerate", "nonconvex", "unclassified"]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    phx, data = sys.argv[1], sys.argv[2]
    rows = []
    for name, xyz, q in GRIDS:
        cmd = [phx, "stats", f"{data}/{xyz}", "--threads", "1"]
        if q:
            cmd += ["--q", f"{data}/{q}"]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        s = json.loads(out)
        assert s["total"] == sum(s[k] for k in KEYS), name
        rows.append((name, s))
    print("| grid | cells | " + " | ".join(KEYS) + " | fans | tets | classify+emit |")
    print("|---" * (len(KEYS) + 5) + "|")
    for name, s in rows:
        fans = sum(s[k] for k in KEYS[:8])
        print(f"| {name} | {s['total']} | " + " | ".join(str(s[k]) for k in KEYS) +
              f" | {100.0 * fans / s['total']:.1f}% | {s['tets_emitted']} |"
              f" {s['cells_per_second'] / 1e6:.2f} M cells/s |")
    if "--json" in sys.argv:
        with open(sys.argv[sys.argv.index("--json") + 1], "w") as f:
            json.dump({name: s for name, s in rows}, f, indent=1)


if __name__ == "__main__":
    main()
