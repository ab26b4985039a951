"""readme_paraview.py README.md - runs the README's ParaView example (the ```python block
after <!-- paraview-example -->) in pvbatch, as it stands but for the plugin and data
paths (PHX_PLUGIN, PHX_DATA_DIR), and checks that its render classified every cell of the
combustor (43,008)."""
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
cases = projected_hexahedra_paraview.statistics(scope["display"])["cases"]
ok = len(cases) == 11 and sum(cases.values()) == 43008
print("%s: the README's ParaView example classified %d cells" % ("ok" if ok else "FAIL",
                                                                 sum(cases.values())))
pv.Disconnect()  # see TestRepresentation.py
sys.exit(0 if ok else 1)
