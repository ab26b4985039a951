"""The installed ParaView plugin loads from PV_PLUGIN_PATH alone (install.consumer).

    PV_PLUGIN_PATH=PREFIX/lib/paraview-5.11/plugins/ProjectedHexahedra pvpython check_plugin.py PREFIX

ParaView loads every plugin of PV_PLUGIN_PATH at start-up; this checks that
ProjectedHexahedra is among the loaded ones and comes from PREFIX. Exit 0 pass, 1 fail.
"""
import os
import sys

from paraview import servermanager


def main():
    prefix = os.path.realpath(sys.argv[1])
    info = servermanager.vtkSMProxyManager.GetProxyManager().GetPluginManager().GetLocalInformation()
    for i in range(info.GetNumberOfPlugins()):
        if info.GetPluginName(i) != "ProjectedHexahedra":
            continue
        where = os.path.realpath(info.GetPluginFileName(i))
        if info.GetPluginLoaded(i) and where.startswith(prefix + os.sep):
            print("ok: plugin ProjectedHexahedra loaded from %s" % where)
            return 0
        print("FAIL: plugin ProjectedHexahedra: loaded %s, from %s" % (info.GetPluginLoaded(i), where))
        return 1
    print("FAIL: no plugin ProjectedHexahedra loaded from PV_PLUGIN_PATH")
    return 1


if __name__ == "__main__":
    sys.exit(main())
