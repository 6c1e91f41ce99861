#!/usr/bin/env python3
"""The tolerance report page.

Reads report.json and trials.csv (written by `caustic tolerance`) and the caustic arrays it
leaves in a temporary folder (nominal.npy, target.npy, support.npy, studyK_typical.npy,
studyK_worst.npy: irradiance in W/mm^2, row 0 at the receiver's +y edge), and writes one
self-contained HTML file: every figure is drawn by matplotlib and embedded as a PNG data URI,
the style sheet is inline, nothing is fetched.

    make_report.py --report report.json --trials trials.csv --arrays DIR --out page.html
"""

import argparse
import base64
import csv
import html
import io
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.ticker  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# Metrics drawn against precision in the sweep, in this order.
SWEEP_METRICS = [
    "relrms_nominal",
    "ssim_nominal",
    "relrms_target",
    "ssim_target",
    "efficiency",
    "centroid_shift_nominal_mm",
]

STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1250px; color: #222; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; }
table { border-collapse: collapse; margin: .5em 0 1.5em 0; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th { background: #f2f2f2; } td.l, th.l { text-align: left; }
.pass { color: #1a7f37; font-weight: bold; } .fail { color: #b42318; font-weight: bold; }
.note { color: #555; font-size: .9em; max-width: 60em; }
figure { margin: 1em 0; } figcaption { color: #555; font-size: .9em; }
img { max-width: 100%; }
"""


def fmt(v, digits=4):
    if v is None:
        return "&mdash;"
    if isinstance(v, float):
        if math.isinf(v):
            return "&infin;" if v > 0 else "&minus;&infin;"
        if math.isnan(v):
            return "&mdash;"
    if isinstance(v, (int, float)):
        return f"{v:.{digits}g}"
    return html.escape(str(v))


def percent(v):
    return f"{100.0 * v:.1f}%"


def embed(fig, alt):
    buf = io.BytesIO()
    # Fixed layouts, no bbox_inches="tight" or tight_layout: each costs a full extra draw.
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def read_trials(path):
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows.append(r)
    return rows


def column(rows, key, kind, precision):
    out = []
    for r in rows:
        if r["set"] == kind and float(r["precision_mm"]) == precision:
            out.append(float(r[key]))
    return np.array(out, dtype=float)


def receiver_extent(rep):
    rc = rep["scene"]["receiver"]
    return (rc["x_mm"][0], rc["x_mm"][1], rc["y_mm"][0], rc["y_mm"][1])


def image_figure(rep, arrays, k, study):
    """Target, nominal, typical and worst caustics; their differences; the target support."""
    ext = receiver_extent(rep)
    target = arrays["target"]
    nominal = arrays["nominal"]
    typical = arrays[f"study{k}_typical"]
    worst = arrays[f"study{k}_worst"]
    support = arrays["support"]
    vmax = float(np.percentile(np.concatenate([nominal.ravel(), target.ravel()]), 99.9))
    vmax = vmax if vmax > 0 else 1.0
    diffs = [nominal - target, typical - nominal, worst - nominal]
    dlim = max(float(np.percentile(np.abs(d), 99.9)) for d in diffs)
    dlim = dlim if dlim > 0 else 1.0
    p = study["precision_mm"]
    fig, axes = plt.subplots(2, 4, figsize=(16, 8.2))
    fig.subplots_adjust(left=0.05, right=0.97, bottom=0.07, top=0.9, wspace=0.35, hspace=0.3)
    top = [
        (target, "target"),
        (nominal, "nominal design"),
        (typical, f"typical trial #{study['typical_trial']}"),
        (worst, f"worst trial #{study['worst_trial']}"),
    ]
    for ax, (img, title) in zip(axes[0], top):
        im = ax.imshow(img, extent=ext, origin="upper", cmap="inferno", vmin=0, vmax=vmax)
        ax.set_title(title)
    fig.colorbar(im, ax=list(axes[0]), shrink=0.8, label="irradiance (W/mm²)")
    bottom = [
        (diffs[0], "nominal − target"),
        (diffs[1], "typical − nominal"),
        (diffs[2], "worst − nominal"),
    ]
    for ax, (img, title) in zip(axes[1][:3], bottom):
        dm = ax.imshow(img, extent=ext, origin="upper", cmap="RdBu_r", vmin=-dlim, vmax=dlim)
        ax.set_title(title)
    fig.colorbar(dm, ax=list(axes[1][:3]), shrink=0.8, label="difference (W/mm²)")
    axes[1][3].imshow(support, extent=ext, origin="upper", cmap="Greys", vmin=0, vmax=1)
    axes[1][3].set_title("target support (efficiency)")
    for ax in axes.ravel():
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
    fig.suptitle(f"precision {p:g} mm: caustics on the receiver")
    return embed(fig, f"caustics at precision {p:g} mm")


def histogram_figure(rep, rows, study):
    p = study["precision_mm"]
    metrics = [m for m in rep["metrics"]]
    keep = []
    for m in metrics:
        v = column(rows, m["key"], "study", p)
        v = v[np.isfinite(v)]
        if v.size:
            keep.append((m, v))
    ncol = 4
    nrow = max(1, math.ceil(len(keep) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(16, 2.9 * nrow), squeeze=False)
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.06, top=0.93, wspace=0.22, hspace=0.45)
    specs = rep["specs"]
    for ax, (m, v) in zip(axes.ravel(), keep):
        lo, hi = float(v.min()), float(v.max())
        if hi <= lo:
            span = abs(lo) * 1e-6 or 1e-12
            lo, hi = lo - span, hi + span
        ax.hist(v, bins=min(40, max(8, v.size // 5)), range=(lo, hi), color="#4c72b0")
        nominal = rep["nominal"].get(m["key"])
        if nominal is not None and math.isfinite(nominal):
            ax.axvline(nominal, color="k", lw=1.2, label="nominal")
        ax.axvline(float(np.mean(v)), color="#dd8452", lw=1.2, ls="--", label="mean")
        for s in specs:
            key, limit = split_spec(s)
            if key == m["key"]:
                ax.axvline(limit, color="#b42318", lw=1.5, ls=":", label="spec")
        unit = f" ({m['unit']})" if m["unit"] else ""
        ax.set_title(m["label"] + unit, fontsize=9)
        ax.tick_params(labelsize=8)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(4))
        ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(4, integer=True))
    for ax in axes.ravel()[len(keep):]:
        ax.axis("off")
    fig.suptitle(f"precision {p:g} mm: {len(rows_of(rows, 'study', p))} trials")
    return embed(fig, f"histograms of the metrics at precision {p:g} mm")


def rows_of(rows, kind, p):
    return [r for r in rows if r["set"] == kind and float(r["precision_mm"]) == p]


def split_spec(text):
    for op in ("<=", ">=", "<", ">"):
        if op in text:
            key, limit = text.split(op, 1)
            return key, float(limit)
    return text, float("nan")


def sensitivity_figure(rep, study):
    s = study["sensitivity"]
    nx, ny = s["regions"]
    m = np.array(s["relrms_nominal"], dtype=float).reshape(ny, nx)
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.1, top=0.92)
    mesh = ax.pcolormesh(s["x_edges_mm"], s["y_edges_mm"], m, cmap="magma", shading="flat")
    fig.colorbar(mesh, ax=ax, label="relative RMS vs nominal, errors in this region only")
    ap = rep["scene"]["aperture_mm"]
    x0, x1 = ap["x"]
    y0, y1 = ap["y"]
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="c", lw=1.5, label="aperture")
    ax.set_aspect("equal")
    ax.set_xlabel("x on the surface (mm)")
    ax.set_ylabel("y on the surface (mm)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"sensitivity at {study['precision_mm']:g} mm ({nx} x {ny} regions)")
    return embed(fig, f"sensitivity map at precision {study['precision_mm']:g} mm")


def sweep_figure(rep):
    sweep = sorted(rep["sweep"], key=lambda s: s["precision_mm"])
    ps = np.array([s["precision_mm"] for s in sweep])
    labels = {m["key"]: m for m in rep["metrics"]}
    fig, axes = plt.subplots(2, 4, figsize=(17, 7.5))
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.08, top=0.9, wspace=0.25, hspace=0.35)
    flat = axes.ravel()
    for ax, key in zip(flat, SWEEP_METRICS):
        mean = np.array([nan(s["summary"][key]["mean"]) for s in sweep])
        p50 = np.array([nan(s["summary"][key]["p50"]) for s in sweep])
        p95 = np.array([nan(s["summary"][key]["p95"]) for s in sweep])
        ax.plot(ps, mean, "o-", color="#4c72b0", label="mean")
        ax.plot(ps, p50, "s--", color="#55a868", label="median")
        ax.plot(ps, p95, "^:", color="#c44e52", label="95% of trials at least this good")
        for st in rep["studies"]:
            ax.plot(st["precision_mm"], nan(st["summary"][key]["mean"]), "kD", ms=7)
        nominal = rep["nominal"].get(key)
        if nominal is not None and math.isfinite(nominal) and not key.endswith("_nominal") \
                and not key.endswith("_nominal_mm"):
            ax.axhline(nominal, color="k", lw=1, label="nominal")
        for s in rep["specs"]:
            k, limit = split_spec(s)
            if k == key:
                ax.axhline(limit, color="#b42318", lw=1.5, ls=":", label="spec")
        ax.set_xscale("log")
        m = labels[key]
        unit = f" ({m['unit']})" if m["unit"] else ""
        ax.set_title(m["label"] + unit, fontsize=10)
        ax.set_xlabel("precision (mm)")
        ax.legend(fontsize=7)
    # Yield of every spec and of all together, with the Wilson interval.
    ax = flat[len(SWEEP_METRICS)]
    names = [y["spec"] for y in sweep[0]["yield"]] if sweep else []
    for i, name in enumerate(names):
        y = np.array([s["yield"][i]["yield"] for s in sweep])
        lo = np.array([s["yield"][i]["wilson95"][0] for s in sweep])
        hi = np.array([s["yield"][i]["wilson95"][1] for s in sweep])
        ax.errorbar(ps, y, yerr=[y - lo, hi - y], fmt="o-", capsize=3, label=name)
    ax.axhline(rep["yield_goal"], color="k", ls="--", lw=1, label="yield goal")
    if rep["required_precision_mm"] is not None:
        ax.axvline(rep["required_precision_mm"], color="#55a868", lw=1.5, label="required")
    ax.set_xscale("log")
    ax.set_ylim(-0.03, 1.03)
    ax.set_title("yield (95% Wilson interval)", fontsize=10)
    ax.set_xlabel("precision (mm)")
    ax.legend(fontsize=7)
    flat[len(SWEEP_METRICS) + 1].axis("off")
    n = sweep[0]["trials"] if sweep else 0
    fig.suptitle(f"metrics against precision ({n} trials per point; diamonds: the studies' means)")
    return embed(fig, "metrics and yield against precision")


def nan(v):
    return float("nan") if v is None else float(v)


def header_table(rep):
    sc = rep["scene"]
    r = rep["render"]
    light = sc["light"]
    mat = sc["material"]
    rc = sc["receiver"]
    model = rep["model"]
    if light["type"] == "point":
        light_s = f"point at {tuple(light['position_mm'])} mm, {light['intensity_w_per_sr']:g} W/sr"
    else:
        light_s = f"directional {tuple(light['direction'])}, {light['irradiance_w_per_mm2']:g} W/mm²"
    if mat["type"] == "reflective":
        mat_s = f"mirror, reflectance {mat['reflectance']:g}"
    else:
        mat_s = f"refractive, ior {mat['ior']:g} (outside {mat['ior_outside']:g})"
    model_s = f"{model['type']} on the {model['on']}; precision = {model['precision_means']}"
    if "correlation_length_mm" in model:
        model_s += f"; correlation {model['correlation']}, l = {model['correlation_length_mm']:g} mm"
    items = [
        ("design", rep["design"]["folder"]),
        ("scene", f"{rep['design']['scene']} {sc['name']}"),
        ("surface", f"{sc['control_points'][0]} x {sc['control_points'][1]} control points, "
                    f"{sc['patches']} patches, pitch {sc['pitch_mm'][0]:.4g} x "
                    f"{sc['pitch_mm'][1]:.4g} mm, aperture x {sc['aperture_mm']['x']} y "
                    f"{sc['aperture_mm']['y']} mm"),
        ("light", light_s),
        ("material", mat_s),
        ("receiver", (f"z = {rc['z_mm']:g} mm, x {rc['x_mm']} y {rc['y_mm']} mm, "
                      if rc.get("z_mm") is not None else
                      f"plane through {rc['origin_mm']} mm, normal {rc['normal']}, "
                      f"u {rc['u']}: u {rc['x_mm']} v {rc['y_mm']} mm, ")
                     + f"{rc['resolution'][0]} x {rc['resolution'][1]} pixels"),
        ("rendering", f"{r['backend']}, {r['samples_per_patch']} samples per patch "
                      f"(design: {r['design_samples_per_patch']}), {r['sampler']} sampler, "
                      f"{r['splat']} splat, the same samples for nominal and trials"),
        ("error model", model_s),
        ("trials", f"{rep['trials']} per precision, seed {rep['seed']}"),
        ("specs", ", ".join(rep["specs"])),
        ("metrics", f"renders smoothed by a Gaussian of {rep['metric_blur_px']:g} px before "
                    f"comparison; target support: target above "
                    f"{rep['support']['fraction_of_target_peak']:g} of its peak "
                    f"({rep['support']['pixels']} pixels)"),
        ("flux", f"{rep['flux']['source_w']:.5g} W onto the surface, "
                 f"{rep['flux']['nominal_on_receiver_w']:.5g} W on the receiver (nominal), "
                 f"target {rep['flux']['target_w']:.5g} W"),
    ]
    items.insert(0, ("design", robust_words(rep.get("robust_design"))))
    rows = [(k, html.escape(str(v))) for k, v in items]
    summary = rep["design"].get("summary")
    if isinstance(summary, dict):
        # The design run's scalar results (best MSE, iterations, ...), as written.
        for k, v in summary.items():
            if k == "scene" and isinstance(v, str):
                # As the design folder records it: relative to the folder (its own record).
                rows.append(("design: scene (from the design folder)", html.escape(v)))
            elif isinstance(v, str):
                rows.append((f"design: {k}", html.escape(v)))
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                rows.append((f"design: {k}", fmt(v)))
    out = ["<table>"]
    for k, v in rows:
        out.append(f'<tr><th class="l">{html.escape(k)}</th><td class="l">{v}</td></tr>')
    out.append("</table>")
    return "\n".join(out)


def robust_words(rec):
    """A robust design's record (summary.json's "robust") in words; a nominal design's None."""
    if not isinstance(rec, dict):
        return "nominal (the scene's objective alone)"
    model = rec.get("model", {})
    kind = model.get("type", "?")
    if "correlation_length_mm" in model:
        kind += f" (correlation length {model['correlation_length_mm']:g} mm)"
    best = rec.get("best", {})
    return (f"robust: the mean over {rec.get('perturbations')} perturbations of the {kind} model "
            f"at {rec.get('precision_mm'):g} mm (seed {rec.get('seed')}); best surface: "
            f"expected MSE {fmt(best.get('expected_mse'))}, nominal MSE {fmt(best.get('nominal_mse'))}")


def comparison_section(rep):
    """This design against the other design of the same scene (`--compare`)."""
    c = rep.get("comparison")
    if not c:
        return ""
    names = {"relrms_nominal": "relrms_nominal (degradation)", "relrms_target": "relrms_target",
             "ssim_target": "ssim_target", "efficiency": "efficiency"}
    this_kind = "robust" if rep.get("robust_design") else "nominal"
    out = ["<h2>Against the other design</h2>",
           f"<p>This design ({this_kind}) and {html.escape(c['other_design'])} "
           f"({'robust' if c['studies'] and c['studies'][0]['other']['robust_design'] else 'nominal'}), "
           "a design of the same scene, studied with the same options, seed and error fields.</p>"]
    for st in c["studies"]:
        out.append(f"<h3>Precision {st['precision_mm']:g} mm</h3>")
        out.append('<table><tr><th class="l">metric</th><th>this: nominal</th><th>this: mean</th>'
                   "<th>other: nominal</th><th>other: mean</th><th>mean, this / other</th></tr>")
        for key, label in names.items():
            a, b = st["this"], st["other"]
            ratio = (a["mean"][key] / b["mean"][key]) if b["mean"][key] else None
            out.append(f'<tr><td class="l">{html.escape(label)}</td><td>{fmt(a["nominal"][key])}</td>'
                       f'<td>{fmt(a["mean"][key])}</td><td>{fmt(b["nominal"][key])}</td>'
                       f'<td>{fmt(b["mean"][key])}</td><td>{fmt(ratio)}</td></tr>')
        for ya, yb in zip(st["this"]["yield"], st["other"]["yield"]):
            out.append(f'<tr><td class="l">yield {html.escape(ya["spec"])}</td><td></td>'
                       f'<td>{ya["passes"]} / {ya["trials"]}</td><td></td>'
                       f'<td>{yb["passes"]} / {yb["trials"]}</td><td></td></tr>')
        out.append("</table>")
    return "\n".join(out)


def yield_table(rep):
    out = ['<table><tr><th class="l">precision</th><th class="l">spec</th><th>passes</th>'
           "<th>yield</th><th>95% Wilson interval</th></tr>"]
    for st in rep["studies"]:
        for y in st["yield"]:
            cls = "pass" if y["yield"] >= rep["yield_goal"] else "fail"
            out.append(
                f'<tr><td class="l">{st["precision_mm"]:g} mm</td><td class="l">{html.escape(y["spec"])}</td>'
                f'<td>{y["passes"]} / {y["trials"]}</td><td class="{cls}">{percent(y["yield"])}</td>'
                f'<td>{percent(y["wilson95"][0])} to {percent(y["wilson95"][1])}</td></tr>')
    out.append("</table>")
    return "\n".join(out)


def stats_table(rep, study):
    floor = rep.get("noise_floor") or {}
    cols = ["nominal", "noise floor", "mean", "std", "p50", "p90", "p95", "p99", "worst",
            "worst trial"]
    out = ['<table><tr><th class="l">metric</th>' + "".join(f"<th>{c}</th>" for c in cols) + "</tr>"]
    for m in rep["metrics"]:
        s = study["summary"][m["key"]]
        unit = f" ({m['unit']})" if m["unit"] else ""
        better = {"lower": " ↓", "higher": " ↑"}.get(m["better"], "")
        cells = [rep["nominal"][m["key"]], floor.get(m["key"]), s["mean"], s["std"], s["p50"],
                 s["p90"], s["p95"], s["p99"], s["worst"], s["worst_trial"]]
        out.append(f'<tr><td class="l">{html.escape(m["label"] + unit)}{better}</td>'
                   + "".join(f"<td>{fmt(c)}</td>" for c in cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--report", required=True)
    ap.add_argument("--trials", required=True)
    ap.add_argument("--arrays", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    with open(a.report) as f:
        rep = json.load(f)
    rows = read_trials(a.trials)
    arrays = {}
    for name in os.listdir(a.arrays):
        if name.endswith(".npy"):
            arrays[name[:-4]] = np.load(os.path.join(a.arrays, name))

    body = [f"<h1>Milling-tolerance report: {html.escape(rep['scene']['name'] or rep['design']['folder'])}</h1>"]
    body.append(header_table(rep))
    body.append("<h2>Verdict</h2>")
    body.append(yield_table(rep))
    if rep["sweep"]:
        rp = rep["required_precision_mm"]
        goal = percent(rep["yield_goal"])
        if rp is not None:
            body.append(f"<p>Across the sweep, every spec holds in at least {goal} of the trials "
                        f"for every precision up to <b>{rp:g} mm</b>.</p>")
        else:
            body.append(f"<p>No swept precision keeps every spec in {goal} of the trials.</p>")
    body.append('<p class="note">Yield is the share of trials meeting the spec; the Wilson '
                "interval is where the true yield lies with 95% confidence given the number of "
                "trials. pXX in the tables is the level that XX% of the trials meet or beat "
                "(↓ lower is better, ↑ higher is better). Comparisons with the nominal use the "
                "same light samples, so they show the milling errors, not sampling noise; the "
                "noise floor column is what sampling noise alone gives: the nominal surface "
                f"rendered with other samples ({rep['noise_floor_renders']} jittered sample "
                "sets), measured like a trial.</p>")
    comparison = comparison_section(rep)
    if comparison:
        body.append(comparison)
    for k, st in enumerate(rep["studies"]):
        p = st["precision_mm"]
        body.append(f"<h2>Precision {p:g} mm ({html.escape(rep['model']['type'])})</h2>")
        body.append("<figure>" + image_figure(rep, arrays, k, st) + "<figcaption>Top: target, "
                    "nominal design, the typical trial (primary metric nearest its median) and "
                    "the worst trial, on one colour scale. Bottom: differences on one diverging "
                    "scale (red: more light than the reference) and the target's support."
                    "</figcaption></figure>")
        body.append(stats_table(rep, st))
        body.append("<figure>" + histogram_figure(rep, rows, st) + "<figcaption>One histogram "
                    "per metric over the trials; solid black line: the nominal design's value, "
                    "dashed orange: the mean, dotted red: the spec limit.</figcaption></figure>")
        if st.get("sensitivity"):
            s = st["sensitivity"]
            body.append("<figure>" + sensitivity_figure(rep, st) + "<figcaption>The surface cut "
                        f"into {s['regions'][0]} x {s['regions'][1]} regions of control points; "
                        "each region perturbed alone with the study's error model "
                        f"({s['trials_per_region']} trials). Bright regions hurt most. The "
                        f"regions' errors added in quadrature give a relative RMS of "
                        f"{s['rss_relrms_nominal']:.4g} (the full study's mean: "
                        f"{st['summary']['relrms_nominal']['mean']:.4g}).</figcaption></figure>")
    if rep["sweep"]:
        body.append("<h2>Metrics against precision</h2>")
        body.append("<figure>" + sweep_figure(rep) + "<figcaption>Where the curves leave the "
                    "nominal and cross the spec is where the pattern is lost.</figcaption></figure>")
    body.append('<p class="note">Files: report.json (every number), trials.csv (one row per '
                "trial), images/ (linear EXR in W/mm² and PNG views on one white level), surfaces/*.json (the typical and "
                "worst trials' surfaces, for caustic render).</p>")
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>Tolerance report</title><style>{STYLE}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
    with open(a.out, "w", encoding="utf-8") as f:
        f.write(page)
    return 0


if __name__ == "__main__":
    sys.exit(main())
