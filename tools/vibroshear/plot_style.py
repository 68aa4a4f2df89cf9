"""The look every figure of vibroshear.plot shares: the markers and colours of the phases,
a colour per pressure and a marker per amplitude, numbers as mathtext, log-axis limits,
points with error bars, the legend at the right, and the saving of a figure as PNG (and
PDF). vibroshear.plot, plot_figures and plot_phase_diagram draw with these.
"""

import math
import os

import numpy as np

import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.transforms import blended_transform_factory

from . import results as vr  # the one reader of results files

PHASES = vr.PHASE_CODES          # none -1, no_weakening 0, weakening 1, superlubric 2, undetermined 3
NONE, UNDETERMINED = PHASES["none"], PHASES["undetermined"]
PHASE_LABEL = {0: "no weakening", 1: "weakening", 2: "superlubric ($\\mu < 0.01$)",
               3: "undetermined (straddles a boundary)"}
PHASE_STYLE = {0: dict(marker="o", color="#4477aa"),
               1: dict(marker="s", color="#ee7733"),
               2: dict(marker="*", color="#cc3311")}
UNDETERMINED_STYLE = dict(marker="D", color="#6f4e9e")
FAILED_STYLE = dict(marker="x", color="0.55")
REGION_ALPHA = {0: 0.09, 1: 0.10, 2: 0.16}  # tint of the predicted regions, phase diagram
STATUS = vr.STATUS_CODES
AMPLITUDE_MARKERS = ["o", "s", "^", "D", "v", "P", "X", "<", ">", "h"]

GAMMA_ONSET = vr.GAMMA_ONSET            # eq. 2
GAMMA_INDEPENDENT = vr.GAMMA_INDEPENDENT  # eq. 3
MU_SUPERLUBRIC = 0.01
U_SUPERLUBRIC = vr.U_SUPERLUBRIC

P_LABEL = r"$p/(\rho V^2)$"


# ----------------------------------------------------------------------------------
# Formatting
# ----------------------------------------------------------------------------------

def fmt_num(v):
    """A number as mathtext without the dollars: 0.3, 10^{-3}, 3\\times10^{-4}."""
    if not np.isfinite(v):
        return "nan"
    if v == 0:
        return "0"
    e = int(math.floor(math.log10(abs(v)) + 1e-9))
    if -2 <= e <= 3:
        text = "%.*f" % (max(0, 2 - e), v)
        return text.rstrip("0").rstrip(".") if "." in text else text
    m = v / 10.0 ** e
    if abs(abs(m) - 1) < 5e-3:
        return "%s10^{%d}" % ("-" if m < 0 else "", e)
    return "%.2g\\times10^{%d}" % (m, e)


def fmt_pm(value, err):
    """value +- err, err to two significant digits and value to the same place."""
    if not (np.isfinite(err) and err > 0):
        return "%.3g" % value
    digits = vr.error_decimals(err)
    return "%.*f \\pm %.*f" % (digits, value, digits, err)


def p_label(p):
    return "$p/(\\rho V^2) = %s$" % fmt_num(p)


def a_label(A):
    return "$A/d = %s$" % fmt_num(A)


def pressure_colours(pressures):
    cmap = plt.get_cmap("viridis")
    k = len(pressures)
    pos = [0.45] if k == 1 else np.linspace(0.0, 0.85, k)
    return {p: cmap(x) for p, x in zip(pressures, pos)}


def no_minor_labels(fig):
    """Log axes with a short range label their minor ticks, which then collide."""
    from matplotlib.ticker import NullFormatter

    for ax in fig.axes:
        if ax.get_xscale() == "log":
            ax.xaxis.set_minor_formatter(NullFormatter())
        if ax.get_yscale() == "log":
            ax.yaxis.set_minor_formatter(NullFormatter())


def setup_style():
    plt.rcParams.update({
        "font.size": 10,
        "axes.labelsize": 11,
        "axes.titlesize": 11,
        "legend.fontsize": 8.5,
        "xtick.labelsize": 9.5,
        "ytick.labelsize": 9.5,
        "xtick.direction": "in",
        "ytick.direction": "in",
        "xtick.top": True,
        "ytick.right": True,
        "legend.frameon": True,
        "legend.framealpha": 0.9,
        "legend.edgecolor": "0.8",
        "lines.markersize": 5,
        "errorbar.capsize": 2,
        "savefig.bbox": "tight",
        "savefig.pad_inches": 0.03,
        "mathtext.fontset": "dejavusans",
    })


