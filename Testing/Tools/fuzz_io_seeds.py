#!/usr/bin/python3
"""fuzz_io_seeds.py OUT - the seed inputs of fuzz_io (Testing/Tools/fuzz_io.cxx), one folder
per format under OUT, each a small valid file in the harness's input layout (byte 0: flags,
1 = gzip the first file; for the two-file formats two length bytes, then both files).

PLOT3D files are packed here byte by byte (the layouts of the PLOT3D manual: Fortran record
markers or none, either byte order, multi- or single-grid, formatted); .vts and legacy .vtk
files come from VTK's writers, CGNS from ParaView's vtkCGNSWriter: none from the loader.
Every grid is 2 x 2 x 2 or 3 x 2 x 2 points, so that mutations reach every byte.
"""
import os, struct, sys, tempfile

OUT = sys.argv[1]
DIMS = [(2, 2, 2), (3, 2, 2)]


def coords(d):
    """x, then y, then z, i fastest (PLOT3D's order), a slightly sheared box."""
    n = d[0] * d[1] * d[2]
    pts = [(i + 0.1 * j, j, k + 0.05 * i) for k in range(d[2]) for j in range(d[1]) for i in range(d[0])]
    return [p[a] for a in range(3) for p in pts], n


def record(payload, e, markers):
    return (struct.pack(e + "i", len(payload)) + payload + struct.pack(e + "i", len(payload))
            if markers else payload)


def xyz(grids, e="<", markers=True, multi=True):
    out = b""
    if multi:
        out += record(struct.pack(e + "i", len(grids)), e, markers)
    out += record(b"".join(struct.pack(e + "3i", *d) for d in grids), e, markers)
    for d in grids:
        c, _ = coords(d)
        out += record(struct.pack(e + "%df" % len(c), *c), e, markers)
    return out


def q(grids, e="<", markers=True):
    """Density, momentum (3), energy per point; the 4 free-stream values per grid."""
    out = record(struct.pack(e + "i", len(grids)), e, markers)
    out += record(b"".join(struct.pack(e + "3i", *d) for d in grids), e, markers)
    for d in grids:
        n = d[0] * d[1] * d[2]
        out += record(struct.pack(e + "4f", 0.5, 0.0, 1e6, 0.0), e, markers)
        vals = [1.0 + 0.01 * p for p in range(n)] + [0.1] * (3 * n) + [2.5] * n
        out += record(struct.pack(e + "%df" % len(vals), *vals), e, markers)
    return out


def formatted(grids):
    lines = ["%d" % len(grids), " ".join("%d %d %d" % d for d in grids)]
    for d in grids:
        c, _ = coords(d)
        lines.append(" ".join("%g" % v for v in c))
    return ("\n".join(lines) + "\n").encode()


def put(fmt, name, body, flags=0, second=None):
    os.makedirs(os.path.join(OUT, fmt), exist_ok=True)
    data = bytes([flags])
    if second is not None:
        data += struct.pack("<H", len(body)) + body + second
    else:
        data += body
    with open(os.path.join(OUT, fmt, name), "wb") as f:
        f.write(data)


def vtk_grid():
    from vtkmodules.vtkCommonCore import vtkFloatArray, vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkStructuredGrid
    d = DIMS[1]
    c, n = coords(d)
    g = vtkStructuredGrid()
    g.SetDimensions(*d)
    pts = vtkPoints()
    for p in range(n):
        pts.InsertNextPoint(c[p], c[n + p], c[2 * n + p])
    g.SetPoints(pts)
    for attrs, count, name, comps in ((g.GetPointData(), n, "Density", 1),
                                      (g.GetCellData(), g.GetNumberOfCells(), "Momentum", 3)):
        a = vtkFloatArray()
        a.SetName(name)
        a.SetNumberOfComponents(comps)
        for v in range(count * comps):
            a.InsertNextValue(0.25 * v)
        attrs.AddArray(a)
    return g


def written(writer, grid, suffix, setup):
    fd, path = tempfile.mkstemp(suffix=suffix)
    os.close(fd)
    try:
        writer.SetFileName(path)
        writer.SetInputData(grid)
        setup(writer)
        if not writer.Write():
            sys.exit("fuzz_io_seeds: %s could not write %s" % (writer.GetClassName(), path))
        return open(path, "rb").read()
    finally:
        os.remove(path)


def main():
    seeds = {
        "multi_markers_le": xyz(DIMS),
        "multi_markers_be": xyz(DIMS, e=">"),
        "single_raw_le": xyz(DIMS[:1], markers=False, multi=False),
        "multi_raw_be": xyz(DIMS, e=">", markers=False),
        "formatted": formatted(DIMS),
    }
    for name, body in seeds.items():
        put("xyz", name, body)
        put("xyz", name + "_gz", body, flags=1)
    put("xyzq", "markers_le", xyz(DIMS), second=q(DIMS))
    put("xyzq", "markers_be_gz", xyz(DIMS, e=">"), flags=3, second=q(DIMS, e=">"))
    put("xyzq", "raw_le", xyz(DIMS, markers=False), second=q(DIMS, markers=False))
    meta = b'{"auto-detect-format": true, "filenames": [{"time": 0, "xyz": "grid.xyz"}]}\n'
    put("p3d", "auto", meta, second=xyz(DIMS))
    put("p3d", "auto_gz", meta, flags=1, second=xyz(DIMS))
    meta = (b'{"auto-detect-format": false, "byte-order": "big", "precision": 32, '
            b'"multi-grid": true, "format": "binary", "language": "fortran", '
            b'"filenames": [{"time": 0, "xyz": "grid.xyz"}]}\n')
    put("p3d", "explicit_be", meta, second=xyz(DIMS, e=">"))

    from vtkmodules.vtkIOLegacy import vtkStructuredGridWriter
    from vtkmodules.vtkIOXML import vtkXMLStructuredGridWriter
    g = vtk_grid()
    for name, setup in (("ascii", lambda w: w.SetDataModeToAscii()),
                        ("binary_zlib", lambda w: (w.SetDataModeToBinary(), w.SetCompressorTypeToZLib())),
                        ("appended_raw", lambda w: (w.SetDataModeToAppended(), w.EncodeAppendedDataOff(),
                                                    w.SetCompressorTypeToNone()))):
        body = written(vtkXMLStructuredGridWriter(), g, ".vts", setup)
        put("vts", name, body)
        put("vts", name + "_gz", body, flags=1)
    for name, setup in (("ascii", lambda w: w.SetFileTypeToASCII()),
                        ("binary", lambda w: w.SetFileTypeToBinary())):
        body = written(vtkStructuredGridWriter(), g, ".vtk", setup)
        put("vtk", name, body)
        put("vtk", name + "_gz", body, flags=1)

    from paraview.modules.vtkPVVTKExtensionsIOCGNSWriter import vtkCGNSWriter
    body = written(vtkCGNSWriter(), g, ".cgns", lambda w: None)
    put("cgns", "hdf5", body)
    put("cgns", "hdf5_gz", body, flags=1)
    print("fuzz_io_seeds: wrote %s" % ", ".join(
        "%s (%d)" % (f, len(os.listdir(os.path.join(OUT, f)))) for f in sorted(os.listdir(OUT))))


if __name__ == "__main__":
    main()
