#!/usr/bin/python3
"""test_hostile.py PHX - tiny files whose headers claim huge grids, and the memory budget.

Each hostile file is written here (a few KB) and read by `phx stats` under an address-space
limit of 2 GB (prlimit), so an allocation explosion fails at once instead of swapping. Every
case must end within seconds with an exit status in 1..125 (never a signal: VTK's aborts
give 134), exactly one line on stderr, and the words saying what is wrong. Then the budget:
--max-memory refuses a valid grid it cannot hold, with both sizes, and accepts one it can.
A few valid files that VTK's readers alone got wrong must read (one grid, its cell count).
"""
import base64, gzip, json, os, struct, subprocess, sys, tempfile, time

PHX = sys.argv[1]
DATA = sys.argv[2] if len(sys.argv) > 2 else ""  # ../shared/data, for the damaged real file
FAILS = []
LIMIT = ["prlimit", "--as=2000000000", "--"]
TMP_ELSEWHERE = tempfile.mkdtemp(prefix="phx-hostile-tmpdir-")  # TMPDIR: not the grids' folder


def check(ok, what):
    print(("ok:   " if ok else "FAIL: ") + what)
    if not ok:
        FAILS.append(what)


def run(*args):
    t = time.time()
    r = subprocess.run(LIMIT + [PHX] + list(args), capture_output=True, text=True, timeout=50)
    return r.returncode, r.stdout, r.stderr, time.time() - t


def reads(what, cwd, cells, *args):
    """phx stats reads the input, run from cwd: exit 0, the one grid of `cells` cells."""
    r = subprocess.run(LIMIT + [PHX, "stats"] + list(args), capture_output=True, text=True,
                       timeout=50, cwd=cwd, env=dict(os.environ, TMPDIR=TMP_ELSEWHERE))
    got = json.loads(r.stdout) if r.returncode == 0 else {}
    check(r.returncode == 0 and got.get("blocks") == 1 and got.get("total") == cells,
          "%s: exit %d, %s block(s), %s cell(s) (want 1, %d) %s" % (
              what, r.returncode, got.get("blocks"), got.get("total"), cells, r.stderr.strip()[:300]))


def refused(what, words, *args):
    """phx refuses the input: exit 1..125, one stderr line holding every word, fast."""
    rc, out, err, secs = run(*args)
    line = err.strip()
    ok = 1 <= rc <= 125 and err.count("\n") == 1 and all(w in line for w in words) and secs < 20
    check(ok, "%s: exit %d in %.1f s, %d stderr line(s): %s" % (what, rc, secs, err.count("\n"), line[:300]))


def vts(extent, whole=None, comps=3, compressed=False, pad=0):
    """A .vts with a 2-point ascii piece, whatever its extents claim."""
    whole = whole or extent
    comp = ' compressor="vtkZLibDataCompressor"' if compressed else ""
    fmt = "binary" if compressed else "ascii"
    return ('<?xml version="1.0"?>\n<VTKFile type="StructuredGrid" version="0.1" '
            'byte_order="LittleEndian"%s>\n<StructuredGrid WholeExtent="%s">\n'
            '<Piece Extent="%s">\n<PointData>\n</PointData>\n<Points>\n'
            '<DataArray type="Float32" NumberOfComponents="%d" format="%s">\n%s\n'
            '</DataArray>\n</Points>\n</Piece>\n</StructuredGrid>\n</VTKFile>\n' % (
                comp, whole, extent, comps, fmt, "0 " * 24 + " " * pad))


