"""The phase diagram of vibroshear.plot: the measured phases in the (p/(rho V^2), 2 pi f d/V)
plane with the boundaries eqs. 2 and 3 predict, one panel per amplitude A/d.
"""

import math

import numpy as np

import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .plot_style import (FAILED_STYLE, GAMMA_INDEPENDENT, GAMMA_ONSET, P_LABEL, PHASE_LABEL, PHASE_STYLE,
                         REGION_ALPHA, U_SUPERLUBRIC, UNDETERMINED, UNDETERMINED_STYLE, a_label, flag_overlays,
                         fmt_num, log_limits, no_data, status_handles)


def phase_marker_size(marker):
    return 8 if marker == "*" else 5.5


BRACKET_STYLE = {"weakening": dict(color="#555555", lw=3.0, marker="_", ms=7, mew=1.5),
                 "superlubric": dict(color="#882255", lw=3.0, marker="_", ms=7, mew=1.5)}
CLOSED = ("bracketed", "zone", "capped")


def draw_brackets(ax, res, a, dx=1.25):
    """The sweep's measured onset brackets at amplitude a (/boundaries, closed ones: bracketed,
    zone, capped) as bars in 2 pi f from the last point below to the first above, beside
    each pressure's points (weakening a little left, superlubric a little right). Returns
    the boundaries drawn."""
    b = getattr(getattr(res, "results", None), "boundaries", None)
    drawn = set()
    if b is None:
        return drawn
    for r in range(b.n):
        name, status = str(b["boundary"][r]), str(b["status"][r])
        if float(b["A"][r]) != a or status not in CLOSED or name not in BRACKET_STYLE:
            continue
        lo, hi = float(b.column("f_low")[r]), float(b.column("f_high")[r])
        if not (np.isfinite(lo) and np.isfinite(hi)):
            continue
        x = float(b["p"][r]) * (1 / dx if name == "weakening" else dx)
        ax.plot([x, x], [2 * np.pi * lo, 2 * np.pi * hi], solid_capstyle="butt", zorder=3,
                gid="bracket:" + name, **BRACKET_STYLE[name])
        drawn.add(name)
    return drawn


