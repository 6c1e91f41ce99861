"""A session in FreeCAD's GUI (run under Xvfb): the Caustic Design workbench activates and
shows its commands; a scene is set up from a target image in the scene panel, designed in
the background from the design panel, and inserted with its caustic on the receiver; the
Export and Insert commands run with their file dialogs answered; when the module has the
tolerance study, the tolerance panel runs one (CAUSTIC_GUI_TRIALS trials, default 8).

  HOME=<home with the workbench> xvfb-run -a freecad gui_session.py

Environment: CAUSTIC_GUI_TARGET (the target image; required), CAUSTIC_GUI_PARAMS (JSON of
scene parameters over small defaults), CAUSTIC_GUI_SHOTS (a folder: save screenshots there),
CAUSTIC_GUI_RESULT (a JSON file for the checks' results). Exits 0 when every check passed,
1 otherwise (os._exit: FreeCAD's GUI would not pass the code on).
"""
import json
import os
import sys
import traceback

import FreeCAD
import FreeCADGui
from PySide2 import QtCore, QtWidgets

checks = {}
state = {}


def check(name, ok):
    checks[name] = bool(ok)
    print("check %-40s %s" % (name, "ok" if ok else "FAILED"), flush=True)


def finish(code=None):
    if code is None:
        code = 0 if checks and all(checks.values()) else 1
    if os.environ.get("CAUSTIC_GUI_RESULT"):
        with open(os.environ["CAUSTIC_GUI_RESULT"], "w") as f:
            json.dump(checks, f, indent=1)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def guarded(step):
    def run():
        try:
            step()
        except Exception:
            traceback.print_exc()
            finish(1)
    return run


def shot(name, width=1100, height=760, tab=None):
    """The main window as the user sees it. Qt's grab() leaves the OpenGL 3D view blank, so
    the view is rendered by FreeCAD (saveImage) and painted into its place."""
    folder = os.environ.get("CAUSTIC_GUI_SHOTS")
    if not folder:
        return
    from PySide2 import QtGui
    mw = FreeCADGui.getMainWindow()
    mw.resize(width, height)
    docks = [d for d in mw.findChildren(QtWidgets.QDockWidget) if d.isVisible()
             and d.windowTitle() == "Combo View"]
    if docks:
        mw.resizeDocks(docks, [360], QtCore.Qt.Horizontal)
    if tab is not None:
        for t in mw.findChildren(QtWidgets.QTabWidget, "combiTab"):
            t.setCurrentIndex(tab)
    for _ in range(5):
        QtWidgets.QApplication.processEvents()
    picture = mw.grab()
    gl = ("QOpenGLWidget", "QGLWidget", "QuarterWidget", "SIM::Coin3D::Quarter::QuarterWidget")
    views = [w for w in mw.findChildren(QtWidgets.QWidget)
             if w.metaObject().className() in gl and w.isVisible()]
    if views and FreeCADGui.ActiveDocument:
        view = max(views, key=lambda w: w.width() * w.height())
        tmp = os.path.join(folder, ".view.png")
        FreeCADGui.ActiveDocument.ActiveView.saveImage(tmp, view.width(), view.height(),
                                                       "Current")
        painter = QtGui.QPainter(picture)
        painter.drawImage(view.mapTo(mw, QtCore.QPoint(0, 0)), QtGui.QImage(tmp))
        painter.end()
        os.remove(tmp)
    picture.save(os.path.join(folder, name))


def later(ms, step):
    QtCore.QTimer.singleShot(ms, guarded(step))


def start():
    FreeCADGui.activateWorkbench("CausticDesignWorkbench")
    check("workbench active", FreeCADGui.activeWorkbench().MenuText == "Caustic Design")
    from caustic_freecad import commands
    check("commands registered", all(n in FreeCADGui.listCommands() for n in commands.NAMES))
    bars = [b.windowTitle() for b in FreeCADGui.getMainWindow().findChildren(QtWidgets.QToolBar)]
    check("toolbar shown", "Caustic Design" in bars)
    doc = FreeCAD.newDocument("Caustic")
    for sub in FreeCADGui.getMainWindow().findChildren(QtWidgets.QMdiSubWindow):
        if sub.windowTitle().startswith("Start page"):
            sub.close()
    FreeCADGui.runCommand("Caustic_NewScene")
    check("new scene opens its panel", FreeCADGui.Control.activeDialog())
    FreeCADGui.Control.closeDialog()

    from caustic_freecad import panels
    params = {"control_points": 8, "resolution_x": 24, "resolution_y": 24,
              "samples_per_patch": 64, "iterations": 30}
    params.update(json.loads(os.environ.get("CAUSTIC_GUI_PARAMS", "{}")))
    panel = panels.ScenePanel(doc)
    panel.image.setText(os.environ["CAUSTIC_GUI_TARGET"])
    widgets = {"control_points": panel.cp, "resolution_x": panel.resx,
               "resolution_y": panel.resy, "samples_per_patch": panel.samples,
               "iterations": panel.iterations, "receiver_z": panel.rz, "light_z": panel.light_z,
               "receiver_width": panel.rw, "receiver_height": panel.rh,
               "aperture_width": panel.aw, "aperture_height": panel.ah}
    for key, value in params.items():
        widgets[key].setValue(value)
    FreeCADGui.Control.showDialog(panel)
    state["panel"] = panel
    later(500, scene_panel_shown)


def scene_panel_shown():
    shot("freecad_scene_panel.png")
    panel = state["panel"]
    check("scene panel accepts", panel.accept())
    from caustic_freecad import document
    (scene,) = document.scene_objects(FreeCAD.ActiveDocument)
    state["scene"] = scene
    check("target shown on the receiver",
          FreeCAD.ActiveDocument.getObject(scene.Name + "Target") is not None)
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(scene)
    FreeCADGui.ActiveDocument.ActiveView.viewIsometric()
    FreeCADGui.SendMsgToActiveView("ViewFit")
    later(300, scene_made)


