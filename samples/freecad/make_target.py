#!/usr/bin/env python3
"""Writes ring.png beside this script: a bright ring around a spot on a dim ground, 64 x 64,
the target of the FreeCAD workbench's sample session (tests/plugin/freecad/gui_session.py).
"""
import os

import matplotlib.image
import numpy as np

n = 64
y, x = np.mgrid[0:n, 0:n]
r = np.hypot(x - (n - 1) / 2, y - (n - 1) / 2) / (n / 2)
img = 0.15 + np.exp(-((r - 0.6) / 0.12) ** 2) + 0.8 * np.exp(-(r / 0.18) ** 2)
img /= img.max()
matplotlib.image.imsave(os.path.join(os.path.dirname(os.path.abspath(__file__)), "ring.png"),
                        img, cmap="gray", vmin=0, vmax=1)
