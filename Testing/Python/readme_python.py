#!/usr/bin/python3
"""Runs the README's Python example (the ```python block after <!-- python-example -->)
as it stands, and checks that it printed a non-blank float image."""
import subprocess
import sys

readme = open(sys.argv[1]).read()
marker = "<!-- python-example -->\n```python\n"
at = readme.find(marker)
if at < 0:
    sys.exit("README.md has no <!-- python-example --> block")
code = readme[at + len(marker):readme.index("```", at + len(marker))]
out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
sys.stdout.write(out.stdout)
sys.stderr.write(out.stderr)
if out.returncode != 0:
    sys.exit("the README's Python example failed")
shape, peak = out.stdout.split(")")[0] + ")", float(out.stdout.split(")")[1])
if shape != "(76800, 3" + ")" or not peak > 0.05:
    sys.exit("the README's Python example printed %r" % out.stdout)
print("ok: the README's Python example renders", shape, "peak", peak)
