"""The figures of vibroshear.accuracy: per observable, the accuracy-cost front of each
state point (the distance from the reference and the error bar, against CPU time).
"""

import math
import os

import numpy as np

from .accuracy_ladders import OBSERVABLES, state_label, states_of

LABEL_OFFSETS = [(4, 3), (4, -9), (-4, 3), (-4, -9), (4, 8), (-4, 8)]

LADDER_STYLES = [
    dict(marker="o", color="#4477aa"), dict(marker="s", color="#ee7733"),
    dict(marker="^", color="#228833"), dict(marker="D", color="#aa3377"),
    dict(marker="v", color="#66ccee"), dict(marker="P", color="#bbbbbb"),
]


def setup_style(plt):
    plt.rcParams.update({
        "font.size": 9.5, "axes.labelsize": 10, "axes.titlesize": 9.5,
        "legend.fontsize": 8, "xtick.labelsize": 8.5, "ytick.labelsize": 8.5,
        "xtick.direction": "in", "ytick.direction": "in", "xtick.top": True,
        "ytick.right": True, "legend.framealpha": 0.9, "legend.edgecolor": "0.8",
        "lines.markersize": 5.5, "errorbar.capsize": 2, "savefig.bbox": "tight",
        "savefig.pad_inches": 0.04, "mathtext.fontset": "dejavusans",
    })


def log_range(values, pad=1.8, decades=1.0):
    v = np.asarray([x for x in values if np.isfinite(x) and x > 0], dtype=float)
    if not v.size:
        return 1e-3, 1.0
    lo, hi = v.min() / pad, v.max() * pad
    if hi / lo < 10 ** decades:
        mid = math.sqrt(lo * hi)
        lo, hi = mid / 10 ** (decades / 2), mid * 10 ** (decades / 2)
    return lo, hi


