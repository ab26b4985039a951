"""The installed Python package, imported from the install prefix (install.consumer).

    PYTHONPATH=PREFIX/lib/python3/dist-packages /usr/bin/python3 check_python.py PREFIX

Checks that projected_hexahedra comes from PREFIX (not from the build tree), that both
classes import, that the mapper is the OpenGL override (the factory registered) and that
render_statistics is there (an empty dict before any frame). Exit 0 pass, 1 fail.
"""
import os
import sys


def main():
    prefix = os.path.realpath(sys.argv[1])
    import projected_hexahedra
    from projected_hexahedra import (render_statistics, vtkEXRImageWriter,
                                     vtkProjectedHexahedraMapper)

    where = os.path.realpath(projected_hexahedra.__file__)
    ok = True
    if not where.startswith(prefix + os.sep):
        print("FAIL: projected_hexahedra from %s, not under %s" % (where, prefix))
        ok = False
    mapper = vtkProjectedHexahedraMapper()
    if not mapper.IsA("vtkOpenGLProjectedHexahedraMapper"):
        print("FAIL: vtkProjectedHexahedraMapper() is a %s" % mapper.GetClassName())
        ok = False
    if vtkEXRImageWriter().GetClassName() != "vtkEXRImageWriter":
        print("FAIL: vtkEXRImageWriter")
        ok = False
    if render_statistics(mapper) != {}:
        print("FAIL: statistics before any frame: %r" % render_statistics(mapper))
        ok = False
    if ok:
        print("ok: %s, %s" % (where, mapper.GetClassName()))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
