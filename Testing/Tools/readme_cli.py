#!/usr/bin/python3
"""readme_cli.py README.md PHX DATA_DIR - runs the README's command-line example (the ```sh
block after <!-- cli-example -->) as it stands, but for the data path (../shared/data ->
DATA_DIR), in a scratch directory with PHX's directory first on PATH. Checks that every
command succeeded, that every -o file was written, that the hex render agrees with the CPU
reference (phx compare) and that the stats counted the combustor's 43,008 cells (the
data's own README). Exit 77 skips when DATA_DIR is missing."""
import json
import os
import re
import subprocess
import sys
import tempfile

COMBUSTOR_CELLS = 56 * 32 * 24  # 57x33x25 points


def json_objects(text):
    """Every JSON object printed on stdout, in order (phx prints one per verb)."""
    decoder, at, found = json.JSONDecoder(), 0, []
    while True:
        at = text.find("{", at)
        if at < 0:
            return found
        obj, at = decoder.raw_decode(text, at)
        found.append(obj)


def main():
    readme, phx, data = sys.argv[1:4]
    if not os.path.isdir(data):
        print("skip: no test data at", data)
        return 77
    text = open(readme).read()
    marker = "<!-- cli-example -->\n```sh\n"
    at = text.find(marker)
    if at < 0:
        print("FAIL: README.md has no <!-- cli-example --> ```sh block")
        return 1
    code = text[at + len(marker):text.index("```", at + len(marker))]
    code = code.replace("../shared/data/", os.path.abspath(data) + "/")
    env = dict(os.environ, PATH=os.path.dirname(os.path.abspath(phx)) + os.pathsep
               + os.environ.get("PATH", ""))
    with tempfile.TemporaryDirectory() as work:
        run = subprocess.run(["/bin/sh", "-e", "-c", code], cwd=work, env=env,
                             capture_output=True, text=True)
        sys.stdout.write(run.stdout)
        sys.stderr.write(run.stderr)
        if run.returncode != 0:
            print("FAIL: the README's command-line example exited with", run.returncode)
            return 1
        outputs = re.findall(r"-o\s+(\S+)", code)
        missing = [o for o in outputs if not os.path.getsize(os.path.join(work, o))]
        if not outputs or missing:
            print("FAIL: outputs %r, empty or missing: %r" % (outputs, missing))
            return 1
    objs = json_objects(run.stdout)
    compare = [o for o in objs if "rmse" in o]
    stats = [o for o in objs if "unclassified" in o and "total" in o]
    if not compare or not stats:
        print("FAIL: expected the JSON of phx compare and phx stats")
        return 1
    c = compare[0]
    # hex against the CPU reference: a few percent of the mean radiance (projection error).
    if not (c["mean_b"] > 0 and c["rmse"] <= 0.05 * c["mean_b"]):
        print("FAIL: hex vs reference rmse %g, mean %g" % (c["rmse"], c["mean_b"]))
        return 1
    if stats[0]["total"] != COMBUSTOR_CELLS:
        print("FAIL: phx stats counted %d cells, the combustor has %d"
              % (stats[0]["total"], COMBUSTOR_CELLS))
        return 1
    print("ok: the README's command-line example wrote %s; hex vs reference rmse %.3g "
          "(mean %.3g); stats %d cells" % (", ".join(outputs), c["rmse"], c["mean_b"],
                                           stats[0]["total"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
