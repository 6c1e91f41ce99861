#!/usr/bin/env python3
"""Designs the samples with the engine's defaults and writes samples/README.md as a gallery.

For every sample scene below: `caustic design SCENE -o WORK/NAME` (no optimizer flags),
`caustic export` of the best surface as a solid part (STEP and STL), and the figures of the
design folder's summary.json: the relative RMS to the target (raw and blurred by 1.5 px, 2 x 2
binned), the MSE reduction and the design time. The target, caustic and difference views of
each design are copied to samples/gallery/NAME/ (small 8-bit PNGs); the design folders and the
parts stay in WORK.

    python3 scripts/gallery.py [--caustic BIN] [--work DIR] [--only NAME ...] [--threads N]
                               [--reuse]

--reuse takes a design folder already in WORK/NAME (its summary.json) instead of designing
again; its time is the one summary.json recorded, its load the one gallery.json recorded when
this script designed it (else unknown).

The machine and its load at the time go into the README: design times depend on both.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name, scene (relative to the repository), one line on what it is, the export's thickness (mm)
SAMPLES = [
    ("headlamp", "samples/headlamp/scene.json",
     "parabolic headlamp, an even flat-topped spot on a wall 25 m ahead (Fig. 3)", 3),
    ("headlamp_road", "samples/headlamp/road.json",
     "parabolic headlamp, an even trapezoid on the road 8 to 30 m ahead (oriented receiver)", 3),
    ("eccv_e", "samples/eccv/scene_e.json", "parabolic reflector, letter E (Fig. 1)", 3),
    ("eccv_c1", "samples/eccv/scene_c1.json", "parabolic reflector, letter C (Fig. 1)", 3),
    ("eccv_c2", "samples/eccv/scene_c2.json",
     "parabolic reflector, a smaller C off centre (Fig. 1)", 3),
    ("eccv_v", "samples/eccv/scene_v.json", "parabolic reflector, letter V (Fig. 1)", 3),
    ("e_reflector", "samples/e_reflector/scene.json",
     "parabolic reflector, letter E on a 500 mm wall (Fig. 1, 7)", 3),
    ("glass_table", "samples/glass_table/scene.json",
     "glass table top, E C C V on the floor through a flat bottom face (Fig. 1, right)", 15),
    ("microfacets_facets", "samples/microfacets/scene_facets.json",
     "almost planar mirror of 32 x 32 disconnected facets, a smiley of directions (Fig. 5)", 3),
    ("microfacets_mesh", "samples/microfacets/scene_mesh.json",
     "almost planar mirror as a connected 33 x 33-vertex triangle mesh, the same smiley (Fig. 5)",
     3),
]

# admesh's counts that a clean, closed mesh has at zero.
ADMESH_ZERO = ["Facets with 1 disconnected edge", "Facets with 2 disconnected edges",
               "Facets with 3 disconnected edges", "Total disconnected facets",
               "Degenerate facets", "Edges fixed", "Facets removed", "Facets added",
               "Facets reversed", "Backwards edges"]

# Run by freecadcmd: reads the STEP file named by CAUSTIC_PART and exits 0 when it is one valid,
# closed solid (freecadcmd exits 0 when a script raises: the code is set here).
FREECAD_CHECK = """import json, os, sys
try:
    import Part
    s = Part.read(os.environ["CAUSTIC_PART"])
    r = {"valid": s.isValid(), "closed": s.isClosed(), "solids": len(s.Solids),
         "volume_mm3": s.Volume if s.Solids else None}
except Exception as e:
    r = {"error": str(e)}
with open(os.environ["CAUSTIC_PART_RESULT"], "w") as f:
    json.dump(r, f)
