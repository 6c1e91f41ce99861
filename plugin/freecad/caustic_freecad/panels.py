"""Task panels of the workbench (PySide2 widgets built in code): a new scene, a design run
with progress and cancel, a tolerance study."""
import html
import os
import webbrowser

import FreeCAD
import FreeCADGui
from PySide2 import QtCore, QtWidgets

import caustic

from . import document, jobs, scene_object, scene_params


def _spin(value, lo, hi, decimals=2, suffix=""):
    w = QtWidgets.QDoubleSpinBox()
    w.setDecimals(decimals)
    w.setRange(lo, hi)
    w.setValue(value)
    if suffix:
        w.setSuffix(" " + suffix)
    return w


def _ispin(value, lo, hi):
    w = QtWidgets.QSpinBox()
    w.setRange(lo, hi)
    w.setValue(value)
    return w


def _combo(choices, value):
    w = QtWidgets.QComboBox()
    w.addItems(choices)
    w.setCurrentText(value)
    return w


def _path_label(path, parts=2):
    """A label showing the last `parts` components of a path (all of it as the tooltip)."""
    label = QtWidgets.QLabel(os.path.join("...", *path.split(os.sep)[-parts:]))
    label.setToolTip(path)
    return label


def _error_text(e):
    """The error for a rich-text label (escaped)."""
    if isinstance(e, caustic.InputError):
        return html.escape(str(e))
    return html.escape("%s: %s" % (type(e).__name__, e))


class ScenePanel:
    """A new CausticScene from a target image and a few parameters."""

    def __init__(self, doc):
        self.doc = doc
        d = scene_params.DEFAULTS
        self.form = QtWidgets.QWidget()
        self.form.setWindowTitle("Caustic scene")
        layout = QtWidgets.QVBoxLayout(self.form)

        target = QtWidgets.QGroupBox("Target")
        f = QtWidgets.QFormLayout(target)
        row = QtWidgets.QHBoxLayout()
        self.image = QtWidgets.QLineEdit()
        browse = QtWidgets.QPushButton("...")
        browse.clicked.connect(self._browse)
        row.addWidget(self.image)
        row.addWidget(browse)
        f.addRow("Image", row)
        self.encoding = _combo(["by format", "srgb", "linear"], d["target_encoding"])
        self.encoding.setToolTip(
            "How the image's values relate to light. By format: 8-bit images (PNG, JPEG) are "
            "sRGB-encoded, as drawn on a screen, and are decoded; 16-bit and float images "
            "(EXR) are linear. srgb or linear override that.")
        f.addRow("Encoding", self.encoding)
        self.blur = _spin(d["blur_sigma_px"], 0, 50, 1, "px")
        f.addRow("Blur", self.blur)
        layout.addWidget(target)

        light = QtWidgets.QGroupBox("Light")
        f = QtWidgets.QFormLayout(light)
        self.light = _combo(["point", "directional"], d["light"])
        self.light_z = _spin(d["light_z"], -1e5, 1e5, 1, "mm")
        self.intensity = _spin(d["intensity_w_per_sr"], 1e-6, 1e9, 1, "W/sr")
        self.irradiance = _spin(d["irradiance_w_per_mm2"], 1e-9, 1e6, 4, "W/mm²")
        f.addRow("Type", self.light)
        f.addRow("Height z", self.light_z)
        f.addRow("Intensity", self.intensity)
        f.addRow("Irradiance", self.irradiance)
        layout.addWidget(light)

        surface = QtWidgets.QGroupBox("Surface and material")
        f = QtWidgets.QFormLayout(surface)
        self.aw = _spin(d["aperture_width"], 0.01, 1e5, 1, "mm")
        self.ah = _spin(d["aperture_height"], 0.01, 1e5, 1, "mm")
        self.cp = _ispin(d["control_points"], 4, 1024)
        self.material = _combo(["refractive", "reflective"], d["material"])
        self.ior = _spin(d["ior"], 1.0, 4.0, 3)
        self.reflectance = _spin(d["reflectance"], 0.01, 1.0, 3)
        self.start = _combo(["plane", "paraboloid"], d["start"])
        self.focal = _spin(d["focal_length"], 0.01, 1e6, 1, "mm")
        for label, w in (("Aperture width", self.aw), ("Aperture height", self.ah),
                         ("Control points", self.cp), ("Material", self.material),
                         ("Index of refraction", self.ior), ("Reflectance", self.reflectance),
                         ("Start surface", self.start), ("Focal length", self.focal)):
            f.addRow(label, w)
        layout.addWidget(surface)

        receiver = QtWidgets.QGroupBox("Receiver and design")
        f = QtWidgets.QFormLayout(receiver)
        self.rz = _spin(d["receiver_z"], -1e6, 1e6, 1, "mm")
        self.rw = _spin(d["receiver_width"], 0.01, 1e6, 1, "mm")
        self.rh = _spin(d["receiver_height"], 0.01, 1e6, 1, "mm")
        self.resx = _ispin(d["resolution_x"], 1, 16384)
        self.resy = _ispin(d["resolution_y"], 1, 16384)
        self.samples = _ispin(d["samples_per_patch"], 1, 1 << 24)
        self.method = _combo(scene_params.METHODS, d["method"])
        self.iterations = _ispin(d["iterations"], 1, 10 ** 8)
        for label, w in (("Plane z", self.rz), ("Width", self.rw), ("Height", self.rh),
                         ("Pixels x", self.resx), ("Pixels y", self.resy),
                         ("Samples per patch", self.samples), ("Method", self.method),
                         ("Iterations", self.iterations)):
            f.addRow(label, w)
        layout.addWidget(receiver)
        self.message = QtWidgets.QLabel("")
        self.message.setWordWrap(True)
        layout.addWidget(self.message)

    def _browse(self):
        path, _ = QtWidgets.QFileDialog.getOpenFileName(
            self.form, "Target image", "", "Images (*.png *.jpg *.jpeg *.tif *.tiff *.exr)")
        if path:
            self.image.setText(path)

    def params(self):
        return {
            "target_image": self.image.text(), "target_encoding": self.encoding.currentText(),
            "blur_sigma_px": self.blur.value(),
            "light": self.light.currentText(), "light_z": self.light_z.value(),
            "intensity_w_per_sr": self.intensity.value(),
            "irradiance_w_per_mm2": self.irradiance.value(),
            "aperture_width": self.aw.value(), "aperture_height": self.ah.value(),
            "control_points": self.cp.value(), "material": self.material.currentText(),
            "ior": self.ior.value(), "reflectance": self.reflectance.value(),
            "start": self.start.currentText(), "focal_length": self.focal.value(),
            "receiver_z": self.rz.value(), "receiver_width": self.rw.value(),
            "receiver_height": self.rh.value(), "resolution_x": self.resx.value(),
            "resolution_y": self.resy.value(), "samples_per_patch": self.samples.value(),
            "method": self.method.currentText(), "iterations": self.iterations.value(),
        }

    def accept(self):
        p = self.params()
        try:
            # The engine checks the scene (and that light reaches the receiver) first.
            scene = caustic.parse_scene(scene_params.scene_dict(p), "scene.json")
            caustic.render(scene, samples=16)
        except Exception as e:
            self.message.setText("<b>Not a usable scene:</b> " + _error_text(e))
            return False
        obj = scene_object.make_scene(self.doc, p)
        document.place_target_image(self.doc, obj)
        FreeCADGui.Control.closeDialog()
        FreeCADGui.SendMsgToActiveView("ViewFit")
        return True

    def reject(self):
        FreeCADGui.Control.closeDialog()
        return True


