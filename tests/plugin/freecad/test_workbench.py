"""The Caustic Design workbench in freecadcmd (headless): it is installed where FreeCAD looks,
a small design runs in the background, and the surface it inserts is a valid native B-spline
face or solid that agrees with the engine and with our exported STEP."""
import json
import os
import shutil
import tempfile
import time
import unittest

import FreeCAD
import Part
import numpy as np

import caustic
import caustic_freecad
from caustic_freecad import document, geometry, jobs, scene_object

SOURCE_DIR = os.environ["CAUSTIC_SOURCE_DIR"]


def ring_target(path, n=48):
    """A bright ring on a dim ground: the pattern the small designs aim at."""
    y, x = np.mgrid[0:n, 0:n]
    r = np.hypot(x - (n - 1) / 2, y - (n - 1) / 2) / (n / 2)
    caustic.write_exr(path, 0.2 + np.exp(-((r - 0.55) / 0.15) ** 2))


def small_params(target, **over):
    p = {"target_image": target, "control_points": 8, "resolution_x": 24, "resolution_y": 24,
         "samples_per_patch": 64, "iterations": 30, "aperture_width": 60,
         "aperture_height": 40, "receiver_width": 120, "receiver_height": 120,
         "receiver_z": -80, "light_z": 150}
    p.update(over)
    return p


class WorkbenchTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="caustic_freecad_")
        self.doc = FreeCAD.newDocument("CausticTest")
        self.target = os.path.join(self.tmp, "ring.exr")
        ring_target(self.target)

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def design(self, **over):
        """A small design of a new scene object, run as the GUI runs it (DesignJob)."""
        obj = scene_object.make_scene(self.doc, small_params(self.target, **over))
        folder = os.path.join(self.tmp, obj.Name)
        scene = document.write_scene(obj, folder)
        job = jobs.DesignJob(scene, document.next_design_folder(folder)).start()
        self.assertTrue(job.wait(300), "the design did not finish in 300 s")
        self.assertIsNone(job.error)
        return job


class Installation(WorkbenchTest):
    def test_installed_in_the_user_mod_directory_and_init_ran(self):
        mod = os.path.join(FreeCAD.getUserAppDataDir(), "Mod", "CausticDesign")
        self.assertTrue(os.path.isdir(mod), mod)
        # FreeCAD put the folder on sys.path, and both packages come through it.
        self.assertTrue(caustic_freecad.__file__.startswith(mod))
        self.assertTrue(caustic.__file__.startswith(mod))
        source = os.path.join(SOURCE_DIR, "plugin/freecad/caustic_freecad")
        self.assertEqual(os.path.realpath(os.path.dirname(caustic_freecad.__file__)),
                         os.path.realpath(source))
        # Init.py ran: the importer is registered.
        self.assertIn("caustic_freecad.importer", FreeCAD.getImportType("json"))


