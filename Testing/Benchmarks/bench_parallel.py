#!/usr/bin/python3
"""bench_parallel.py [--ranks N] [--markdown OUT.md] - what ParaView's parallel compositing
does to translucent images: the same scene saved by pvbatch on 1 rank and by
`mpiexec -n N pvbatch --symmetric`, screenshot against screenshot.

Scenes (240x180, black background, fixed camera):
  phx-absorption  gen:shell (`phx export`), "Projected Hexahedra", Absorption only (kappa)
  phx-emission    the same, Emission + absorption (kappa, emission)
  pv-volume       ParaView's Wavelet as ParaView's own "Volume" representation (RTData)
  pv-surface      the Wavelet as "Surface" (opaque: depth compositing, the control)
Every scene reads its data with ParaView's readers/sources, which split it across the
ranks. Reported: the largest difference in 8-bit levels and the share of pixels off by
more than 2 levels. Needs an X display (xvfb-run -a), the build's plugin and phx:
    xvfb-run -a /usr/bin/python3 Testing/Benchmarks/bench_parallel.py --build build
"""
import argparse
import os
import subprocess
import sys
import tempfile

SCENES = ["phx-absorption", "phx-emission", "pv-volume", "pv-surface"]
WIDTH, HEIGHT = 240, 180


def worker(scene, shot, vts, plugin):
    from paraview import simple as pv
    import phxparaview
    view = phxparaview.new_view(WIDTH, HEIGHT)
    if scene.startswith("phx-"):
        pv.LoadPlugin(plugin, remote=False, ns=globals())
        display = pv.Show(pv.XMLStructuredGridReader(FileName=[vts]), view)
        display.SetRepresentationType("Projected Hexahedra")
        phxparaview.use_model(display, scene[len("phx-"):])
        phxparaview.set_camera(view, *phxparaview.SHELL_CAMERA)
    else:
        display = pv.Show(pv.Wavelet(), view)
        display.SetRepresentationType("Volume" if scene == "pv-volume" else "Surface")
        pv.ColorBy(display, ("POINTS", "RTData"))
        phxparaview.set_camera(view, (40.0, -50.0, 45.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    pv.SaveScreenshot(shot, view, ImageResolution=[WIDTH, HEIGHT])
    pv.Disconnect()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--markdown")
    ap.add_argument("--worker", nargs=4, metavar=("SCENE", "PNG", "VTS", "PLUGIN"))
    args = ap.parse_args()
    if args.worker:
        worker(*args.worker)
        return None  # no sys.exit under pvbatch --symmetric (see TestParallel.py)
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "Python"))
    import numpy as np
    import phxtest
    plugin = os.path.abspath(os.path.join(
        args.build, "lib/paraview-5.11/plugins/ProjectedHexahedra/ProjectedHexahedra.so"))
    phx = os.path.abspath(os.path.join(args.build, "bin/phx"))
    here = os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               PYTHONPATH=":".join([os.path.abspath(os.path.join(args.build,
                                                                 "lib/python3/dist-packages")),
                                    os.path.join(here, "..", "ParaView"),
                                    os.path.join(here, "..", "Python")]))
    rows = ["| scene | ranks | max difference (levels) | pixels off by > 2 levels |",
            "|---|---|---|---|"]
    with tempfile.TemporaryDirectory(prefix="bench_parallel-") as tmp:
        vts = os.path.join(tmp, "shell.vts")
        phxtest.run_phx(phx, ["export", "gen:shell", "-o", vts])
        me = os.path.abspath(__file__)
        for scene in SCENES:
            shots = []
            for ranks in (1, args.ranks):
                shot = os.path.join(tmp, "%s-%d.png" % (scene, ranks))
                cmd = ["pvbatch", "--symmetric", me, "--worker", scene, shot, vts, plugin]
                if ranks > 1:
                    cmd = ["mpiexec", "-n", str(ranks)] + cmd
                r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
                if not os.path.isfile(shot):
                    print("%s on %d rank(s) failed (exit %d):\n%s" % (
                        scene, ranks, r.returncode, r.stderr[-2000:]), file=sys.stderr)
                shots.append(shot)
            if not all(os.path.isfile(s) for s in shots):
                rows.append("| %s | %d | (failed) | |" % (scene, args.ranks))
                continue
            a, b = (phxtest.read_png(s)[..., :3].astype(np.float64) for s in shots)
            d = np.abs(a - b).max(axis=2)
            rows.append("| %s | %d | %d | %.2f%% |" % (scene, args.ranks, d.max(),
                                                      100 * (d > 2).mean()))
            print(rows[-1], flush=True)
    text = "\n".join(rows) + "\n"
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    code = main()
    if code is not None:
        sys.exit(code)