class JobPanel:
    """A background job with a progress bar, a status line and Cancel (the dialog's Close
    button stops the job too)."""

    title = "Caustic"

    def __init__(self):
        self.job = None
        self.form = QtWidgets.QWidget()
        self.form.setWindowTitle(self.title)
        self.layout = QtWidgets.QVBoxLayout(self.form)
        self.options = QtWidgets.QFormLayout()
        self.layout.addLayout(self.options)
        buttons = QtWidgets.QHBoxLayout()
        self.run_button = QtWidgets.QPushButton("Start")
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.run_button.clicked.connect(self.start)
        self.cancel_button.clicked.connect(self.cancel)
        buttons.addWidget(self.run_button)
        buttons.addWidget(self.cancel_button)
        self.layout.addLayout(buttons)
        self.bar = QtWidgets.QProgressBar()
        self.bar.setRange(0, 1000)
        self.layout.addWidget(self.bar)
        self.status = QtWidgets.QLabel("")
        self.status.setWordWrap(True)
        self.status.setTextFormat(QtCore.Qt.RichText)
        self.layout.addWidget(self.status)
        self.timer = QtCore.QTimer()
        self.timer.setInterval(200)
        self.timer.timeout.connect(self.poll)

    def getStandardButtons(self):
        return int(QtWidgets.QDialogButtonBox.Close)

    def start(self):
        try:
            self.job = self.make_job()
        except Exception as e:
            self.status.setText("<b>Cannot start:</b> " + _error_text(e))
            return
        self.job.start()
        self.run_button.setEnabled(False)
        self.cancel_button.setEnabled(True)
        self.timer.start()

    def cancel(self):
        if self.job:
            self.job.cancel()
            self.status.setText("cancelling ...")

    def poll(self):
        job = self.job
        self.bar.setValue(int(1000 * job.fraction))
        self.status.setText(html.escape(job.status))
        if not job.done:
            return
        self.timer.stop()
        self.cancel_button.setEnabled(False)
        self.run_button.setEnabled(True)
        if job.error is not None:
            self.status.setText("<b>Failed:</b> " + _error_text(job.error))
        else:
            self.finished(job)

    def reject(self):
        if self.job and not self.job.done:
            self.job.cancel()
            self.job.wait(30)
        FreeCADGui.Control.closeDialog()
        return True


