#!/usr/bin/python3
"""The before/after table of docs/accuracy.md ("At the extremes"): the errors of two runs
of test_extremes.py (--json), scene by method, "before -> after", in bold where the after
misses the tolerance, with "warned" where the frame said so at run time.

usage: extremes_table.py BEFORE.json AFTER.json   (before: Testing/Data/extremes_before.json)
"""
import json
import sys

METHODS = ["reference", "hex", "exact", "tets"]


def fmt(r):
    if r is None or r.get("err") is None:
        return "–"
    return "%.1e%s" % (r["err"], " empty" if r.get("empty") else "")


def main():
    before, after = (json.load(open(p)) for p in sys.argv[1:3])
    print("| scene | " + " | ".join(METHODS) + " |")
    print("|---|" + "---|" * len(METHODS))
    for name, scene in after["scenes"].items():
        row = []
        for m in METHODS:
            ra = scene["methods"].get(m)
            if ra is None or ra.get("err") is None:
                row.append("–")
                continue
            rb = before["scenes"].get(name, {}).get("methods", {}).get(m)
            fa, fb = fmt(ra), fmt(rb)
            bad = ra["err"] > after["tolerance"][m] or ra.get("empty")
            shown = "**%s**" % fa if bad else fa
            if (ra.get("phx") or {}).get("warning"):
                shown += " warned"
            row.append(shown if fb in (fa, "–") else "%s → %s" % (fb, shown))
        print("| %s | %s |" % (name, " | ".join(row)))


if __name__ == "__main__":
    main()
