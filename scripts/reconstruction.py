#!/usr/bin/env python3
"""The paper's water-surface reconstruction experiment (section 6, Fig. 6-10), rerunnable.

For each ground-truth surface in samples/reconstruction/ (smooth, rough, very rough; 12 x 12
control points over 100 x 100 mm), `caustic_reconstruct` (bench/reconstruct.cpp):
  1. renders its caustic with far more samples than the optimizer uses and another sampler
     (jittered, 262,144 samples per patch, against the optimizer's Hammersley set): no
     "inverse crime";
  2. reconstructs the surface from a flat start with the engine's defaults (the scene names no
     method: Gauss-Newton on the exact derivatives, coarse to fine), recording the geometry
     error against the truth (RMS height difference at 100 x 100 fixed locations, raw and with
     the mean offset removed);
  3. the same with SPSA, the paper's method, with the settings that make it reach a few
     micrometres (SPSA_SETTINGS below);
  4. the same with simulated annealing given as many evaluations as SPSA made.
Then it plots MSE and geometry error against evaluations and writes docs/reconstruction.md.
It needs no image library, so the runs can be made on a GPU machine (--backend cuda) and the
page written elsewhere from their folder (--docs-from).

usage: scripts/reconstruction.py [--cases smooth,rough,very_rough] [--iterations N]
                                 [--backend cpu|cuda|auto] [--out out/reconstruction]
                                 [--no-docs] [--docs-from DIR] [--seeds 1,2,3]
"""
import argparse
import csv
import json
import os
import platform
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SAMPLES = os.path.join(ROOT, "samples", "reconstruction")
RECONSTRUCT = os.path.join(ROOT, "build", "bin", "caustic_reconstruct")
THRESHOLDS_MM = [0.1, 0.05, 0.01, 0.005]
TARGET_SAMPLES = 262144
# SPSA in Gauss-Newton coordinates with resampling: what it took SPSA to reconstruct these
# surfaces to micrometres (docs/design.md, "Reconstruction runs").
SPSA_SETTINGS = {"method": "spsa", "iterations": 12000, "step_mm": 0.05, "resample": True,
                 "preconditioner": {"type": "gauss-newton", "refresh_every": 250,
                                    "regularization": 1e-05}}


def run(args, log=None):
    t0 = time.time()
    res = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if log:
        with open(log, "w") as f:
            f.write(res.stdout)
    if res.returncode != 0:
        sys.exit("failed (%d): %s\n%s" % (res.returncode, " ".join(args), res.stdout[-2000:]))
    return time.time() - t0


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def first_reaching(rows, key, threshold):
    for r in rows:
        if float(r[key]) <= threshold:
            return int(r["evaluations"]), float(r["seconds"])
    return None


def at_evaluations(rows, key, evaluations):
    """The best value of `key` among records made within `evaluations` evaluations."""
    vals = [float(r[key]) for r in rows if int(r["evaluations"]) <= evaluations]
    return min(vals) if vals else None


def truth_of(case):
    """smooth_free reconstructs the smooth truth, from other settings."""
    return case[:-len("_free")] if case.endswith("_free") else case


def scene_for(case, method, out):
    """The case's scene as it is (the defaults), or with SPSA's settings added."""
    path = os.path.join(SAMPLES, case + ".json")
    if method != "spsa":
        return path
    with open(path) as f:
        scene = json.load(f)
    opt = dict(SPSA_SETTINGS)
    opt["fix_mean_height"] = scene.get("optimizer", {}).get("fix_mean_height", False)
    scene["optimizer"] = opt
    tmp = out + ".scene.json"
    with open(tmp, "w") as f:
        json.dump(scene, f, indent=1)
    return tmp


def reconstruct(case, method, out, backend, iterations=None, seed=None):
    args = [RECONSTRUCT, scene_for(case, method, out), "-o", out,
            "--truth", os.path.join(SAMPLES, truth_of(case) + "_truth.json"), "--backend", backend,
            "--target-samples", str(TARGET_SAMPLES)]
    if method != "default":
        args += ["--method", method]
    if iterations:
        args += ["--iterations", str(iterations)]
    if seed is not None:
        args += ["--seed", str(seed)]
    wall = run(args, out + ".log")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    summary["wall_seconds"] = wall
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    return summary


def load_run(out):
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    return summary, read_csv(os.path.join(out, "convergence.csv"))