def scene_made():
    shot("freecad_scene.png", tab=0)
    scene = state["scene"]
    check("design command active", FreeCADGui.Command.get("Caustic_Design").isActive())
    from caustic_freecad import panels
    design = panels.DesignPanel(scene)
    FreeCADGui.Control.showDialog(design)
    state["design"] = design
    design.start()
    check("design starts in the background", design.job is not None and not design.job.done)
    later(200, wait_for_design)


def wait_for_design():
    design = state["design"]
    if design.job.done and not design.timer.isActive():
        check("design finished", design.job.error is None and design.job.result is not None)
        doc = FreeCAD.ActiveDocument
        surfaces = [o for o in doc.Objects if hasattr(o, "DesignFolder")]
        check("surface inserted", len(surfaces) == 1 and surfaces[0].Shape.isValid())
        check("caustic shown on the receiver", doc.getObject("Caustic") is not None)
        FreeCADGui.Control.closeDialog()
        state["scene"].ViewObject.Visibility = False
        if surfaces:
            surfaces[0].ViewObject.ShapeColor = (0.55, 0.75, 1.0)
            surfaces[0].ViewObject.Transparency = 40
            FreeCADGui.Selection.clearSelection()
            FreeCADGui.Selection.addSelection(surfaces[0])
        check("export command active", FreeCADGui.Command.get("Caustic_Export").isActive())
        FreeCADGui.ActiveDocument.ActiveView.viewIsometric()
        FreeCADGui.SendMsgToActiveView("ViewFit")
        later(300, designed)
        return
    if "progress_shot" not in state and design.job.fraction > 0.4:
        state["progress_shot"] = True
        shot("freecad_design_running.png")
    later(100, wait_for_design)


def designed():
    # The selection's highlight would hide the surface's colour in the picture.
    FreeCADGui.Selection.clearSelection()
    shot("freecad_designed.png", tab=0)
    commands_with_dialogs()
    import caustic
    if not caustic.has_tolerance:
        finish()
        return
    doc = FreeCAD.ActiveDocument
    surface = [o for o in doc.Objects if hasattr(o, "DesignFolder")][0]
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(surface)
    check("tolerance command active", FreeCADGui.Command.get("Caustic_Tolerance").isActive())
    from caustic_freecad import panels
    panel = panels.TolerancePanel(surface, open_report=False)
    panel.trials.setValue(int(os.environ.get("CAUSTIC_GUI_TRIALS", "8")))
    FreeCADGui.Control.showDialog(panel)
    state["tolerance"] = panel
    panel.start()
    later(200, wait_for_tolerance)


def commands_with_dialogs():
    """Export STEP/STL and Insert design folder as the user runs them, with their file dialogs
    answered (and the message box they end with closed)."""
    doc = FreeCAD.ActiveDocument
    (surface,) = [o for o in doc.Objects if hasattr(o, "DesignFolder")]
    step = os.path.join(surface.DesignFolder, "gui_part.step")
    dialogs = QtWidgets.QFileDialog, QtWidgets.QMessageBox
    saved = (dialogs[0].getSaveFileName, dialogs[0].getExistingDirectory, dialogs[1].information,
             dialogs[1].warning)
    warnings = []
    try:
        dialogs[0].getSaveFileName = staticmethod(lambda *a, **k: (step, ""))
        dialogs[0].getExistingDirectory = staticmethod(lambda *a, **k: surface.DesignFolder)
        dialogs[1].information = staticmethod(lambda *a, **k: None)
        # A command that fails says so in a modal warning: record it instead of blocking.
        dialogs[1].warning = staticmethod(lambda parent, title, text, *a, **k:
                                          warnings.append("%s: %s" % (title, text)))
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(surface)
        FreeCADGui.runCommand("Caustic_Export")
        import Part
        check("export command writes STEP and report",
              os.path.exists(step) and Part.read(step).isValid()
              and os.path.exists(os.path.join(surface.DesignFolder, "gui_part_report.json")))
        FreeCADGui.runCommand("Caustic_InsertDesign")
        again = [o for o in doc.Objects if hasattr(o, "DesignFolder")]
        check("insert command inserts the folder", len(again) == 2
              and abs(again[1].Shape.Area - surface.Shape.Area) < 1e-9 * surface.Shape.Area)
        if len(again) == 2:
            again[1].ViewObject.Visibility = False  # the same surface again
        for w in warnings:
            print("warning: " + w, flush=True)
        check("commands warn about nothing", not warnings)
    finally:
        dialogs[0].getSaveFileName, dialogs[0].getExistingDirectory = saved[:2]
        dialogs[1].information, dialogs[1].warning = saved[2:]


def wait_for_tolerance():
    panel = state["tolerance"]
    if not (panel.job.done and not panel.timer.isActive()):
        later(100, wait_for_tolerance)
        return
    check("tolerance report written", panel.job.error is None and os.path.exists(
        os.path.join(panel.job.report_dir, "report.html")))
    # finished() ran: the panel shows the yield of every spec and the report's place.
    check("tolerance panel shows the yield",
          "of %d trials" % panel.trials.value() in panel.status.text()
          and "report.html" in panel.status.text())
    FreeCADGui.Selection.clearSelection()
    shot("freecad_tolerance.png")
    FreeCADGui.Control.closeDialog()
    finish()


QtCore.QTimer.singleShot(1500, guarded(start))
QtCore.QTimer.singleShot(int(os.environ.get("CAUSTIC_GUI_TIMEOUT_MS", "600000")),
                         lambda: (print("timed out", flush=True), finish(1)))
