"""TestClientServer.py - "Projected Hexahedra" in a client-server session (pvpython + pvserver).

Starts a pvserver on a free port, connects pvpython to it, loads the plugin on both sides
(it is required on client and server), and renders gen:shell (`phx export` .vts, read by
the server) in absorption only with remote rendering: the server draws, the client shows
its image. Checks that the client's screenshot is the serial display 1 - exp(-tau) of
`phx render --method hex` (the same GPU compositor), within the bounds of ParaView's
8-bit compositing, and that projected_hexahedra_paraview.statistics() (the module the
client's copy of the plugin brings) gives the server's statistics (case counts, phase
times, why nothing is drawn), where the display's own information properties are the
client's, which draws nothing.
Environment: PHX_PLUGIN, PHX_TOOL, PHX_TEMP. Exit code 0 pass, 1 fail.
"""
import os
import socket
import subprocess
import sys
import time

import numpy as np

from paraview import simple as pv

import phxparaview
import phxtest
from phxtest import check

WIDTH, HEIGHT = 240, 180
PLUGIN = os.environ.get("PHX_PLUGIN", "")
PHX = os.environ.get("PHX_TOOL", "")
TEMP = os.environ.get("PHX_TEMP", ".")


def free_port():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def start_server(port):
    """pvserver on PORT, its output in PHX_TEMP/pvserver.log, once it accepts connections
    (or None after 60 s)."""
    log = os.path.join(TEMP, "pvserver.log")
    server = subprocess.Popen(["pvserver", "--server-port=%d" % port, "--timeout=5"],
                              stdout=open(log, "w"), stderr=subprocess.STDOUT)
    deadline = time.time() + 60
    while time.time() < deadline and server.poll() is None:
        if "Accepting connection" in open(log).read():
            return server
        time.sleep(0.2)
    server.kill()
    return None


def server_log():
    with open(os.path.join(TEMP, "pvserver.log")) as f:
        return f.read()


def main():
    vts = os.path.join(TEMP, "shell.vts")
    phxtest.run_phx(PHX, ["export", "gen:shell", "-o", vts])
    port = free_port()
    server = start_server(port)
    if not check(server is not None, "pvserver started on port %d" % port):
        return 1
    pv.Connect("localhost", port)
    pv.LoadPlugin(PLUGIN, remote=True, ns=globals())   # the server
    pv.LoadPlugin(PLUGIN, remote=False, ns=globals())  # this client
    view = phxparaview.new_view(WIDTH, HEIGHT)
    view.RemoteRenderThreshold = 0  # always render on the server
    display = pv.Show(pv.XMLStructuredGridReader(FileName=[vts]), view)
    display.SetRepresentationType("Projected Hexahedra")
    phxparaview.use_model(display, "absorption")
    phxparaview.set_camera(view, *phxparaview.SHELL_CAMERA)
    shot = os.path.join(TEMP, "client-server.png")
    pv.SaveScreenshot(shot, view, ImageResolution=[WIDTH, HEIGHT])

    args = phxparaview.view_camera_args(view, (WIDTH, HEIGHT))
    tau = phxtest.reference(PHX, vts, ["--model", "xray", "--quantity", "optical-depth",
                                       "--extinction-array", "kappa"] + args,
                            method="hex")[..., 0]
    want = np.clip(np.round(255.0 * (1.0 - np.exp(-tau))), 0, 255)
    got = phxtest.read_png(shot)[..., 0].astype(np.float64)
    diff = np.abs(got - want)
    level, wrong = float(diff.max()), float((diff > 2).mean())
    # The server's image goes through IceT as in parallel (README, "In parallel"):
    # the same bounds as plugin.mpi.absorption's.
    check(want.max() > 100 and wrong <= 0.01 and level <= 24,
          "the client shows the server's image: %.2f%% of the pixels off the serial "
          "display by more than 2 levels (<= 1%%), max %d (<= 24)" % (100 * wrong, level))
    # The display's own information properties are the client's, which draws nothing;
    # statistics() reads the server's.
    display.UpdatePropertyInformation()
    own = list(display.GetProperty("LastRenderCaseCounts"))
    stats = phxparaview.statistics(display)
    cases, seconds = stats["cases"], stats["seconds"]
    classified, accounted = phxparaview.cells_accounted(stats)
    check(own == [] and len(cases) == 11 and accounted == 768 == stats.get("cells") and
          classified > 0 and len(seconds) == 8 and seconds.get("total", 0) > 0,
          "statistics(): the server accounted for %d cells (768: gen:shell's; %d classified), "
          "%.3f s; the client's own case counts are empty (%r)" % (
              accounted, classified, seconds.get("total", -1), own))
    # And why nothing is drawn, as the server sees it: no extinction array.
    display.ExtinctionArray = ["CELLS", ""]
    pv.Render(view)
    stats = phxparaview.statistics(display)
    check("needs an extinction array" in stats["unusable_reason"] and stats["cases"] == {},
          "statistics(): the unusable reason from the server (%r), no statistics left" % (
              stats["unusable_reason"][:80]))
    # The server ends by itself when this client disconnects (pvserver serves one client;
    # stopping it first would leave this client's teardown writing to a closed socket).
    # --timeout bounds it otherwise.
    return phxtest.exit_code()


if __name__ == "__main__":
    code = main()
    pv.Disconnect()  # see TestRepresentation.py: ParaView's teardown with a live session
    sys.exit(code)
