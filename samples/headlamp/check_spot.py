#!/usr/bin/env python3
"""Checks a headlamp design's caustic against the sample's acceptance figures:

  outside   no pixel of the receiver outside the spot brighter than 5% of the spot's mean
  inside    the irradiance inside the spot varies by at most 20% RMS (standard deviation over
            the mean)

    python3 check_spot.py DESIGN_DIR [--scene scene|road] [--band PX] [--json]

DESIGN_DIR is a design folder (caustic.exr, W/mm^2 on the receiver, read through oiiotool) of
the sample's scene.json (the wall, the default) or road.json (--scene road). The spot is that
scene's trapezoid in make_scene.py (pixels at least half covered). --band PX (default 0)
leaves a transition band of PX pixels on both sides of the spot's edge out of both figures:
with 0 every pixel counts. Prints the figures with the band 0 and with PX; exits 0 when they
pass with the band given, 1 otherwise.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_scene import spot_mask  # noqa: E402

OUTSIDE_MAX = 0.05
INSIDE_RMS_MAX = 0.20


def read_exr(path):
    with tempfile.TemporaryDirectory() as d:
        tif = os.path.join(d, "caustic.tif")
        subprocess.run(["oiiotool", path, "-d", "float", "-o", tif], check=True)
        return np.asarray(Image.open(tif), dtype=np.float64)


def grow(mask, px):
    """mask grown by px pixels (8-neighbourhood: Chebyshev distance <= px)."""
    m = mask.copy()
    for _ in range(px):
        p = np.pad(m, 1)
        m = np.zeros_like(m)
        for dy in (0, 1, 2):
            for dx in (0, 1, 2):
                m |= p[dy:dy + mask.shape[0], dx:dx + mask.shape[1]]
    return m


def figures(img, spot, band):
    inside = ~grow(~spot, band)   # the spot less a band inside its edge
    outside = ~grow(spot, band)   # the patch less the spot and a band around it
    mean = img[inside].mean()
    return {
        "band_px": band,
        "spot_mean_w_per_mm2": mean,
        "outside_max_over_spot_mean": img[outside].max() / mean,
        "inside_rms_over_mean": img[inside].std() / mean,
        "inside_min_over_mean": img[inside].min() / mean,
        "inside_max_over_mean": img[inside].max() / mean,
        "flux_share_in_spot": img[spot].sum() / img.sum(),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("design")
    ap.add_argument("--scene", choices=("scene", "road"), default="scene")
    ap.add_argument("--band", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    img = read_exr(os.path.join(a.design, "caustic.exr"))
    spot = spot_mask(a.scene) >= 0.5
    if img.shape != spot.shape:
        sys.exit("check_spot: %s is %s pixels, the receiver of %s.json %s" %
                 (a.design, img.shape, a.scene, spot.shape))
    rows = [figures(img, spot, 0)] + ([figures(img, spot, a.band)] if a.band else [])
    ok = (rows[-1]["outside_max_over_spot_mean"] <= OUTSIDE_MAX and
          rows[-1]["inside_rms_over_mean"] <= INSIDE_RMS_MAX)
    if a.json:
        print(json.dumps({"figures": rows, "pass": ok}, indent=2))
    else:
        for r in rows:
            print("band %d px: outside max %.3f of the spot's mean (<= %.2f), inside RMS %.3f "
                  "(<= %.2f), inside min %.2f max %.2f, %.1f%% of the receiver's flux in the spot"
                  % (r["band_px"], r["outside_max_over_spot_mean"], OUTSIDE_MAX,
                     r["inside_rms_over_mean"], INSIDE_RMS_MAX, r["inside_min_over_mean"],
                     r["inside_max_over_mean"], 100 * r["flux_share_in_spot"]))
        print("pass" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