def plot(case, default_rows, spsa_rows, san_rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for rows, name, color in ((default_rows, "default (Gauss-Newton)", "C2"),
                              (spsa_rows, "SPSA", "C0"), (san_rows, "simulated annealing", "C3")):
        e = [int(r["evaluations"]) for r in rows]
        a.plot(e, [float(r["mse"]) for r in rows], color=color, lw=1.2, label=name)
        b.plot(e, [float(r["geometry_rms_mm"]) for r in rows], color=color, lw=1.2, label=name + ", RMS")
        b.plot(e, [float(r["geometry_rms_offset_removed_mm"]) for r in rows], color=color, lw=1.0,
               ls="--", label=name + ", offset removed")
    for ax, ylabel in ((a, "MSE ((W/mm$^2$)$^2$)"), (b, "geometry error (mm)")):
        ax.set_xlabel("evaluations (renders and derivative passes)")
        ax.set_ylabel(ylabel)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    a.set_title("%s: objective" % case.replace("_", " "))
    b.set_title("%s: geometry error against the truth" % case.replace("_", " "))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def machine():
    model = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return "%s, %d cores, %s" % (model or platform.processor(), os.cpu_count() or 0, platform.system())


def commit():
    try:
        return subprocess.check_output(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], text=True).strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def fmt_reach(x):
    return "%d evals, %.1f s" % x if x else "not reached"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default="smooth,rough,very_rough")
    ap.add_argument("--iterations", type=int, default=None, help="SPSA iterations (default: SPSA_SETTINGS')")
    ap.add_argument("--seeds", default="1", help="optimizer seeds, one run of each method per seed")
    ap.add_argument("--backend", default="auto", choices=["cpu", "cuda", "auto"])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "reconstruction"))
    ap.add_argument("--docs", default=os.path.join(ROOT, "docs", "reconstruction.md"))
    ap.add_argument("--no-docs", action="store_true")
    ap.add_argument("--docs-from", default=None, help="write the page from the runs in this folder")
    args = ap.parse_args()
    cases = args.cases.split(",")
    seeds = [int(x) for x in args.seeds.split(",")]
    if args.docs_from:
        write_docs(args, args.docs_from, cases, seeds)
        return
    os.makedirs(args.out, exist_ok=True)
    for case in cases:
        for seed in seeds:
            base = os.path.join(args.out, "%s_seed%d" % (case, seed))
            default = reconstruct(case, "default", base + "_default", args.backend, None, seed)
            spsa = reconstruct(case, "spsa", base + "_spsa", args.backend, args.iterations, seed)
            # Annealing gets as many moves as SPSA made evaluations; its own calibration comes
            # on top, and the comparison reads both at SPSA's count (at_evaluations).
            san = reconstruct(case, "annealing", base + "_annealing", args.backend,
                              int(spsa["evaluations"]), seed)
            d, g, h = default["geometry_error"], spsa["geometry_error"], san["geometry_error"]
            print("%-10s seed %d default %.5f mm (%.5f offset removed), %.1f s | SPSA %.5f mm "
                  "(%.5f), %.1f s | SA %.5f mm (%.5f), %.1f s"
                  % (case, seed, d["rms_mm"], d["rms_offset_removed_mm"], default["seconds"],
                     g["rms_mm"], g["rms_offset_removed_mm"], spsa["seconds"], h["rms_mm"],
                     h["rms_offset_removed_mm"], san["seconds"]))
            sys.stdout.flush()
    with open(os.path.join(args.out, "machine.txt"), "w") as f:
        f.write("%s; commit %s\n" % (machine(), commit()))
    if not args.no_docs:
        write_docs(args, args.out, cases, seeds)


