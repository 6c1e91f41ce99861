#!/usr/bin/env python3
"""The paper's water-surface reconstruction experiment (section 6, Fig. 6-10), rerunnable.

For each ground-truth surface in samples/reconstruction/ (smooth, rough, very rough; 12 x 12
control points over 100 x 100 mm):
  1. its caustic is rendered with far more samples than the optimizer uses and another
     sampler (jittered, 262,144 samples per patch, against the optimizer's Hammersley set):
     no "inverse crime";
  2. `caustic design` reconstructs the surface from a flat start with SPSA, recording the
     geometry error against the truth (RMS height difference at 100 x 100 fixed locations,
     raw and with the mean offset removed);
  3. the same with simulated annealing at the same number of evaluations.
Then it plots MSE and geometry error against evaluations and writes docs/reconstruction.md.

usage: scripts/reconstruction.py [--cases smooth,rough,very_rough] [--iterations N]
                                 [--out out/reconstruction] [--no-docs] [--rerender]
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
CAUSTIC = os.path.join(ROOT, "build", "bin", "caustic")
THRESHOLDS_MM = [0.1, 0.05, 0.01, 0.005]
TARGET_SAMPLES = 262144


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


def render_target(case, rerender):
    target = os.path.join(SAMPLES, case + "_target.exr")
    if os.path.exists(target) and not rerender:
        return target
    run([CAUSTIC, "render", os.path.join(SAMPLES, "scene.json"),
         "--surface", os.path.join(SAMPLES, case + "_truth.json"),
         "--samples", str(TARGET_SAMPLES), "--sampler", "jittered", "--render-seed", "7",
         "-o", target])
    return target


def design(case, method, out, iterations=None):
    args = [CAUSTIC, "design", os.path.join(SAMPLES, case + ".json"), "-o", out,
            "--reference", os.path.join(SAMPLES, case + "_truth.json"), "--quiet"]
    if method:
        args += ["--method", method]
    if iterations:
        args += ["--iterations", str(iterations)]
    wall = run(args, os.path.join(out + ".log"))
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    return summary, read_csv(os.path.join(out, "convergence.csv")), wall


def plot(case, spsa_rows, san_rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for rows, name, color in ((spsa_rows, "SPSA", "C0"), (san_rows, "simulated annealing", "C3")):
        e = [int(r["evaluations"]) for r in rows]
        a.plot(e, [float(r["mse"]) for r in rows], color=color, lw=1.2, label=name)
        b.plot(e, [float(r["geometry_rms_mm"]) for r in rows], color=color, lw=1.2, label=name + ", RMS")
        b.plot(e, [float(r["geometry_rms_offset_removed_mm"]) for r in rows], color=color, lw=1.0,
               ls="--", label=name + ", offset removed")
    for ax, ylabel in ((a, "MSE ((W/mm$^2$)$^2$)"), (b, "geometry error (mm)")):
        ax.set_xlabel("objective evaluations")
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
    return "%d evals, %.0f s" % x if x else "not reached"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default="smooth,rough,very_rough")
    ap.add_argument("--iterations", type=int, default=None, help="SPSA iterations (default: the case's scene)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "reconstruction"))
    ap.add_argument("--docs", default=os.path.join(ROOT, "docs", "reconstruction.md"))
    ap.add_argument("--no-docs", action="store_true")
    ap.add_argument("--rerender", action="store_true", help="render the targets again")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    img_dir = os.path.join(ROOT, "docs", "img")
    os.makedirs(img_dir, exist_ok=True)

    results = []
    for case in args.cases.split(","):
        render_target(case, args.rerender)
        spsa, spsa_rows, spsa_wall = design(case, None, os.path.join(args.out, case + "_spsa"), args.iterations)
        budget = int(spsa["evaluations"])
        # Annealing's own calibration moves count too: give it the same total.
        san_cal = 17
        san, san_rows, san_wall = design(case, "annealing", os.path.join(args.out, case + "_annealing"),
                                         max(1, budget - san_cal))
        plot_path = os.path.join(img_dir, "reconstruction_%s.png" % case)
        plot(case, spsa_rows, san_rows, plot_path)
        row = {"case": case, "spsa": spsa, "san": san, "spsa_wall": spsa_wall, "san_wall": san_wall,
               "plot": os.path.relpath(plot_path, os.path.dirname(args.docs)),
               "reach": {}}
        for t in THRESHOLDS_MM:
            row["reach"][t] = {
                "spsa": first_reaching(spsa_rows, "geometry_rms_mm", t),
                "spsa_offset": first_reaching(spsa_rows, "geometry_rms_offset_removed_mm", t),
                "san": first_reaching(san_rows, "geometry_rms_mm", t),
                "san_offset": first_reaching(san_rows, "geometry_rms_offset_removed_mm", t),
            }
        results.append(row)
        g, h = spsa["geometry_error"], san["geometry_error"]
        print("%-10s SPSA %.5f mm (%.5f offset removed), MSE %.3e | SA %.5f mm (%.5f), MSE %.3e | %d evals"
              % (case, g["rms_mm"], g["rms_offset_removed_mm"], spsa["best_mse"], h["rms_mm"],
                 h["rms_offset_removed_mm"], san["best_mse"], budget))
        sys.stdout.flush()

    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump([{k: v for k, v in r.items() if k != "reach"} | {"reach": {str(t): v for t, v in r["reach"].items()}}
                   for r in results], f, indent=1)
    if args.no_docs:
        return
    write_docs(args, results)


def write_docs(args, results):
    lines = []
    w = lines.append
    w("# Water-surface reconstruction (the paper's section 6)")
    w("")
    w("Produced by `scripts/reconstruction.py` (rerun it to reproduce; it takes the settings from")
    w("`samples/reconstruction/<case>.json`). Machine: %s. Commit: `%s`." % (machine(), commit()))
    w("")
    w("Each ground-truth surface (`samples/reconstruction/<case>_truth.json`, 12 x 12 control")
    w("points over 100 x 100 mm, water n = 1.33, point light 200 mm above, receiver 100 mm below,")
    w("128 x 128 pixels) casts the target caustic, rendered with %d jittered samples per patch;" % TARGET_SAMPLES)
    w("the optimizer renders with its own Hammersley set. Every run starts from the flat surface.")
    w("Geometry error: RMS height difference to the truth at 100 x 100 fixed locations over the")
    w("aperture, raw and with the mean height offset removed (a constant offset barely changes the")
    w("caustic, so it is the least observable part of the error). Simulated annealing gets the same")
    w("number of evaluations as SPSA.")
    w("")
    w("| case | method | settings | evaluations | wall time | best MSE | geometry RMS (mm) | offset removed (mm) |")
    w("|---|---|---|---|---|---|---|---|")
    for r in results:
        for key, name, wall in (("spsa", "SPSA", r["spsa_wall"]), ("san", "simulated annealing", r["san_wall"])):
            s = r[key]
            opt = dict(s["optimizer"])
            for k in ("method", "seed", "report_every", "calibration_directions", "calibration_moves",
                      "max_restarts", "restart_mse", "alpha", "gamma", "blocking_tolerance",
                      "initial_acceptance", "q"):
                opt.pop(k, None)
            settings = ", ".join("%s %s" % (k, json.dumps(v)) for k, v in opt.items() if v is not None)
            g = s["geometry_error"]
            w("| %s | %s | %s | %d | %.0f s | %.3e | %.5f | %.5f |" % (
                r["case"].replace("_", " "), name, settings, s["evaluations"], wall, s["best_mse"],
                g["rms_mm"], g["rms_offset_removed_mm"]))
    w("")
    w("Evaluations and wall time until the geometry error first falls to a threshold (raw RMS /")
    w("offset removed):")
    w("")
    w("| case | threshold | SPSA | SPSA, offset removed | annealing | annealing, offset removed |")
    w("|---|---|---|---|---|---|")
    for r in results:
        for t in THRESHOLDS_MM:
            x = r["reach"][t]
            w("| %s | %g mm | %s | %s | %s | %s |" % (r["case"].replace("_", " "), t, fmt_reach(x["spsa"]),
                                                   fmt_reach(x["spsa_offset"]), fmt_reach(x["san"]),
                                                   fmt_reach(x["san_offset"])))
    w("")
    for r in results:
        w("## %s" % r["case"].replace("_", " "))
        w("")
        w("![%s](%s)" % (r["case"], r["plot"]))
        w("")
    with open(args.docs, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote", args.docs)


if __name__ == "__main__":
    main()
