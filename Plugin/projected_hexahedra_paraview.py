"""projected_hexahedra_paraview: the Python side of the ParaView plugin "Projected
Hexahedra" (ProjectedHexahedra.so), which embeds it.

ParaView registers the module with its importer in every process that loads the plugin,
so it imports in pvpython, pvbatch and the GUI's Python shell once the plugin is loaded
there:

    from paraview.simple import *
    LoadPlugin("/path/to/ProjectedHexahedra.so", remote=False, ns=globals())
    import projected_hexahedra_paraview

In a client-server session load the plugin on both sides (LoadPlugin with remote=True,
then remote=False): the module comes with the client's copy, and statistics() reads the
server's representation.
"""
from paraview import servermanager

REPRESENTATION = "Projected Hexahedra"


def statistics(display=None, view=None):
    """The last render of a "Projected Hexahedra" display, as a dict.

    display: the display (what Show returns); by default the display of the active
    source in view, by default the active view. The numbers are those of the process
    that renders it: this one in pvpython and pvbatch (each rank its own with pvbatch
    --symmetric), the server's first rank in a client-server session. Render first: this
    reports the last render and renders nothing.

    Keys:
      every statistic of the mapper under its name, int unless said: "cells" (of the
        structured blocks drawn), "skipped_blocks" (blocks the mapper left out),
        "culled_empty", "culled_frustum", "subpixel_culled" (cells whose projected box holds
        no pixel centre), "centre_cells" (cells a few pixel centres wide, drawn by the
        exact segment at each centre, without a case), "summed_centres" (absorption:
        their centres summed on the CPU into one image, not drawn), "sliver_cells" (cells
        with a face seen nearly edge-on, drawn by their centres for it), "sliver_fan_cells"
        (such cells too large on screen for that, drawn by their fans: a warning says so), "behind_eye", "fan_fallbacks", "tets_emitted",
        "triangles", "fragments", "sort_mode" (str: "none", "centroid", "mpvo",
        "exact"), "layers", "cycles_broken", "edges", "abuffer_edges";
      "cases": {case: cells} (int), the paper's cases in the order of its results table:
        degenerate, nonconvex, standard, alt_a, alt_b, alt_c, alt_d, count2, count4,
        count0, unclassified; with the culled cells and "centre_cells" they add up to
        "cells";
      "seconds": {phase: seconds} (float): gather, upload, sort, classify, draw, read,
        composite, total; and with ParallelRendering "Distributed (exact order)" on
        several ranks, redistribute (the last exchange of the regions' cells, once per
        data change);
      with those regions: "region_cells" (this rank's share: the cells whose centre lies
        in its region), "held_cells" (its share and its halo), "held_blocks";
      "warnings": [str], what the representation warns about now (why nothing is drawn,
        the blocks it leaves out, ranks whose pieces overlap);
      "unusable_reason": str, why nothing is drawn ("" when the input is drawable).
    Before the first render, or where nothing was drawn, the mapper's statistics are
    absent and "cases" and "seconds" are empty.

    Raises ValueError when there is no such display, or its representation is not
    "Projected Hexahedra".
    """
    if display is None:
        from paraview import simple
        source = simple.GetActiveSource()
        view = view or simple.GetActiveView()
        display = servermanager.GetRepresentation(source, view) if source and view else None
        if display is None:
            raise ValueError("statistics(): no display of the active source in the active view")
    if display.GetXMLName() != "ProjectedHexahedraRepresentation":
        chosen = display.GetProperty("Representation")
        chosen = chosen.GetData() if chosen is not None else display.GetXMLName()
        if chosen != REPRESENTATION:
            raise ValueError("statistics(): the display's representation is %r, not %r"
                             % (chosen, REPRESENTATION))

    # The display's own information properties are this process's, which in a
    # client-server session draws nothing; this proxy reads them where it renders.
    reader = servermanager.misc.ProjectedHexahedraStatistics(Representation=display)
    reader.UpdatePropertyInformation()

    def elements(name):
        prop = reader.SMProxy.GetProperty(name)
        return [prop.GetElement(i) for i in range(prop.GetNumberOfElements())]

    pairs = elements("LastRenderStatistics")
    values = dict(zip(pairs[0::2], pairs[1::2]))
    result = {"cases": {}, "seconds": {}}
    for name in elements("CaseNames"):
        if name in values:
            result["cases"][name] = int(values.pop(name))
    suffix = "_seconds"  # the mapper's phase times are "<phase>_seconds"
    for name in [n for n in values if n.endswith(suffix)]:
        result["seconds"][name[:-len(suffix)]] = float(values.pop(name))
    for name, text in values.items():
        result[name] = _number(text)
    result["warnings"] = elements("Warnings")
    reason = elements("UnusableReason")
    result["unusable_reason"] = reason[0] if reason else ""
    return result


def _number(text):
    """A statistic's text (written with every digit a double has) as an int, a float or,
    for names such as sort_mode, the text itself."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text