def fig_phase_diagram(res, amplitudes=None):
    """One panel per amplitude A/d (only those of `amplitudes` when given)."""
    p, f, A = res["p"], res["f"], res["A"]
    w = 2 * np.pi * f
    drawable = ~res.reference & np.isfinite(p) & (p > 0) & (w > 0) & (A > 0)
    if amplitudes is not None:
        drawable &= np.isin(A, np.asarray(amplitudes, dtype=float))
    sel = res.valid & drawable
    failed = ~res.valid & drawable
    amps = np.unique(A[sel | failed])
    k = max(1, len(amps))
    ncol = min(k, 3)
    nrow = int(math.ceil(k / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(max(4.4, 3.3 * ncol + 0.4), 3.1 * nrow + 0.5),
                             sharex=True, sharey=True, squeeze=False)
    xlo, xhi = log_limits(p[sel | failed], pad=2.0)
    ylo, yhi = log_limits(w[sel | failed], pad=2.5)
    xs = np.geomspace(xlo, xhi, 200)
    measured = res.phase if res.phase is not None else res.phase_predicted
    determined = (measured >= 0) & (measured <= 2)
    # A measured phase that differs from eqs. 2-3 is ringed; an undetermined one
    # cannot differ.
    mismatch = (sel & determined & (measured != res.phase_predicted)
                if res.phase is not None else sel & False)
    undetermined = sel & (measured == UNDETERMINED)
    line_eq2 = dict(color="black", lw=1.1, ls="--")
    line_eq3 = dict(color="black", lw=1.1, ls=":")
    line_sl = dict(color="#cc3311", lw=1.3, ls="-")
    flags = {}  # the flags' legend entries, by label (every panel's)
    brackets = set()  # the boundaries whose measured brackets are drawn (any panel)
    for idx in range(nrow * ncol):
        ax = axes[idx // ncol][idx % ncol]
        ax.set_xscale("log")
        ax.set_yscale("log")
        if idx >= len(amps):
            if len(amps):
                ax.set_visible(False)
            else:
                no_data(ax)
            continue
        a = amps[idx]
        y2 = np.sqrt(GAMMA_ONSET * xs / a)
        y3 = np.sqrt(GAMMA_INDEPENDENT * xs / a)
        ysl = np.maximum(U_SUPERLUBRIC, np.sqrt(GAMMA_INDEPENDENT * a * xs)) / a
        # Predicted regions, lightly tinted in the colours of the phases.
        for ph, (a_lo, a_hi) in enumerate(((ylo / 10 + 0 * xs, y2), (y2, ysl), (ysl, yhi * 10 + 0 * xs))):
            ax.fill_between(xs, a_lo, a_hi, color=PHASE_STYLE[ph]["color"], alpha=REGION_ALPHA[ph],
                            lw=0)
        ax.plot(xs, y2, **line_eq2)
        ax.plot(xs, y3, **line_eq3)
        ax.plot(xs, ysl, **line_sl)
        if ysl.min() > yhi:
            ax.text(0.5, 0.98, "superlubric line above ($2\\pi f d/V \\geq %s$)"
                    % fmt_num(float("%.2g" % ysl.min())), transform=ax.transAxes,
                    ha="center", va="top", fontsize=7.5, color=line_sl["color"])
        brackets |= draw_brackets(ax, res, a)
        rows = sel & (A == a)
        styles = list(PHASE_STYLE.items()) + [(UNDETERMINED, UNDETERMINED_STYLE)]
        for ph, style in styles:
            for hollow in (False, True):
                r = rows & (measured == ph) & (res.drifting == hollow)
                if r.any():
                    ax.plot(p[r], w[r], ls="none", marker=style["marker"],
                            ms=phase_marker_size(style["marker"]), mec=style["color"],
                            mfc="white" if hollow else style["color"], mew=1.0, zorder=4,
                            gid="phase:%d" % ph)
        r = failed & (A == a)
        if r.any():
            ax.plot(p[r], w[r], ls="none", ms=6, mew=1.2, zorder=4, gid="failed", **FAILED_STYLE)
        r = rows & mismatch
        if r.any():
            ax.plot(p[r], w[r], ls="none", marker="o", ms=11, mfc="none", mec="black",
                    mew=1.0, zorder=5, gid="mismatch")
        for h in flag_overlays(ax, res, rows, p, w):
            flags.setdefault(h.get_label(), h)
        ax.set_title(a_label(a), fontsize=10)
        ax.set_xlim(xlo, xhi)
        ax.set_ylim(ylo, yhi)
        if idx // ncol == nrow - 1 or idx + ncol >= len(amps):
            ax.set_xlabel(P_LABEL)
            ax.tick_params(labelbottom=True)
        if idx % ncol == 0:
            ax.set_ylabel(r"$2\pi f\,d/V$")
    handles = [Line2D([], [], ls="none", marker=s["marker"], color=s["color"],
                      ms=phase_marker_size(s["marker"]), label="measured: " + PHASE_LABEL[ph])
               for ph, s in PHASE_STYLE.items()]
    if undetermined.any():
        handles.append(Line2D([], [], ls="none", marker=UNDETERMINED_STYLE["marker"],
                              color=UNDETERMINED_STYLE["color"], ms=5.5,
                              label="measured: " + PHASE_LABEL[UNDETERMINED]))
    handles.append(Line2D([], [], ls="none", marker="o", ms=11, mfc="none", mec="black",
                          label="measured phase $\\neq$ predicted"))
    if failed.any():
        handles.append(Line2D([], [], ls="none", ms=6, mew=1.2,
                              label="failed: no replica finished (no phase)", **FAILED_STYLE))
    for name in ("weakening", "superlubric"):
        if name in brackets:
            handles.append(Line2D([], [], label="measured %s onset: last point below to first above "
                                  "(/boundaries)" % name, **BRACKET_STYLE[name]))
    handles += list(flags.values()) + status_handles(res, sel, what="phase intervals")
    predicted = [Patch(color=PHASE_STYLE[ph]["color"], alpha=2.5 * REGION_ALPHA[ph], lw=0,
                       label="tint: predicted " + PHASE_LABEL[ph].split(" (")[0])
                 for ph in PHASE_STYLE]
    predicted += [Line2D([], [], label=r"eq. 2: $\Gamma = 0.1$, $2\pi f = \sqrt{0.1\,p/A}$",
                         **line_eq2),
                  Line2D([], [], label=r"eq. 3: $\Gamma = 0.2$, $2\pi f = \sqrt{0.2\,p/A}$",
                         **line_eq3),
                  Line2D([], [], label=r"superlubric: $u > \max(10,\ \mathrm{eq.\ 3})$",
                         **line_sl)]
    fig.tight_layout()
    if ncol > 1:
        fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.01, 0.0), fontsize=8.5)
        fig.legend(handles=predicted, loc="upper right", bbox_to_anchor=(0.99, 0.0),
                   fontsize=8.5)
    else:
        fig.legend(handles=handles + predicted, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                   fontsize=8.5)
    return fig
