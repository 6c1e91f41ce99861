#!/usr/bin/env python3
"""Plots caustic_design_bench's results: design time against work, one line per backend.

usage: plot_design_sizes.py OUT.png [--cpu-label TEXT] RESULT.json...

Each RESULT.json is one `caustic_design_bench --json` run. The work of a design is its samples
traced in derivative passes: passes x patches x samples per patch, with the patches those of an
n x n cubic B-spline ((n - 3)^2 spans) and the bench's 256 samples per patch. Both axes are
logarithmic; time that grows with the work shows as a line of slope 1. Each point is labelled
with its grid and receiver.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SAMPLES_PER_PATCH = 256


def work(run):
    spans = max(1, run["grid"] - 3)
    return run["derivative_passes"] * spans * spans * SAMPLES_PER_PATCH


def main(argv):
    if len(argv) < 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    args = argv[2:]
    cpu_label = "CPU"
    if len(args) >= 2 and args[0] == "--cpu-label":
        cpu_label, args = args[1], args[2:]
    runs = []
    for path in args:
        with open(path) as f:
            runs.append(json.load(f))
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    labels = {"cuda": "GPU", "cpu": cpu_label}
    for backend, marker in (("cuda", "o"), ("cpu", "s")):
        points = sorted((work(r), r["seconds"], r) for r in runs if r["backend"] == backend)
        if not points:
            continue
        name = labels[backend]
        device = points[0][2].get("device", "")
        ax.plot([p[0] for p in points], [p[1] for p in points], marker=marker,
                label=f"{name}: {device}" if backend == "cuda" and device else name)
        for w, s, r in points:
            ax.annotate(f"{r['grid']}² on {r['receiver']}²", (w, s), textcoords="offset points",
                        xytext=(5, -10), fontsize=7)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("samples traced in derivative passes")
    ax.set_ylabel("design time (s)")
    ax.set_title("caustic_design_bench: a generated letter, defaults")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(argv[1])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
