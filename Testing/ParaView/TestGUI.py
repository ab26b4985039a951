"""TestGUI.py - the plugin in the ParaView GUI (paraview --script), with a screenshot.

Run with /usr/bin/python3 under an X server (xvfb-run). It starts `paraview` with a fresh
settings folder (no welcome dialog) and this file as its --script; in the GUI the script
loads the plugin, opens the combustor with the PLOT3D reader, picks "Projected
Hexahedra", colours by Density and renders, then checks the display's statistics through
the plugin's Python module (every cell of the combustor classified) and writes its
verdict to a file. This harness waits for
the verdict, grabs the screen (PHX_TEMP/ParaViewGUI.png: the toolbar's representation
list, the view) and closes the GUI; the test fails on a missing or bad verdict or on an
error in the GUI's output.
Environment: PHX_PLUGIN, PHX_DATA_DIR, PHX_TEMP. Exit code 0 pass, 1 fail, 125 skip.
"""
import os
import shutil
import subprocess
import sys
import time

TEMP = os.environ.get("PHX_TEMP", ".")
VERDICT = os.path.join(TEMP, "gui-verdict.txt")


def in_gui():
    """The part that runs inside the GUI (paraview --script)."""
    from paraview import simple as pv
    data = os.path.join(os.environ["PHX_DATA_DIR"], "combustor")
    pv.LoadPlugin(os.environ["PHX_PLUGIN"], remote=False, ns=globals())
    reader = pv.PLOT3DReader(FileName=os.path.join(data, "combxyz.bin"),
                             QFileName=[os.path.join(data, "combq.bin")])
    pv.SetActiveSource(reader)
    display = pv.Show(reader)
    display.SetRepresentationType("Projected Hexahedra")
    pv.ColorBy(display, ("POINTS", "Density"))
    view = pv.GetActiveView()
    view.ResetCamera()
    pv.Render(view)
    # The plugin's Python module, imported in the GUI's own Python; statistics() of the
    # active source's display in the active view.
    import projected_hexahedra_paraview
    import phxparaview
    stats = projected_hexahedra_paraview.statistics()
    # Every cell of the combustor: classified, culled, or drawn by its centres (a face seen
    # nearly edge-on).
    classified, drawn = phxparaview.cells_accounted(stats)
    ok = display.Representation == "Projected Hexahedra" and drawn == 43008 and classified > 0
    with open(VERDICT, "w") as f:
        f.write("%s: representation %s, %d cells classified, %d drawn by their centres, of %d\n" % (
            "ok" if ok else "FAIL", display.Representation, classified, stats["centre_cells"], drawn))


def harness():
    paraview = shutil.which("paraview")
    if not paraview or not os.path.isdir(os.environ.get("PHX_DATA_DIR", "")):
        print("skip: no paraview GUI or no data directory")
        return 125
    try:
        from PIL import ImageGrab
    except ImportError:
        ImageGrab = None
    home = os.path.join(TEMP, "home")
    settings = os.path.join(home, ".config", "ParaView")
    os.makedirs(settings, exist_ok=True)
    for name in ("ParaView5.11.ini", "ParaView5.11.0.ini"):
        with open(os.path.join(settings, name), "w") as f:
            f.write("[General]\nGeneralSettings.ShowWelcomeDialog=false\n")
    if os.path.exists(VERDICT):
        os.remove(VERDICT)
    log_path = os.path.join(TEMP, "paraview.log")
    env = dict(os.environ, HOME=home, PHX_GUI_CHILD="1")
    gui = subprocess.Popen([paraview, "-geometry", "1280x1024+0+0",
                            "--script=" + os.path.abspath(__file__)],
                           stdout=open(log_path, "w"), stderr=subprocess.STDOUT, env=env)
    deadline = time.time() + 120
    while time.time() < deadline and gui.poll() is None and not os.path.exists(VERDICT):
        time.sleep(0.5)
    time.sleep(3)  # the event loop draws the panels and the view
    shot = os.path.join(TEMP, "ParaViewGUI.png")
    if ImageGrab is not None and gui.poll() is None:
        ImageGrab.grab(xdisplay=os.environ.get("DISPLAY")).save(shot)
    gui.terminate()
    try:
        gui.wait(timeout=30)
    except subprocess.TimeoutExpired:
        gui.kill()
    log = open(log_path).read()
    verdict = open(VERDICT).read().strip() if os.path.exists(VERDICT) else "FAIL: no verdict"
    print(verdict)
    # Errors while the GUI ran (its own teardown on SIGTERM is not ours: cut there).
    errors = [l for l in log.split("Signal: SIGTERM")[0].splitlines() if "ERR|" in l]
    print("%s: the GUI's output has no error%s" % ("ok" if not errors else "FAIL",
                                                 "" if not errors else ": " + errors[0]))
    if ImageGrab is not None:
        print("%s: screenshot %s" % ("ok" if os.path.isfile(shot) else "FAIL", shot))
    ok = verdict.startswith("ok") and not errors and (ImageGrab is None or os.path.isfile(shot))
    return 0 if ok else 1


if os.environ.get("PHX_GUI_CHILD") == "1":
    in_gui()
elif __name__ == "__main__":
    sys.exit(harness())