def log_limits(values, pad=1.6):
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return 0.1, 10.0
    lo, hi = values.min() / pad, values.max() * pad
    if hi / lo < 100:  # at least two decades, so that two labelled ticks show
        mid = math.sqrt(lo * hi)
        lo, hi = mid / 10, mid * 10
    return lo, hi


def no_data(ax, text="no jobs to show"):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center",
            fontsize=11, color="0.4")


def errorbar_points(ax, x, y, yerr, colour, marker, hollow, zorder=3):
    """Points with error bars; hollow markers where `hollow` (drifting jobs)."""
    yerr = np.where(np.isfinite(yerr) & (yerr > 0), yerr, 0.0)
    for mask, face in ((~hollow, colour), (hollow, "white")):
        if not mask.any():
            continue
        ax.errorbar(x[mask], y[mask], yerr=yerr[mask], fmt=marker, color=colour,
                    mfc=face, mec=colour, mew=1.0, elinewidth=0.9, ms=5, zorder=zorder)


ONE_RUN_ERROR = ("one run's error (a lower bound: runs differing only in seed scatter 2 to 13 "
                 "times more at rest)")
COMBINED_ERROR = "combined error of %s replicas (docs/model.md §4)"


def replica_range(counts):
    counts = np.asarray(counts)
    lo, hi = int(counts.min()), int(counts.max())
    return str(lo) if lo == hi else "%d to %d" % (lo, hi)


def error_statement(n_finished, what="bars"):
    """What the error bars of points with `n_finished` finished replicas each are, as
    sentences: the combined error of R replicas, one run's error (a lower bound), or both
    (each with its count of points) for a mix."""
    n = np.asarray(n_finished, dtype=np.int64)
    n = n[n > 0]
    if not n.size:
        return []
    many, lone = n[n >= 2], n[n == 1]
    if not lone.size:
        return ["%s: %s" % (what, COMBINED_ERROR % replica_range(many))]
    if not many.size:
        return ["%s: %s" % (what, ONE_RUN_ERROR)]
    return ["%s: %s, %d point(s)" % (what, COMBINED_ERROR % replica_range(many), many.size),
            "%s: %s, %d point(s)" % (what, ONE_RUN_ERROR, lone.size)]


def wrap(text, width=46):
    import textwrap

    return "\n".join(textwrap.wrap(text, width))


def error_handles(res, sel, what="bars"):
    """Legend entries saying what the error bars of the points `sel` are."""
    return [Line2D([], [], ls="none", marker="|", ms=9, mew=1.0, color="0.3", label=wrap(text), gid="errors")
            for text in error_statement(res.n_finished[sel & res.valid], what)]


def status_handles(res, sel, what="bars"):
    handles = error_handles(res, sel, what)
    if (res.drifting & sel).any():
        handles.append(Line2D([], [], ls="none", marker="o", mfc="white", mec="0.3",
                              label="hollow: drifting (not steady)"))
    return handles


# Bistable points (docs/model.md §3.3: replicas on two branches), their branches' values,
# and points whose peak overlap passed scene.max_overlap (§10).
BISTABLE_COLOUR = "#009988"
BISTABLE_STYLE = dict(marker="o", ms=13, mfc="none", mec=BISTABLE_COLOUR, mew=1.5)
BRANCH_STYLE = {"dense": dict(marker="v", ms=4.5, mfc=BISTABLE_COLOUR, mec=BISTABLE_COLOUR, mew=0.8),
                "dilated": dict(marker="^", ms=4.5, mfc="white", mec=BISTABLE_COLOUR, mew=0.8)}
OVERLAP_STYLE = dict(marker="x", ms=4.5, color="black", mew=1.0)


def bistable_label():
    return wrap("ring: bistable (replicas on two branches, dense and dilated)")


def overlap_label(res):
    return "×: peak overlap > scene.max_overlap (%s d)" % fmt_num(res.max_overlap_bound)