class SceneObject(WorkbenchTest):
    def test_scene_object_makes_a_valid_scene_and_previews_it(self):
        obj = scene_object.make_scene(self.doc, small_params(self.target))
        scene = caustic.parse_scene(scene_object.to_scene_dict(obj), "scene.json")
        self.assertEqual(scene.aperture, (-30, 30, -20, 20))
        self.assertEqual(scene.control_points, (8, 8))
        self.assertEqual(scene.receiver["z"], -80)
        self.assertTrue(scene.has_target)
        aperture, receiver, light = obj.Shape.childShapes()
        self.assertAlmostEqual(aperture.Area, 60 * 40, places=6)
        self.assertAlmostEqual(receiver.BoundBox.ZMin, -80, places=9)
        self.assertAlmostEqual(light.BoundBox.Center.z, 150, places=6)

    def test_scene_object_survives_save_and_reload(self):
        obj = scene_object.make_scene(self.doc, small_params(self.target, material="reflective",
                                                             receiver_z=300))
        before = scene_object.params_of(obj)
        path = os.path.join(self.tmp, "scene.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        (again,) = document.scene_objects(self.doc)
        self.assertEqual(scene_object.params_of(again), before)
        self.assertEqual(document.work_folder(self.doc, again),
                         os.path.join(self.tmp, "scene_caustic", again.Name))

    def test_target_encoding_goes_into_the_scene_and_old_documents_get_it(self):
        obj = scene_object.make_scene(self.doc, small_params(self.target))
        self.assertEqual(obj.TargetEncoding, "by format")
        self.assertNotIn("encoding", scene_object.to_scene_dict(obj)["target"])
        obj.TargetEncoding = "linear"
        self.assertEqual(scene_object.to_scene_dict(obj)["target"]["encoding"], "linear")
        # A document saved before the property existed opens with it, at the format rule.
        obj.removeProperty("TargetEncoding")
        path = os.path.join(self.tmp, "old.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        (again,) = document.scene_objects(self.doc)
        self.assertEqual(again.TargetEncoding, "by format")
        self.assertTrue(caustic.parse_scene(scene_object.to_scene_dict(again),
                                            "scene.json").has_target)

    def test_bad_parameters_raise_input_error_naming_the_key(self):
        obj = scene_object.make_scene(self.doc, small_params(self.target, ior=0.0))
        with self.assertRaises(caustic.InputError) as e:
            document.write_scene(obj, os.path.join(self.tmp, "bad"))
        self.assertEqual(e.exception.pointer, "/material/ior")
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "bad", "scene.json")))


