"""The Caustic Design workbench for FreeCAD 0.20: set up a scene from a target image, design
the surface in the background, insert it as a native B-spline face or solid, export STEP/STL
and run a tolerance report. The engine is the caustic Python module; everything here that
does not need the GUI runs under freecadcmd as well (tests/plugin/freecad/).
"""
import os

ICON_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "icons")


def icon(name):
    return os.path.join(ICON_DIR, name)
