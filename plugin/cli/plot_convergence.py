#!/usr/bin/env python3
"""Convergence plot of a design run: MSE against evaluations (log scale), and the geometry
error when convergence.csv has it (runs with --reference).

usage: plot_convergence.py CONVERGENCE.csv OUT.png [TITLE [METHOD]]

METHOD (the method the run used) names the parts of the record: the gradient methods' stages
of the coarse-to-fine schedule, SPSA's runs (restarts).
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    src, out = sys.argv[1], sys.argv[2]
    title = sys.argv[3] if len(sys.argv) > 3 else "design run"
    method = sys.argv[4] if len(sys.argv) > 4 else "spsa"
    part = "run" if method in ("spsa", "annealing") else "stage"
    with open(src, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("no rows in " + src)
    evals = [int(r["evaluations"]) for r in rows]
    runs = sorted({int(r["run"]) for r in rows})
    geometry = "geometry_rms_mm" in rows[0]
    fig, axes = plt.subplots(1, 2 if geometry else 1, figsize=(11 if geometry else 6.5, 4.2),
                             squeeze=False)
    ax = axes[0][0]
    for run in runs:
        sel = [r for r in rows if int(r["run"]) == run]
        e = [int(r["evaluations"]) for r in sel]
        label = "MSE" if len(runs) == 1 else "MSE, %s %d" % (part, run)
        ax.plot(e, [float(r["mse"]) for r in sel], lw=1.2, label=label)
    ax.plot(evals, [float(r["best_mse"]) for r in rows], lw=0.8, ls="--", color="k", label="best")
    ax.set_yscale("log")
    ax.set_xlabel("evaluations (renders and derivative passes)")
    ax.set_ylabel("MSE ((W/mm$^2$)$^2$)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title(title)
    if geometry:
        ax = axes[0][1]
        ax.plot(evals, [float(r["geometry_rms_mm"]) for r in rows], lw=1.2, label="RMS")
        ax.plot(evals, [float(r["geometry_rms_offset_removed_mm"]) for r in rows], lw=1.2,
                label="RMS, mean offset removed")
        ax.set_yscale("log")
        ax.set_xlabel("evaluations (renders and derivative passes)")
        ax.set_ylabel("geometry error (mm)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        ax.set_title("against the reference surface")
    fig.tight_layout()
    tmp = os.path.join(os.path.dirname(os.path.abspath(out)), "." + os.path.basename(out) + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, out)


if __name__ == "__main__":
    main()