class Design(WorkbenchTest):
    def test_design_runs_and_the_inserted_face_is_the_engines_surface_and_our_step(self):
        job = self.design()
        r = job.result
        self.assertLess(r.best_mse, r.initial_mse)
        # The default method is a gradient method: "iterations" caps each stage's steps.
        self.assertEqual(r.method["chosen"], "gauss-newton")
        self.assertTrue(job.records and job.records[-1]["iteration"] == r.iterations)
        self.assertLessEqual(r.iterations, job.records[-1]["total_iterations"])
        self.assertGreater(job.fraction, 0.99)

        obj = document.insert_design(self.doc, job.output_dir)
        shape = obj.Shape
        self.assertTrue(shape.isValid())
        self.assertEqual((len(shape.Faces), len(shape.Solids)), (1, 0))
        bs = shape.Faces[0].Surface
        self.assertIsInstance(bs, Part.BSplineSurface)
        self.assertEqual((bs.UDegree, bs.VDegree, bs.NbUPoles, bs.NbVPoles), (3, 3, 8, 8))
        self.assertEqual(bs.getUMultiplicities()[0], 4)  # clamped by segment(), exactly
        self.assertEqual(obj.Objective, "best %.4g (start %.4g)" % (r.best_mse, r.initial_mse))

        # The native face is the engine's surface: z(x, y) agrees to rounding.
        surface = caustic.load_surface(os.path.join(job.output_dir, "surface.json"))
        worst = 0.0
        for x in np.linspace(-30, 30, 13):
            for y in np.linspace(-20, 20, 9):
                p = bs.value(x, y)
                worst = max(worst, abs(p.x - x), abs(p.y - y),
                            abs(p.z - float(surface.evaluate(x, y))))
        self.assertLess(worst, 1e-9)
        print("\n[ figures ] native face vs engine: max |dz| %.2e mm" % worst)

        # ... and our exported STEP of it.
        scene = caustic.load_scene(os.path.join(job.output_dir, "scene.json"))
        step = os.path.join(self.tmp, "face.step")
        caustic.export(surface, scene, step=step)
        read = Part.read(step)
        (step_face,) = geometry.bspline_faces(read)
        deviation = geometry.max_deviation(shape, step_face)
        self.assertLess(deviation, 1e-7)
        self.assertAlmostEqual(shape.Area / step_face.Area, 1.0, places=9)
        print("[ figures ] native face vs STEP face: max distance %.2e mm, area ratio - 1 = %.2e"
              % (deviation, shape.Area / step_face.Area - 1))

    def test_inserted_solid_is_the_exported_part(self):
        job = self.design(iterations=10)
        # A blank 4 mm thicker than the designed face is deep.
        surface = caustic.load_surface(os.path.join(job.output_dir, "surface.json"))
        zs = [float(surface.evaluate(x, y)) for x in np.linspace(-30, 30, 31)
              for y in np.linspace(-20, 20, 21)]
        thickness = max(zs) - min(zs) + 4.0
        obj = document.insert_design(self.doc, job.output_dir, solid=True, thickness=thickness)
        solid = obj.Shape
        self.assertTrue(solid.isValid())
        self.assertTrue(solid.isClosed())
        self.assertEqual((len(solid.Solids), len(solid.Faces)), (1, 6))
        self.assertEqual(obj.Part, "lens blank")

        scene = caustic.load_scene(os.path.join(job.output_dir, "scene.json"))
        step, stl = os.path.join(self.tmp, "part.step"), os.path.join(self.tmp, "part.stl")
        report = caustic.export(surface, scene, step=step, stl=stl, solid=True, back="flat",
                                thickness=thickness)
        # The exact volume is the exporter's height integral. FreeCAD's Volume integrates at
        # its default precision, less closely the steeper the face: measured 0.9e-6 (native)
        # and 1.1e-6 (STEP) relative on a nearly flat face, 2.3e-5 on this designed one
        # (about 20 mm of height range over 60 x 40 mm).
        exact = report["part"]["volume_mm3"]
        self.assertAlmostEqual(solid.Volume / exact, 1.0, delta=1e-4)
        read = Part.read(step)
        self.assertTrue(read.isValid())
        self.assertEqual(len(read.Solids), 1)
        self.assertAlmostEqual(read.Volume / exact, 1.0, delta=1e-4)
        deviation = geometry.max_deviation(solid, geometry.bspline_faces(read)[0])
        self.assertLess(deviation, 1e-7)
        print("\n[ figures ] native solid vs exact volume: %.2e relative; STEP solid vs exact: "
              "%.2e; face distance %.2e mm" % (solid.Volume / exact - 1, read.Volume / exact - 1,
                                              deviation))
        bb, rb = solid.optimalBoundingBox(False), read.optimalBoundingBox(False)
        for a, b in ((bb.XMin, rb.XMin), (bb.XMax, rb.XMax), (bb.YMin, rb.YMin),
                     (bb.ZMin, rb.ZMin), (bb.ZMax, rb.ZMax)):
            self.assertAlmostEqual(a, b, delta=1e-6)

        import Mesh
        mesh = Mesh.Mesh(stl)
        self.assertTrue(mesh.isSolid())
        self.assertAlmostEqual(mesh.Volume / solid.Volume, 1.0, delta=1e-3)
        print("[ figures ] STL mesh vs native solid volume: %.2e relative"
              % (mesh.Volume / solid.Volume - 1))

    def test_cancel_stops_the_background_design_and_keeps_the_best(self):
        # SPSA runs its 10^8 iterations (a gradient method would stop at convergence first).
        obj = scene_object.make_scene(self.doc, small_params(self.target, method="spsa",
                                                             iterations=10 ** 8))
        folder = os.path.join(self.tmp, obj.Name)
        job = jobs.DesignJob(document.write_scene(obj, folder),
                             document.next_design_folder(folder)).start()
        deadline = time.monotonic() + 120
        while len(job.records) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertFalse(job.done)  # it runs in the background
        job.cancel()
        self.assertTrue(job.wait(120))
        self.assertIsNone(job.error)
        self.assertTrue(job.result.cancelled)
        self.assertLessEqual(job.result.best_mse, job.result.initial_mse)
        self.assertTrue(os.path.exists(os.path.join(job.output_dir, "surface.json")))
        self.assertIn("cancelled", job.status)


