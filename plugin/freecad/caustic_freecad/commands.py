"""The workbench's commands (registered with FreeCADGui when imported)."""
import os

import FreeCAD
import FreeCADGui
from PySide2 import QtWidgets

import caustic

from . import document, icon, panels, scene_object


def _selected(test):
    for obj in FreeCADGui.Selection.getSelection():
        if test(obj):
            return obj
    return None


def _selected_scene():
    doc = FreeCAD.ActiveDocument
    obj = _selected(scene_object.is_scene)
    if obj is None and doc is not None:
        scenes = document.scene_objects(doc)
        obj = scenes[0] if len(scenes) == 1 else None
    return obj


def _selected_design():
    return _selected(lambda o: document.design_folder_of(o) is not None)


def _warn(title, text):
    QtWidgets.QMessageBox.warning(FreeCADGui.getMainWindow(), title, text)


class NewScene:
    def GetResources(self):
        return {"Pixmap": icon("scene.svg"), "MenuText": "New caustic scene",
                "ToolTip": "Set up a scene from a target image: light, aperture, distances, "
                           "material"}

    def IsActive(self):
        return FreeCADGui.Control.activeDialog() is False

    def Activated(self):
        doc = FreeCAD.ActiveDocument or FreeCAD.newDocument("Caustic")
        FreeCADGui.Control.showDialog(panels.ScenePanel(doc))


class Design:
    def GetResources(self):
        return {"Pixmap": icon("design.svg"), "MenuText": "Design surface",
                "ToolTip": "Design the surface of the selected caustic scene in the "
                           "background (progress, cancel), then insert it"}

    def IsActive(self):
        return _selected_scene() is not None and FreeCADGui.Control.activeDialog() is False

    def Activated(self):
        FreeCADGui.Control.showDialog(panels.DesignPanel(_selected_scene()))


class InsertDesign:
    def GetResources(self):
        return {"Pixmap": icon("insert.svg"), "MenuText": "Insert design folder",
                "ToolTip": "Insert a design folder (caustic design -o DIR) as a native B-spline "
                           "face"}

    def IsActive(self):
        return True

    def Activated(self):
        folder = QtWidgets.QFileDialog.getExistingDirectory(
            FreeCADGui.getMainWindow(), "Design folder (with surface.json and scene.json)")
        if not folder:
            return
        doc = FreeCAD.ActiveDocument or FreeCAD.newDocument("Caustic")
        try:
            document.insert_design(doc, folder)
        except Exception as e:
            _warn("Insert design folder", panels._error_text(e))
            return
        FreeCADGui.SendMsgToActiveView("ViewFit")


class Export:
    FILTERS = "STEP (*.step *.stp);;STL (*.stl);;IGES (*.iges *.igs);;OBJ (*.obj);;PLY (*.ply)"

    def GetResources(self):
        return {"Pixmap": icon("export.svg"), "MenuText": "Export STEP/STL",
                "ToolTip": "Export the selected designed surface: exact B-spline STEP/IGES, "
                           "watertight STL, with a manufacturability report"}

    def IsActive(self):
        return caustic.has_cad and _selected_design() is not None

    def Activated(self):
        obj = _selected_design()
        folder = document.design_folder_of(obj)
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            FreeCADGui.getMainWindow(), "Export", os.path.join(folder, "part.step"), self.FILTERS)
        if not path:
            return
        ext = os.path.splitext(path)[1].lower()
        key = {".step": "step", ".stp": "step", ".stl": "stl", ".iges": "iges", ".igs": "iges",
               ".obj": "obj", ".ply": "ply"}.get(ext)
        if key is None:
            _warn("Export", "expected a .step, .stl, .iges, .obj or .ply file name")
            return
        scene = caustic.load_scene(os.path.join(folder, "scene.json"))
        surface = caustic.load_surface(os.path.join(folder, "surface.json"))
        try:
            report = caustic.export(surface, scene, **{key: path},
                                    report=os.path.splitext(path)[0] + "_report.json",
                                    solid=getattr(obj, "Part", "face") != "face")
        except Exception as e:
            _warn("Export", panels._error_text(e))
            return
        part = report["part"]
        text = "Wrote %s\n%s, volume %.1f mm³, thickness %.3g mm" % (
            path, part["kind"], part["volume_mm3"], part["thickness_mm"])
        if report["warnings"]:
            text += "\n\nWarnings:\n" + "\n".join(report["warnings"])
        FreeCAD.Console.PrintMessage("caustic: " + text.replace("\n", "; ") + "\n")
        QtWidgets.QMessageBox.information(FreeCADGui.getMainWindow(), "Export", text)


class Tolerance:
    def GetResources(self):
        tip = ("Monte Carlo milling-tolerance study of the selected design, with an HTML "
               "report")
        if not caustic.has_tolerance:
            tip += " (not in this build)"
        return {"Pixmap": icon("tolerance.svg"), "MenuText": "Tolerance report", "ToolTip": tip}

    def IsActive(self):
        return (caustic.has_tolerance and _selected_design() is not None
                and FreeCADGui.Control.activeDialog() is False)

    def Activated(self):
        FreeCADGui.Control.showDialog(panels.TolerancePanel(_selected_design()))


COMMANDS = {
    "Caustic_NewScene": NewScene(),
    "Caustic_Design": Design(),
    "Caustic_InsertDesign": InsertDesign(),
    "Caustic_Export": Export(),
    "Caustic_Tolerance": Tolerance(),
}
NAMES = list(COMMANDS)

for _name, _command in COMMANDS.items():
    FreeCADGui.addCommand(_name, _command)