def main():
    tmp = tempfile.mkdtemp(prefix="phx-hostile-")

    def write(name, data):
        p = os.path.join(tmp, name)
        with open(p, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        return p

    # .vts: extents far beyond the file (VTK aborted on these, exit 134, nothing printed).
    p = write("huge-extent.vts", vts("0 2000000000 0 1 0 1"))
    refused("a .vts whose extent is 0..2e9", ["huge-extent.vts", "0..2000000000", "holds at most"],
            "stats", p)
    p = write("square.vts", vts("0 65535 0 65535 0 1"))
    refused("a .vts of 65536x65536x2 points", ["square.vts", "0..65535 x 0..65535 x 0..1"], "stats", p)
    p = write("components.vts", vts("0 1 0 1 0 1", comps=300000000))
    refused("a .vts whose Points have 3e8 components", ["components.vts", "3e+08 components"],
            "stats", p)
    p = write("whole.vts", vts("0 1 0 1 0 1", whole="0 800000 0 3 0 3", compressed=True,
                               pad=19000))
    refused("a 19 KB compressed .vts with WholeExtent 0..800000",
            ["whole.vts", "0..800000 x 0..3 x 0..3", "19 KB file holds at most 20 MB"], "stats", p)
    p = write("out-of-int.vts", vts("0 4000000000 0 1 0 1"))
    refused("a .vts extent beyond VTK's int", ["out-of-int.vts", "range"], "stats", p)
    p = os.path.join(tmp, "huge-extent.vts.gz")
    with gzip.open(p, "wb") as f:
        f.write(vts("0 2000000000 0 1 0 1").encode())
    refused("a gzipped .vts whose extent is 0..2e9", ["huge-extent.vts.gz", "holds at most"],
            "stats", p)

    # A zlib-compressed .vts array whose header claims 2^31 blocks, inline and appended:
    # VTK allocated 8.6 GB for their sizes before reading one (found by fuzz_io).
    head = struct.pack("<IIII", 2**31, 32768, 0, 0)
    inline = vts("0 1 0 1 0 1", compressed=True).replace("0 " * 24, base64.b64encode(head).decode())
    p = write("blocks.vts", inline)
    refused("a compressed .vts array of 2^31 blocks", ["blocks.vts", "claims 2.1e+09 blocks"],
            "stats", p)
    appended = inline.rstrip("\n").replace('format="binary">\n' + base64.b64encode(head).decode(),
                              'format="appended" offset="0">').replace(
        "</VTKFile>", '<AppendedData encoding="raw">_').encode() + head + b"</AppendedData></VTKFile>"
    p = write("blocks-appended.vts", appended)
    refused("an appended compressed .vts array of 2^31 blocks",
            ["blocks-appended.vts", "claims 2.1e+09 blocks"], "stats", p)
    # ... and past the first MiB, which the header scan reads: the header is read where
    # its offset points.
    far = appended.replace(b'offset="0"', b'offset="2000000"').replace(
        b"_" + head, b"_" + b"\0" * 2000000 + head)
    p = write("blocks-far.vts", far)
    refused("an appended compressed .vts array of 2^31 blocks 2 MB in",
            ["blocks-far.vts", "claims 2.1e+09 blocks"], "stats", p)

    # PLOT3D: a multi-grid header claiming 2^31-1 grids (VTK reached 8.3 GB on it), with and
    # without Fortran record markers, in both byte orders; and grids of absurd dimensions.
    body = b"\0" * 55000
    p = write("grids.xyz", struct.pack("<iii", 4, 2**31 - 1, 4) + body)
    refused("PLOT3D with 2^31-1 grids (record markers)", ["grids.xyz", "2147483647 grids"], "stats", p)
    p = write("grids-raw.xyz", struct.pack("<i", 2**31 - 1) + body)
    refused("PLOT3D with 2^31-1 grids (no markers)", ["grids-raw.xyz", "grids"], "stats", p)
    p = write("grids-be.xyz", struct.pack(">iii", 4, 2**31 - 1, 4) + body)
    refused("big-endian PLOT3D with 2^31-1 grids", ["grids-be.xyz", "2147483647 grids"], "stats", p)
    p = write("dims.xyz", struct.pack("<iiiii", 12, 100000, 100000, 100, 12) + body)
    refused("PLOT3D grid of 1e12 points (record markers)", ["dims.xyz", "1e+12 points"], "stats", p)
    p = write("dims-raw.xyz", struct.pack("<iii", 100000, 100000, 100) + body)
    refused("PLOT3D grid of 1e12 points (no markers)", ["dims-raw.xyz", "not a PLOT3D file"],
            "stats", p)

    # A formatted Q file whose grid count is not its formatted xyz file's (VTK allocates for
    # the Q file's count before it compares them).
    cube = "0 0 0 1 0 0 0 1 0 1 1 0 0 0 1 1 0 1 0 1 1 1 1 1\n"
    grid = "1\n2 2 2\n" + " ".join(cube.split()[k] for k in list(range(0, 24, 3)) +
                                  list(range(1, 24, 3)) + list(range(2, 24, 3))) + "\n"
    p = write("text.xyz", grid)
    q = write("text.q", "100000000\n2 2 2\n0.5 0 1000 0\n" + "1 " * 40 + "\n")
    refused("formatted Q file counting 1e8 grids", ["text.q", "header integer 1 is 100000000"],
            "stats", p, "--q", q)

    # Legacy .vtk: POINTS and DIMENSIONS that the file cannot hold.
    head = "# vtk DataFile Version 3.0\nhostile\n%s\nDATASET STRUCTURED_GRID\n"
    p = write("points.vtk", head % "ASCII" + "DIMENSIONS 2 2 2\nPOINTS 300000000 float\n" + "0 " * 24)
    refused("legacy .vtk with POINTS 3e8", ["points.vtk", "POINTS claims 3e+08 points"], "stats", p)
    p = write("dims.vtk", head % "ASCII" + "DIMENSIONS 1000 1000 1000\nPOINTS 8 float\n" + "0 " * 24)
    refused("legacy .vtk with DIMENSIONS 1000^3", ["dims.vtk", "DIMENSIONS 1000 x 1000 x 1000"],
            "stats", p)
    p = write("binary.vtk", (head % "BINARY" + "DIMENSIONS 100 100 100\nPOINTS 1000000 float\n").encode()
              + b"\0" * 4000)
    refused("binary legacy .vtk with 1e6 points in 4 KB", ["binary.vtk", "binary coordinates"],
            "stats", p)

    # Legacy .vtk arrays whose declarations claim more than the file holds: VTK allocates
    # the claim before it reads a value, and aborted on a FIELD array of 2e14 tuples (found
    # by fuzz_io). Every array is checked, in ascii and binary, before VTK reads it.
    cube8 = "DIMENSIONS 2 2 2\nPOINTS 8 float\n" + "0 " * 24 + "\n"
    p = write("field.vtk", head % "ASCII" + cube8 + "CELL_DATA 1\nFIELD FieldData 1\n"
              "Momentum 3 200000000000000 float\n0 1 2\n")
    refused("legacy .vtk with a FIELD array of 2e14 tuples",
            ["field.vtk", "the FIELD array Momentum claims 2e+14 tuples of 3 values"], "stats", p)
    p = write("scalars.vtk", (head % "BINARY" + "DIMENSIONS 2 2 2\nPOINTS 8 float\n").encode()
              + b"\0" * 96 + b"\nPOINT_DATA 8\nSCALARS s float 100000000\nLOOKUP_TABLE default\n"
              + b"\0" * 32)
    refused("binary legacy .vtk with SCALARS of 1e8 components",
            ["scalars.vtk", "POINT_DATA SCALARS claims 8 tuples of 100000000 values"], "stats", p)
    p = write("lut.vtk", head % "ASCII" + cube8 + "POINT_DATA 8\nSCALARS s float 1\n"
              "LOOKUP_TABLE t\n0 1 2 3 4 5 6 7\nLOOKUP_TABLE t 1000000000\n0 0 0 1\n")
    refused("legacy .vtk with a LOOKUP_TABLE of 1e9 colours", ["lut.vtk", "LOOKUP_TABLE claims 1e+09 tuples of 4"],
            "stats", p)

    # A valid legacy file whose point data names an array field_1: VTK 9.2's information
    # pass read every word of the file and took any starting with "field" for a FIELD block
    # (SIGSEGV on this valid file); the loader's own pass stops at the dimensions.
    write("field-named.vtk", head % "ASCII" + "DIMENSIONS 2 2 2\nPOINTS 8 float\n" + cube +
          "POINT_DATA 8\nSCALARS field_1 float 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7\n")
    reads("legacy .vtk with a point array named field_1", tmp, 1, "field-named.vtk")

    # A .p3d names its files relative to its own folder: given as a bare name (from the
    # current folder), as a relative path from elsewhere, and gzipped (unpacked into TMPDIR,
    # which is another folder here). One 2x2x2 float grid, no record markers.
    sub = os.path.join(tmp, "p3d")
    os.makedirs(sub)
    xyz = struct.pack("<3i", 2, 2, 2) + struct.pack("<24f", *(
        [i & 1 for i in range(8)] + [i >> 1 & 1 for i in range(8)] + [i >> 2 for i in range(8)]))
    write(os.path.join(sub, "grid.xyz"), xyz)
    meta = '{"auto-detect-format": true, "filenames": [{"time": 0, "xyz": "grid.xyz"}]}\n'
    write(os.path.join(sub, "in.p3d"), meta)
    with gzip.open(os.path.join(sub, "packed.p3d.gz"), "wb") as f:
        f.write(meta.encode())
    reads(".p3d given as a bare name", sub, 1, "in.p3d")
    reads(".p3d given as a relative path", tmp, 1, "p3d/in.p3d")
    reads(".p3d.gz given as a bare name", sub, 1, "packed.p3d.gz")
    reads(".p3d.gz given as a relative path", tmp, 1, "p3d/packed.p3d.gz")
    reads(".p3d.gz given as an absolute path", "/", 1, os.path.join(sub, "packed.p3d.gz"))

    # The memory budget, on a valid grid: phx export writes one (8^3 cells, 729 points).
    good = os.path.join(tmp, "box.vts")
    rc, _, err, _ = run("export", "gen:warpedbox?n=8", "-o", good)
    check(rc == 0, "export writes a valid grid (%s)" % err.strip())
    for verb in ("stats", "sort"):
        refused("%s --max-memory 10K on a 729-point grid" % verb,
                ["box.vts", "needs", "the memory budget is 10 KB (--max-memory)"],
                verb, good, "--max-memory", "10K")
        rc, _, err, _ = run(verb, good, "--max-memory", "1G")
        check(rc == 0, "%s --max-memory 1G reads it (%s)" % (verb, err.strip()))
    refused("stats --max-memory 10K on a built-in grid",
            ["gen:warpedbox", "the memory budget is"], "stats", "gen:warpedbox?n=8",
            "--max-memory", "10K")
    refused("export --max-memory 10K", ["gen:warpedbox", "the memory budget is"], "export",
            "gen:warpedbox?n=8", "-o", os.path.join(tmp, "x.vts"), "--max-memory", "10K")
    for bad in ("0", "12X", "-5", "K", "99999999999G"):
        refused("--max-memory %s is refused" % bad, ["--max-memory", bad], "stats", good,
                "--max-memory", bad)
    rc, _, err, _ = run("stats", good, "--max-memory", "2M")
    check(rc == 0, "--max-memory 2M (suffix M) reads a 729-point grid (%s)" % err.strip())

    # A damaged PLOT3D file that fails an assertion inside VTK's reader (Debian builds VTK
    # with assertions on): the blunt fin's binary multi-grid file with block 1's coordinate
    # record marker 8 bytes short (the case a fuzzer of the loader found). The loader walks
    # the record markers first and names the bad one, before VTK reads.
    src = os.path.join(DATA, "plot3d-multiblock-bluntfin", "multi-bin.xyz") if DATA else ""
    marker_at = 27700
    if src and os.path.exists(src):
        data = bytearray(open(src, "rb").read())
        marker, = struct.unpack_from("<i", data, marker_at)
        check(marker == 27648, "multi-bin.xyz holds block 1's record marker 27648 at byte %d (%d)"
              % (marker_at, marker))
        if marker == 27648:
            struct.pack_into("<i", data, marker_at, marker - 8)
            p = write("damaged-marker.xyz", bytes(data))
            for verb in ("stats", "render"):
                refused("%s: a PLOT3D record marker that would fail VTK's assertion" % verb,
                        ["damaged-marker.xyz", "Fortran record", "damaged file"], verb, p,
                        *(["-o", os.path.join(tmp, "m.png")] if verb == "render" else []))
    else:
        print("SKIP: no ../shared/data/plot3d-multiblock-bluntfin/multi-bin.xyz: the damaged "
              "PLOT3D case is not run")

    # The inputs the loader's fuzzer found (Testing/Tools/fuzz_io_corpus/FORMAT, in fuzz_io's
    # input layout: byte 0 flags, 1 = gzip the first file, 2 = gzip the Q file; two length
    # bytes before the first of two files), each unpacked here and given to phx stats and
    # phx render: every one must be refused with one line, never a signal.
    corpus = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fuzz_io_corpus")
    names = {"xyz": ("in.xyz", None), "xyzq": ("in.xyz", "in.q"), "p3d": ("in.p3d", "grid.xyz"),
             "vts": ("in.vts", None), "vtk": ("in.vtk", None), "cgns": ("in.cgns", None)}
    for fmt in sorted(os.listdir(corpus)):
        for seed in sorted(os.listdir(os.path.join(corpus, fmt))):
            raw = open(os.path.join(corpus, fmt, seed), "rb").read()
            flags, raw = raw[0], raw[1:]
            first, second = names[fmt]
            parts = [raw]
            if second:
                n = min(raw[0] | raw[1] << 8, len(raw) - 2)
                parts = [raw[2:2 + n], raw[2 + n:]]
            d = os.path.join(tmp, "found-%s-%s" % (fmt, seed))
            os.makedirs(d)
            files = []
            for k, (name, body) in enumerate(zip((first, second), parts)):
                gz = flags & (1 << k) and (k == 0 or fmt == "xyzq")
                files.append(write(os.path.join(d, name + (".gz" if gz else "")),
                                   gzip.compress(body) if gz else body))
            args = [files[0]] + (["--q", files[1]] if fmt == "xyzq" else [])
            refused("fuzz_io_corpus/%s/%s: stats" % (fmt, seed), [],
                    "stats", *args)
            refused("fuzz_io_corpus/%s/%s: render" % (fmt, seed), [],
                    "render", *args, "-o", os.path.join(d, "out.png"))

    print("%d failed" % len(FAILS))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