def figure(plt, ladders, rows, obs, tolerance, rule):
    col, ecol, _, label, short = obs
    states = states_of(rows)
    k = len(states)
    fig, axes = plt.subplots(2, k, figsize=(4.3 * k + 0.6, 6.6), squeeze=False,
                             sharex="col")
    handles = {}
    for c, state in enumerate(states):
        sel = [r for r in rows if r["state"] == state]
        top, bottom = axes[0][c], axes[1][c]
        cpus = [r["cpu"] for r in sel if np.isfinite(r[col]["x"])]
        xlo, xhi = log_range(cpus, pad=1.6, decades=1.0)
        refs = [r for r in sel if r["reference"]]
        tol_values = sorted({tolerance * abs(r[col]["ref"]) for r in refs
                             if np.isfinite(r[col]["ref"])})
        # ranges of the two rows
        diffs = [r[col]["diff"] for r in sel if not r["reference"]]
        combs = [r[col]["comb"] for r in sel if not r["reference"]]
        errs = [r[col]["err"] for r in sel]
        tlo, thi = log_range(diffs + [d + c_ for d, c_ in zip(diffs, combs)] + tol_values,
                             pad=2.0, decades=2.0)
        blo, bhi = log_range(errs + tol_values, pad=2.0, decades=2.0)
        failed = []
        for r in sel:
            lad = ladders[r["ladder_index"]]
            style = LADDER_STYLES[sorted({l.ladder for l in ladders}).index(lad.ladder)
                                  % len(LADDER_STYLES)]
            o = r[col]
            if not np.isfinite(o["x"]):
                failed.append(r["setting"])
                continue
            hollow = r["status"] == "drifting"
            kw = dict(marker=style["marker"], color=style["color"], ls="none", zorder=3,
                      mfc="white" if hollow else style["color"], mec=style["color"])
            if r["reference"]:
                top.axvline(r["cpu"], color=style["color"], ls=":", lw=1.0, zorder=1)
                bottom.errorbar([r["cpu"]], [o["err"]], **dict(kw, ms=10, mew=2.0))
                bottom.annotate("ref", (r["cpu"], o["err"]), xytext=(6, -10),
                                textcoords="offset points", fontsize=7, color="0.3")
                top.annotate("ref " + r["setting"], (r["cpu"], 1), xycoords=("data", "axes fraction"),
                             xytext=(-3, -4), textcoords="offset points", fontsize=6.5,
                             color=style["color"], rotation=90, ha="right", va="top")
            else:
                d, cm = o["diff"], o["comb"]
                if d > 0:
                    lower = min(cm, d - tlo * 1.05) if np.isfinite(cm) else 0
                    upper = cm if np.isfinite(cm) else 0
                    top.errorbar([r["cpu"]], [d], yerr=[[max(lower, 0)], [upper]], **kw)
                else:
                    top.errorbar([r["cpu"]], [tlo * 1.3], marker="v", ls="none",
                                 color=style["color"], zorder=3)
                dx, dy = LABEL_OFFSETS[r["ladder_index"] % len(LABEL_OFFSETS)]
                top.annotate(r["setting"], (r["cpu"], max(d, tlo * 1.3)), xytext=(dx, dy),
                             textcoords="offset points", fontsize=6.5, color=style["color"],
                             ha="left" if dx > 0 else "right")
                bottom.errorbar([r["cpu"]], [o["err"]], **kw)
            handles.setdefault(lad.ladder, plt.Line2D([], [], ls="none", marker=style["marker"],
                                                      color=style["color"], label=lad.ladder + " ladder"))
        # one line: T |x_ref| of the ladders' references (their median when several; each
        # ladder's verdicts use its own)
        lines = [float(np.median(tol_values))] if tol_values else []
        for t in lines:
            for ax in (top, bottom):
                ax.axhline(t, color="#cc3311", ls="--", lw=1.0, zorder=2)
            top.annotate("T |x$_{ref}$|", (xlo, t), xytext=(3, 2),
                         textcoords="offset points", fontsize=7, color="#cc3311")
        for ax, (lo, hi) in ((top, (tlo, thi)), (bottom, (blo, bhi))):
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlim(xlo, xhi)
            ax.set_ylim(lo, hi)
            ax.grid(True, which="major", color="0.92", lw=0.6)
        title = state_label(*state, gamma=sel[0]["Gamma"], tex=True)
        if failed:
            title += "\nfailed (no replica finished): " + ", ".join(failed)
        top.set_title(title)
        bottom.set_xlabel("CPU time (s of one core, replicas summed)")
        if c == 0:
            top.set_ylabel("|%s - reference|" % label)
            bottom.set_ylabel("error bar of %s" % label)
    fig.suptitle("%s against cost: top, distance from the reference (bar: combined error; "
                 "\u25bc at the bottom: equal to it)\nbottom, the error bar itself. "
                 "Tolerance T = %g (%s rule)" % (short, tolerance, rule), fontsize=9)
    fig.legend(handles=list(handles.values()) + [
        plt.Line2D([], [], color="#cc3311", ls="--", label="tolerance T |x_ref| (median of the references)"),
        plt.Line2D([], [], color="0.4", ls=":", label="reference's CPU time"),
        plt.Line2D([], [], color="0.4", marker="o", mfc="white", ls="none",
                   label="hollow: a replica drifts"),
        plt.Line2D([], [], color="0.5", marker="o", ms=9, mew=2.0, ls="none",
                   label="reference (large)")],
        loc="lower center", ncol=min(6, len(handles) + 3), bbox_to_anchor=(0.5, 0.0),
        frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97), h_pad=0.6)
    from matplotlib.ticker import NullFormatter
    for ax in fig.axes:
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
    return fig


def draw(ladders, rows, tolerance, rule, out, dpi):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    setup_style(plt)
    written = []
    for obs in OBSERVABLES:
        fig = figure(plt, ladders, rows, obs, tolerance, rule)
        path = os.path.join(out, "accuracy_%s.png" % obs[2])
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        written.append(path)
    return written
