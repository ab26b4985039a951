"""readme_paraview.py README.md - runs the README's ParaView example (the ```python block
after <!-- paraview-example -->) in pvbatch, as it stands but for the plugin and data
paths (PHX_PLUGIN, PHX_DATA_DIR), and checks that its render accounted for every cell of
the combustor (43,008: classified, culled or drawn by their centres)."""
import os
import sys

from paraview import simple as pv

readme = open(sys.argv[1]).read()
marker = "<!-- paraview-example -->\n```python\n"
at = readme.find(marker)
if at < 0:
    print("FAIL: README.md has no <!-- paraview-example --> block")
    sys.exit(1)
code = readme[at + len(marker):readme.index("```", at + len(marker))]
code = code.replace("build/lib/paraview-5.11/plugins/ProjectedHexahedra/ProjectedHexahedra.so",
                    os.environ["PHX_PLUGIN"])
code = code.replace("../shared/data/", os.environ["PHX_DATA_DIR"] + "/")
scope = {}
exec(compile(code, "README.md (paraview-example)", "exec"), scope)
import projected_hexahedra_paraview  # noqa: E402 (the plugin's, once the example loaded it)
import phxparaview  # noqa: E402
stats = projected_hexahedra_paraview.statistics(scope["display"])
classified, accounted = phxparaview.cells_accounted(stats)
ok = len(stats["cases"]) == 11 and accounted == 43008 and classified > 0
print("%s: the README's ParaView example drew %d cells (%d classified)" % (
    "ok" if ok else "FAIL", accounted, classified))
pv.Disconnect()  # see TestRepresentation.py
sys.exit(0 if ok else 1)