def flag_overlays(ax, res, sel, x, y, branches=None, zorder=6):
    """Over the points `sel` at (x, y): a ring on each bistable point (with, when
    `branches` = (dense, dilated) values are given, both branches' values joined by a
    dotted line) and a small cross on each point whose peak overlap passed the bound;
    returns their legend entries."""
    handles = []
    b = sel & res.bistable & np.isfinite(x) & np.isfinite(y)
    if b.any():
        ax.plot(x[b], y[b], ls="none", zorder=zorder, gid="bistable", **BISTABLE_STYLE)
        handles.append(Line2D([], [], ls="none", label=bistable_label(), **BISTABLE_STYLE))
        if branches is not None:
            dense, dilated = (np.asarray(v, dtype=float) for v in branches)
            both = b & np.isfinite(dense) & np.isfinite(dilated)
            for i in np.flatnonzero(both):
                ax.plot([x[i], x[i]], [dense[i], dilated[i]], color=BISTABLE_COLOUR, lw=0.8, ls=":",
                        zorder=zorder - 1)
            for name, values in (("dense", dense), ("dilated", dilated)):
                r = b & np.isfinite(values)
                if r.any():
                    ax.plot(x[r], values[r], ls="none", zorder=zorder, gid="branch:" + name, **BRANCH_STYLE[name])
                    handles.append(Line2D([], [], ls="none", label="%s branch's mean" % name, **BRANCH_STYLE[name]))
    o = sel & res.overlap_exceeded & np.isfinite(x) & np.isfinite(y)
    if o.any():
        ax.plot(x[o], y[o], ls="none", zorder=zorder + 1, gid="overlap_exceeded", **OVERLAP_STYLE)
        handles.append(Line2D([], [], ls="none", label=overlap_label(res), **OVERLAP_STYLE))
    return handles


# ----------------------------------------------------------------------------------
# Pressures, amplitudes and the legend
# ----------------------------------------------------------------------------------

def amplitude_markers(res):
    amps = res.amplitudes()
    return {A: AMPLITUDE_MARKERS[i % len(AMPLITUDE_MARKERS)] for i, A in enumerate(amps)}


def amplitude_handles(markers):
    if len(markers) < 2:
        return []
    return [Line2D([], [], ls="none", marker=m, color="0.35", label=a_label(A))
            for A, m in markers.items()]


def draw_by_pressure(ax, res, sel, xname, yname, errname, colours, markers):
    """Points coloured by pressure, marker by amplitude; returns the pressure legend."""
    handles = []
    for p in res.pressures():
        rows = sel & (res["p"] == p)
        if not rows.any():
            continue
        for A, m in markers.items():
            r = rows & (res["A"] == A)
            if r.any():
                errorbar_points(ax, res[xname][r], res[yname][r], res[errname][r], colours[p],
                                m, res.drifting[r])
        handles.append(Line2D([], [], ls="none", marker="o", ms=6, color=colours[p],
                              label=p_label(p)))
    return handles


REFERENCE_DASHES = (0, (2.5, 1.2))


def reference_marks(ax, values, colours, length):
    """A short dashed mark at the left edge, at each pressure's reference value (the
    f = 0 jobs have no place on the x axis); returns whether any was drawn."""
    trans = blended_transform_factory(ax.transAxes, ax.transData)
    for p, v in values.items():
        ax.plot([0.0, length], [v, v], transform=trans, color=colours[p], lw=2.0,
                ls=REFERENCE_DASHES, zorder=4, clip_on=False)
    return bool(values)


def side_legend(ax, by_p, reference_label, markers, res, sel, flags=()):
    """The legend right of the axes: the plotted lines, the pressures, the reference
    marks (if reference_label), the amplitudes, the flags' overlays (flag_overlays), what
    the error bars are and the status markers."""
    handles, _ = ax.get_legend_handles_labels()
    extra = list(by_p)
    if reference_label:
        extra.append(Line2D([], [], color="0.3", lw=2.0, ls=REFERENCE_DASHES, label=reference_label))
    extra += amplitude_handles(markers) + list(flags) + status_handles(res, sel)
    ax.legend(handles=handles + extra, loc="upper left", bbox_to_anchor=(1.02, 1.0),
              borderaxespad=0.0)


def save_figure(fig, out, name, dpi, pdf=False):
    """Writes fig as out/name.png (and out/name.pdf); returns the paths written."""
    no_minor_labels(fig)
    paths = [os.path.join(out, name + ".png")]
    fig.savefig(paths[0], dpi=dpi)
    if pdf:
        paths.append(os.path.join(out, name + ".pdf"))
        fig.savefig(paths[1])
    return paths