sys.exit(0 if r.get("valid") and r.get("closed") and r.get("solids") == 1 else 1)
"""


def admesh_clean(stl, log):
    """True when admesh reports one part and none of ADMESH_ZERO; None without admesh."""
    exe = shutil.which("admesh")
    if not exe:
        return None
    r = subprocess.run([exe, stl], capture_output=True, text=True)
    with open(log, "w") as f:
        f.write(r.stdout + r.stderr)
    if r.returncode != 0:
        return False

    def value(label):
        m = re.search(re.escape(label) + r"\s*:\s*(-?[0-9.]+)", r.stdout)
        return float(m.group(1)) if m else None
    return value("Number of parts") == 1 and all(value(z) == 0 for z in ADMESH_ZERO)


def freecad_solid(step, work):
    """True when FreeCAD reads the STEP file as one valid closed solid; None without FreeCAD."""
    exe = shutil.which("freecadcmd")
    if not exe:
        return None
    script = os.path.join(work, "freecad_part_check.py")
    with open(script, "w") as f:
        f.write(FREECAD_CHECK)
    env = dict(os.environ, CAUSTIC_PART=step, CAUSTIC_PART_RESULT=step + ".freecad.json")
    r = subprocess.run([exe, script], capture_output=True, text=True, env=env)
    return r.returncode == 0


def run(cmd, log):
    with open(log, "w") as f:
        t = time.time()
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
        return r.returncode, time.time() - t


def machine():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return "%s, %d cores" % (cpu, os.cpu_count() or 0)


def load():
    return "%.2f %.2f %.2f" % os.getloadavg()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--caustic", default=os.path.join(ROOT, "build", "bin", "caustic"))
    ap.add_argument("--work", default=os.path.join(ROOT, "build", "gallery"))
    ap.add_argument("--only", nargs="*", help="sample names (default: all)")
    ap.add_argument("--threads", type=int, default=0, help="design threads (0: the default)")
    ap.add_argument("--reuse", action="store_true", help="keep design folders already in WORK")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    rows = []
    for name, scene, what, thickness in SAMPLES:
        if a.only and name not in a.only:
            continue
        d = os.path.join(a.work, name)
        if a.reuse and os.path.exists(os.path.join(d, "summary.json")):
            rc, before = 0, "unknown"
            if os.path.exists(os.path.join(d, "gallery.json")):
                with open(os.path.join(d, "gallery.json")) as f:
                    before = json.load(f)["load_before_design"]
        else:
            shutil.rmtree(d, ignore_errors=True)
            cmd = [a.caustic, "design", os.path.join(ROOT, scene), "-o", d, "--quiet"]
            if a.threads:
                cmd += ["--threads", str(a.threads)]
            before = load()
            rc, _ = run(cmd, os.path.join(a.work, name + "_design.log"))
            if rc == 0:
                with open(os.path.join(d, "gallery.json"), "w") as f:
                    json.dump({"load_before_design": before}, f)
        if rc != 0:
            print("%s: design exited %d (log %s_design.log)" % (name, rc, name), file=sys.stderr)
            rows.append({"name": name, "scene": scene, "what": what, "failed": rc})
            continue
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        step, stl = name + ".step", name + ".stl"
        erc, _ = run([a.caustic, "export", os.path.join(d, "surface.json"), "--scene",
                      os.path.join(d, "scene.json"), "--solid", "--thickness", str(thickness),
                      "--step", os.path.join(a.work, step), "--stl", os.path.join(a.work, stl)],
                     os.path.join(a.work, name + "_export.log"))
        checks = {}
        if erc == 0:
            checks["admesh"] = admesh_clean(os.path.join(a.work, stl),
                                            os.path.join(a.work, name + "_admesh.log"))
            checks["freecad"] = freecad_solid(os.path.join(a.work, step), a.work)
        g = os.path.join(ROOT, "samples", "gallery", name)
        os.makedirs(g, exist_ok=True)
        for view in ("target.png", "caustic.png", "difference.png"):
            shutil.copyfile(os.path.join(d, view), os.path.join(g, view))
        rel = s.get("relative_rms_to_target", {})
        rows.append({
            "name": name, "scene": scene, "what": what,
            "method": s.get("method", {}).get("chosen", "?"),
            "raw": rel.get("raw"), "blurred": rel.get("blurred_1_5px"),
            "initial_mse": s["initial_mse"], "best_mse": s["best_mse"],
            "seconds": s["seconds"], "load": before,
            "parts": [p for p in (step, stl) if erc == 0 and
                      os.path.exists(os.path.join(a.work, p))],
            "checks": checks,
        })
        print("%-12s relative RMS %.3f (blurred %.3f), MSE /%.0f, %.0f s" %
              (name, rows[-1]["raw"], rows[-1]["blurred"], s["initial_mse"] / s["best_mse"],
               s["seconds"]))
    write_readme(rows, a)
    return 0


def part_checks(c):
    """The part checks' words for the table: admesh on the STL, FreeCAD on the STEP."""
    words = {True: "clean", False: "NOT clean", None: "not run"}
    solid = {True: "valid solid", False: "NOT a valid solid", None: "not run"}
    if not c:
        return ""
    return "; admesh %s, FreeCAD %s" % (words[c.get("admesh")], solid[c.get("freecad")])