class DesignPanel(JobPanel):
    title = "Caustic design"

    def __init__(self, scene_obj):
        super().__init__()
        self.scene_obj = scene_obj
        self.method = _combo(scene_params.METHODS, scene_obj.Method)
        self.iterations = _ispin(int(scene_obj.Iterations), 1, 10 ** 8)
        self.shape = _combo(["face", "solid"], "face")
        self.thickness = _spin(0.0, 0.0, 1e5, 2, "mm")
        self.thickness.setSpecialValueText("exporter's default")
        self.options.addRow("Scene", QtWidgets.QLabel(scene_obj.Label))
        self.options.addRow("Method", self.method)
        self.options.addRow("Iterations", self.iterations)
        self.options.addRow("Insert as", self.shape)
        self.options.addRow("Thickness", self.thickness)

    def make_job(self):
        doc = self.scene_obj.Document
        folder = document.work_folder(doc, self.scene_obj)
        scene = document.write_scene(self.scene_obj, folder)
        out = document.next_design_folder(folder)
        self.status.setText(html.escape("writing to " + out))
        return jobs.DesignJob(scene, out, optimizer={"method": self.method.currentText(),
                                                        "iterations": self.iterations.value()})

    def finished(self, job):
        doc = self.scene_obj.Document
        solid = self.shape.currentText() == "solid"
        thickness = self.thickness.value() or None
        try:
            obj = document.insert_design(doc, job.output_dir, solid=solid, thickness=thickness)
            if document.place_caustic_image(doc, job.output_dir) is not None:
                for o in doc.Objects:  # the caustic takes the target's place
                    if o.Name == self.scene_obj.Name + "Target":
                        o.ViewObject.Visibility = False
        except Exception as e:
            self.status.setText("<b>Designed, but not inserted:</b> " + _error_text(e))
            return
        r = job.result
        self.status.setText("%s<br>inserted %s (%s) from .../%s"
                            % (html.escape(job.status), html.escape(obj.Label), obj.Part,
                               html.escape(os.path.basename(job.output_dir))))
        self.status.setToolTip(job.output_dir)
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(obj)
        FreeCAD.Console.PrintMessage("caustic: %s, %d evaluations in %.1f s\n"
                                     % (job.status, r.evaluations, job.seconds))


class TolerancePanel(JobPanel):
    title = "Caustic tolerance"

    def __init__(self, surface_obj, open_report=True):
        super().__init__()
        self.open_report = open_report
        self.design_dir = document.design_folder_of(surface_obj)
        self.precision = _spin(0.02, 0.0, 100.0, 4, "mm")
        self.trials = _ispin(200, 1, 10 ** 6)
        self.model = _combo(["uniform", "gaussian", "correlated"], "uniform")
        self.options.addRow("Design", _path_label(self.design_dir))
        self.options.addRow("Machine precision", self.precision)
        self.options.addRow("Error model", self.model)
        self.options.addRow("Trials", self.trials)

    def make_job(self):
        out = os.path.join(self.design_dir, "tolerance")
        return jobs.ToleranceJob(self.design_dir, out, precision_mm=[self.precision.value()],
                                 trials=self.trials.value(), model=self.model.currentText())

    def finished(self, job):
        study = job.result["studies"][0]
        lines = [html.escape("%s: %.1f%% of %d trials" % (y["spec"], 100 * y["yield"], y["trials"]))
                 for y in study["yield"]]
        page = os.path.join(job.report_dir, "report.html")
        self.status.setText("<br>".join(lines) + "<br>report: .../%s/tolerance/report.html"
                            % html.escape(os.path.basename(self.design_dir)))
        self.status.setToolTip(page)
        if self.open_report:
            webbrowser.open("file://" + page)