def write_docs(args, folder, cases, seeds):
    img_dir = os.path.join(ROOT, "docs", "images")
    os.makedirs(img_dir, exist_ok=True)
    where = machine() + "; commit " + commit()
    if os.path.exists(os.path.join(folder, "machine.txt")):
        with open(os.path.join(folder, "machine.txt")) as f:
            where = f.read().strip()
    lines = []
    w = lines.append
    w("# Water-surface reconstruction (the paper's section 6)")
    w("")
    w("Produced by `scripts/reconstruction.py` (rerun it to reproduce; the scenes are")
    w("`samples/reconstruction/<case>.json`). Runs made on: %s." % where)
    w("")
    w("Each ground-truth surface (`samples/reconstruction/<case>_truth.json`, 12 x 12 control")
    w("points over 100 x 100 mm, water n = 1.33, point light 200 mm above, receiver 100 mm below,")
    w("128 x 128 pixels) casts the target caustic, rendered with %d jittered samples per patch;" % TARGET_SAMPLES)
    w("the optimizer renders with its own Hammersley set and takes the target as irradiance")
    w("(`\"values\": \"irradiance\"`). Every run starts from a flat surface: `<case>` at the water")
    w("level (the truth's mean height over the aperture, kept by `fix_mean_height`: the volume of")
    w("water is known), `<case>_free` at z = 0 with the mean free, as in the paper.")
    w("**default**: the scene as it is, which names no method: the engine's default, Gauss-Newton")
    w("on the exact derivatives, coarse to fine ([design.md](design.md)). **SPSA**: the paper's")
    w("method with the settings that make it reach micrometres here: `%s`." % json.dumps(SPSA_SETTINGS))
    w("**Simulated annealing** gets as many moves as SPSA made evaluations; the last column is the")
    w("smallest geometry error it recorded within SPSA's evaluation count.")
    w("Geometry error: RMS height difference to the truth at 100 x 100 fixed locations over the")
    w("aperture, raw and with the mean height offset removed. Evaluations count renders and")
    w("derivative passes alike (a derivative pass costs about two renders). Wall times are the")
    w("optimizer's own (calibration included, target rendering excluded).")
    w("")
    w("| case | seed | method | evaluations | wall time | best MSE | geometry RMS (mm) | offset removed (mm) | annealing at SPSA's count (mm) |")
    w("|---|---|---|---|---|---|---|---|---|")
    results = {}
    for case in cases:
        for seed in seeds:
            base = os.path.join(folder, "%s_seed%d" % (case, seed))
            if not os.path.exists(os.path.join(base + "_spsa", "summary.json")):
                continue  # not every case need run with every seed
            default, default_rows = load_run(base + "_default")
            spsa, spsa_rows = load_run(base + "_spsa")
            san, san_rows = load_run(base + "_annealing")
            results[(case, seed)] = (default, default_rows, spsa, spsa_rows, san, san_rows)
            same = at_evaluations(san_rows, "geometry_rms_mm", int(spsa["evaluations"]))
            for s, name in ((default, "default (%s)" % default.get("method", {}).get("chosen", "?")),
                            (spsa, "SPSA"), (san, "simulated annealing")):
                g = s["geometry_error"]
                w("| %s | %d | %s | %d | %.1f s | %.3e | %.5f | %.5f | %s |" % (
                    case.replace("_", " "), seed, name, s["evaluations"], s["seconds"], s["best_mse"],
                    g["rms_mm"], g["rms_offset_removed_mm"],
                    ("%.5f" % same) if name == "simulated annealing" and same is not None else ""))
    w("")
    w("Backend: %s." % results[(cases[0], seeds[0])][0].get("device", "?"))
    w("")
    w("Evaluations and seconds until the raw geometry error first falls to a threshold:")
    w("")
    w("| case | seed | threshold | default | SPSA | annealing |")
    w("|---|---|---|---|---|---|")
    for (case, seed), (default, default_rows, spsa, spsa_rows, san, san_rows) in results.items():
        for t in THRESHOLDS_MM:
            w("| %s | %d | %g mm | %s | %s | %s |" % (
                case.replace("_", " "), seed, t,
                fmt_reach(first_reaching(default_rows, "geometry_rms_mm", t)),
                fmt_reach(first_reaching(spsa_rows, "geometry_rms_mm", t)),
                fmt_reach(first_reaching(san_rows, "geometry_rms_mm", t))))
    w("")
    for case in cases:
        seed = min(sd for (c, sd) in results if c == case)
        default, default_rows, spsa, spsa_rows, san, san_rows = results[(case, seed)]
        path = os.path.join(img_dir, "reconstruction_%s.png" % case)
        plot(case, default_rows, spsa_rows, san_rows, path)
        w("## %s" % case.replace("_", " "))
        w("")
        w("![%s](%s)" % (case, os.path.relpath(path, os.path.dirname(args.docs))))
        w("")
    with open(args.docs, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote", args.docs)


if __name__ == "__main__":
    main()