def write_readme(rows, a):
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    out = ["# Samples", "",
           "Scenes that run as they are. Each was designed by `caustic design SCENE -o DIR` with "
           "the engine's defaults (no optimizer settings) and exported by `caustic export "
           "DIR/surface.json --scene DIR/scene.json --solid --step ... --stl ...`; "
           "`python3 scripts/gallery.py` does it all again and rewrites this page. The parts (a "
           "solid mirror shell, STEP and STL) are written to the script's work folder "
           "(build/gallery/ by default), not kept in the repository. Each part is checked as it "
           "is written: `admesh` on the STL (one part, no open, degenerate or reversed facets, "
           "nothing fixed) and FreeCAD (`freecadcmd`) on the STEP (one valid, closed solid).", "",
           "Relative RMS: ‖caustic − target‖ / ‖target‖ over the receiver, raw and with both "
           "blurred by 1.5 px and binned 2 × 2 (summary.json's `relative_rms_to_target`). MSE "
           "reduction: the start's MSE over the best. Views: target, caustic, difference (red: "
           "too much light, blue: too little), as the design folder writes them.", "",
           "Measured at commit %s on %s; the load average (1, 5, 15 min) before each design "
           "is given, since other work on the machine stretches the design times." %
           (commit or "?", machine()), ""]
    out += ["| sample | target | caustic | difference | relative RMS raw / blurred | MSE "
            "reduction | design time | parts |",
            "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "failed" in r:
            out.append("| %s (`%s`): %s | | | | design failed (exit %d) | | | |" %
                       (r["name"], r["scene"], r["what"], r["failed"]))
            continue
        img = lambda v: "![%s](gallery/%s/%s)" % (v, r["name"], v)  # noqa: E731
        out.append("| **%s** (`%s`): %s; %s | %s | %s | %s | %.3f / %.3f | %.0f× (%.3g → %.3g) "
                   "| %.0f s (load %s) | %s |" %
                   (r["name"], r["scene"].replace("samples/", ""), r["what"], r["method"],
                    img("target.png"), img("caustic.png"), img("difference.png"), r["raw"],
                    r["blurred"], r["initial_mse"] / r["best_mse"], r["initial_mse"],
                    r["best_mse"], r["seconds"], r["load"],
                    (", ".join("`%s`" % p for p in r["parts"]) or "none") +
                    part_checks(r.get("checks", {}))))
    out += ["", "Sample folders: `headlamp/` and `eccv/` have their own README with their "
            "acceptance figures; `e_reflector/` keeps its design folder, the one its tolerance study reads (docs/tolerance.md); `reconstruction/` "
            "holds the paper's water reconstruction cases (docs/reconstruction.md); "
            "`freecad/` the workbench's example target.", ""]
    with open(os.path.join(ROOT, "samples", "README.md"), "w") as f:
        f.write("\n".join(out))
    print("wrote samples/README.md")


if __name__ == "__main__":
    sys.exit(main())
