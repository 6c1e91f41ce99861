#!/usr/bin/python3
"""Tables and plots of docs/speed-accuracy.md from caustic_speed_accuracy's JSON lines.

    /usr/bin/python3 bench/speed_accuracy.py docs/data/render_water.jsonl \
        docs/data/render_water_res.jsonl docs/data/physics_water.jsonl --images docs/images
Prints the markdown tables; writes speed_accuracy_samples.png and speed_accuracy_pareto.png.
"""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(paths):
    rows = []
    for p in paths:
        with open(p) as f:
            rows += [json.loads(line) for line in f if line.strip()]
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("jsonl", nargs="+")
    ap.add_argument("--images", default="docs/images")
    a = ap.parse_args()
    rows = load(a.jsonl)
    render = [r for r in rows if r["mode"] == "render"]
    physics = [r for r in rows if r["mode"] == "physics"]

    print("| resolution | sampler | accumulation | samples/patch | rel. L2 error | ms/eval |")
    print("|---|---|---|---:|---:|---:|")
    for r in render:
        res = "x".join(map(str, r["resolution"]))
        print(f"| {res} | {r['sampler']} | {r['accumulation']} | {r['samples_per_patch']} | "
              f"{r['relative_l2']:.2e} | {1e3 * r['seconds_per_evaluation']:.2f} |")
    if physics:
        print()
        print("| feature | pass | ms/eval |")
        print("|---|---:|---:|")
        for r in physics:
            print(f"| {r['feature']} | {r['pass']} | {1e3 * r['seconds_per_evaluation']:.2f} |")

    os.makedirs(a.images, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    keys = sorted({(tuple(r["resolution"]), r["sampler"], r["accumulation"]) for r in render})
    for k in keys:
        rs = sorted([r for r in render if (tuple(r["resolution"]), r["sampler"],
                                            r["accumulation"]) == k],
                    key=lambda r: r["samples_per_patch"])
        label = f"{k[0][0]}x{k[0][1]} {k[1]} {k[2]}"
        style = "--" if k[2] == "float" else "-"
        x = [r["samples_per_patch"] for r in rs]
        ax[0].loglog(x, [r["relative_l2"] for r in rs], style, marker="o", ms=3, label=label)
        ax[1].loglog([1e3 * r["seconds_per_evaluation"] for r in rs],
                     [r["relative_l2"] for r in rs], style, marker="o", ms=3, label=label)
    ax[0].set_xlabel("samples per patch")
    ax[0].set_ylabel("relative L2 error vs 2^20 spp")
    ax[1].set_xlabel("CPU ms per evaluation")
    ax[1].set_ylabel("relative L2 error vs 2^20 spp")
    for x in ax:
        x.grid(True, which="both", alpha=0.3)
    ax[0].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(a.images, "speed_accuracy.png"), dpi=110)


if __name__ == "__main__":
    main()
