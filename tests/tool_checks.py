"""What the tests of the package's tools share: a tool run as `python3 -m vibroshear.<module>`
as a user would, the checks that a PNG is a real image, the data markers a figure draws.
"""

import os
import subprocess
import sys

import numpy as np

PLOT = "vibroshear.plot"
RENDER = "vibroshear.render_snapshot"
PYTHON = sys.executable

FIGURES = ["mu_vs_u", "mu_ratio_vs_gamma", "sigmaH_vs_gamma", "H_vs_gamma", "phase_diagram", "H_histograms",
           "energy_penalty_vs_u"]


def run(module, *args):
    return subprocess.run([PYTHON, "-m", module, *args], capture_output=True, text=True, timeout=300)


class ImageChecks:
    def assert_real_png(self, path, min_w=600, min_h=400):
        import matplotlib.image as mpimg

        self.assertTrue(os.path.isfile(path), "%s was not written" % path)
        self.assertGreater(os.path.getsize(path), 20000, "%s is suspiciously small" % path)
        with open(path, "rb") as fh:
            self.assertEqual(fh.read(8), b"\x89PNG\r\n\x1a\n", "%s is not a PNG" % path)
        img = mpimg.imread(path)
        self.assertGreaterEqual(img.shape[1], min_w, "%s: too narrow" % path)
        self.assertGreaterEqual(img.shape[0], min_h, "%s: too low" % path)
        rgb = img[..., :3].reshape(-1, 3)
        self.assertGreater(float(rgb.std()), 0.02, "%s is (nearly) one flat colour" % path)
        colours = np.unique((rgb[::7] * 255).astype(np.uint8), axis=0)
        self.assertGreater(len(colours), 30, "%s has only %d colours" % (path, len(colours)))
        # Not blank: a good share of the pixels is not background white.
        ink = np.mean(rgb.min(axis=1) < 0.9)
        self.assertGreater(ink, 0.01, "%s is almost empty" % path)


OVERLAYS = ("bistable", "branch:dense", "branch:dilated", "overlap_exceeded")


def overlay_points(fig, gid):
    """(x, y) of the markers of the overlay `gid` (plot_style.flag_overlays) in every axes."""
    return sorted((float(x), float(y)) for ax in fig.axes for line in ax.lines if line.get_gid() == gid
                  for x, y in zip(line.get_xdata(), line.get_ydata()))


def legend_labels(fig):
    """The labels of every legend of the figure and its axes."""
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [t.get_text() for leg in legends for t in leg.get_texts()]


def plotted_points(fig):
    """(x, y, marker face colour) of every data marker of the first axes (not the flags'
    overlays)."""
    out = []
    for line in fig.axes[0].lines:
        if line.get_gid() in OVERLAYS:
            continue
        if line.get_linestyle() not in ("None", "none", " ", ""):
            continue
        if line.get_marker() in (None, "None", "none", ""):
            continue
        for x, y in zip(np.asarray(line.get_xdata(), float),
                        np.asarray(line.get_ydata(), float)):
            out.append((x, y, line.get_markerfacecolor()))
    return out


def matplotlib_rgba(c):
    import matplotlib.colors as mcolors

    return mcolors.to_rgba(c)