class Importer(WorkbenchTest):
    def test_opening_a_surface_file_gives_its_face(self):
        path = os.path.join(SOURCE_DIR, "samples/water/ripple_surface.json")
        # FreeCAD's File > Open calls the importer Init.py registered (FEM's mesh importer
        # also claims *.json; the GUI lets the user pick).
        from caustic_freecad import importer
        doc = importer.open(path)
        try:
            (obj,) = doc.Objects
            self.assertTrue(obj.Shape.isValid())
            self.assertAlmostEqual(obj.Shape.BoundBox.XMin, -50, places=9)
            self.assertAlmostEqual(obj.Shape.BoundBox.XMax, 50, places=9)
            s = caustic.load_surface(path)
            self.assertAlmostEqual(obj.Shape.Faces[0].Surface.value(10, -20).z,
                                   float(s.evaluate(10, -20)), places=10)
        finally:
            FreeCAD.closeDocument(doc.Name)


class FacetedDesigns(WorkbenchTest):
    """Mesh and facet designs come into FreeCAD as the exporter's faceted part, never as a
    B-spline made up from their vertex or facet heights."""

    def design_folder(self, kind):
        folder = os.path.join(self.tmp, kind)
        os.makedirs(folder)
        with open(os.path.join(SOURCE_DIR, "samples/water/scene.json")) as f:
            scene = json.load(f)
        scene["surface"] = {"type": kind, "aperture": {"x": [-20, 25], "y": [-15, 15]},
                            "init": {"type": "plane", "z": 0}}
        scene["surface"]["vertices" if kind == "mesh" else "facets"] = (
            [9, 7] if kind == "mesh" else [6, 5])
        path = os.path.join(folder, "scene.json")
        with open(path, "w") as f:
            json.dump(scene, f)
        surface = caustic.load_scene(path).initial_surface()
        surface.heights = np.random.default_rng(2).uniform(-0.5, 0.5, surface.heights.shape)
        surface.save(os.path.join(folder, "surface.json"))
        return folder, surface

    def test_inserted_mesh_and_facet_designs_are_their_faceted_parts(self):
        for kind in ("mesh", "facets"):
            folder, surface = self.design_folder(kind)
            obj = document.insert_design(self.doc, folder, solid=True, thickness=4)
            shape = obj.Shape
            self.assertTrue(shape.isValid(), kind)
            self.assertTrue(shape.isClosed(), kind)
            self.assertEqual(len(shape.Solids), 1, kind)
            self.assertEqual({type(f.Surface).__name__ for f in shape.Faces}, {"Plane"}, kind)
            self.assertEqual(obj.Part, "lens blank")
            scene = caustic.load_scene(os.path.join(folder, "scene.json"))
            report = caustic.export(surface, scene, solid=True, thickness=4)
            self.assertAlmostEqual(shape.Volume / report["part"]["volume_mm3"], 1.0, delta=1e-9)
            top = document.insert_design(self.doc, folder, solid=False, name="Top")
            self.assertTrue(top.Shape.isValid(), kind)
            self.assertFalse(top.Shape.isClosed(), kind)
            self.assertEqual(len(top.Shape.Solids), 0, kind)
            self.assertEqual(top.Part, "face")
            with self.assertRaises(caustic.InputError):
                geometry.face(surface)  # no B-spline made up from the vertex heights
            from caustic_freecad import importer
            with self.assertRaises(caustic.InputError) as e:
                importer.insert(os.path.join(folder, "surface.json"), self.doc.Name)
            self.assertIn("B-spline", str(e.exception))


@unittest.skipUnless(caustic.has_tolerance, "built without the tolerance study")
class Tolerance(WorkbenchTest):
    def test_tolerance_job_writes_a_report(self):
        job = self.design(iterations=10)
        out = os.path.join(job.output_dir, "tolerance")
        t = jobs.ToleranceJob(job.output_dir, out, precision_mm=[0.05], trials=4, sweep_mm=[],
                              sensitivity_regions=0, noise_floor_renders=0).start()
        self.assertTrue(t.wait(300))
        self.assertIsNone(t.error)
        self.assertEqual(t.result["studies"][0]["trials"], 4)
        with open(os.path.join(out, "report.json")) as f:
            self.assertEqual(json.load(f), t.result)
