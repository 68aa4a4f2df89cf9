"""The study's Figs. 2a and 2b as vibroshear.reproduce draws them: H(t) of single runs at
p = 1, A/d = 1 and a few frequencies, from the results files given that hold time series
(/jobs/series), and side views of the layer from a sweep's snapshots
(FILE.h5.snapshots/, results_schema/README.md "Snapshots"). Each maker returns a figure,
or None with the reason it cannot be drawn.
"""

import math
import os
import re

import numpy as np

from . import results as vr  # the one reader of results files

FIG2_PRESSURE = 1.0
FIG2A_FREQUENCIES = (0.0, 0.1, 0.2, 1.0)
FIG2B_FREQUENCIES = (0.0, 0.2)
SNAPSHOT_NAME = re.compile(r"^p([^_]+)_f([^_]+)_A([^_]+)_r(\d+)\.xyz$")
REPLICA_COLOURS = ("#1b4f8a", "#d2691e", "#2e8b57", "#8b008b")
BRANCH_NAMES = {0: "dense branch", 1: "dilated branch"}


def close(a, b):
    return bool(np.isclose(a, b, rtol=1e-6, atol=1e-12))


def series_jobs(res, p, f, A):
    """Rows of /jobs of the finished jobs at (p, f, A) (f = 0: any A) with a time series."""
    jobs = res.jobs
    ok = jobs.code("status") != vr.STATUS_CODES["failed"]
    rows = [i for i in range(jobs.n) if ok[i] and close(jobs["p"][i], p) and close(jobs["f"][i], f)
            and (f == 0 or close(jobs["A"][i], A))]
    if not rows or not res.has_series():
        return []
    out = []
    for i in rows:
        try:
            res.series(i)
        except vr.ResultsError:
            continue
        out.append(i)
    return sorted(out, key=lambda i: jobs["replica"][i])


def branch_text(res, row):
    """'dense branch' / 'dilated branch' for a job of a bistable point, else ''."""
    branch = int(res.jobs.column("branch", -1)[row])
    return BRANCH_NAMES.get(branch, "")


def find_series(sources, p=FIG2_PRESSURE, A=1.0, freqs=FIG2A_FREQUENCIES):
    """Per frequency of `freqs`: (Results, job rows) from the first of `sources` (loaded
    results files, in order) whose jobs at (p, f, A) have time series; None for a
    frequency no file has."""
    out = {}
    for f in freqs:
        out[f] = None
        for res in sources:
            rows = series_jobs(res, p, f, A)
            if rows:
                out[f] = (res, rows)
                break
    return out


def fig_h_series(sources, p=FIG2_PRESSURE, A=1.0, freqs=FIG2A_FREQUENCIES):
    """Fig. 2a: H(t)/d of every replica with a time series at (p, f, A) for each f of
    `freqs`, one panel per frequency; (figure or None, notes)."""
    import matplotlib.pyplot as plt
    from .plot_style import fmt_num

    found = find_series(sources, p, A, freqs)
    missing = [f for f, v in found.items() if v is None]
    have = [f for f, v in found.items() if v is not None]
    notes = []
    if missing:
        notes.append("fig2a_H_series: no file given holds the time series of p = %s, A/d = %s at f d/V = %s "
                     "(a sweep with output.time_series, as results/paper/fig2/fig2.json, given with --series)"
                     % (fmt_num(p), fmt_num(A), ", ".join(fmt_num(f) for f in missing)))
    if not have:
        return None, notes
    by_file = {}
    for f in have:
        by_file.setdefault(found[f][0].path, []).append(fmt_num(f))
    notes.append("fig2a_H_series: drawn from %s" % "; ".join("`%s` (f d/V = %s)" % (path, ", ".join(fs))
                                                             for path, fs in by_file.items()))
    fig, axes = plt.subplots(len(have), 1, figsize=(6.6, 1.75 * len(have) + 0.9), sharex=True, squeeze=False)
    for ax, f in zip(axes[:, 0], have):
        res, rows = found[f]
        jobs = res.jobs
        for k, row in enumerate(rows):
            s = res.series(row)
            branch = branch_text(res, row)
            label = "replica %d: $\\bar H = %s\\,d$%s" % (
                jobs["replica"][row], "%.2f" % jobs["H_mean"][row], (" (%s)" % branch) if branch else "")
            ax.plot(s["t"], s["H"], lw=0.6, color=REPLICA_COLOURS[k % len(REPLICA_COLOURS)], label=label)
        gamma = jobs["Gamma"][rows[0]]
        title = "$f d/V = %s$" % fmt_num(f) + ("" if f == 0 else ", $\\Gamma = %s$" % fmt_num(float("%.3g" % gamma)))
        ax.text(0.01, 0.95, title, transform=ax.transAxes, ha="left", va="top", fontsize=9)
        ax.set_ylabel("$H/d$")
        ax.legend(loc="upper right", fontsize=7.5, framealpha=0.85)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.35 * (hi - lo))  # room for the labels
    axes[-1, 0].set_xlabel("production time $t\\,V/d$")
    fig.suptitle("$p/(\\rho V^2) = %s$, $A/d = %s$: the gap $H(t)$ of single runs" % (fmt_num(p), fmt_num(A)),
                 fontsize=10)
    fig.tight_layout(h_pad=0.3)
    fig.text(0.01, -0.005, "Lines: H(t) of single runs as sampled (every run's own window); no error bars. "
             "H_bar: the run's mean over its window.", fontsize=7.5, va="top", color="0.25")
    return fig, notes


# ----------------------------------------------------------------------------------
# Snapshots
# ----------------------------------------------------------------------------------

def snapshot_folders(paths, extra=()):
    """The snapshot folders to search: those given (`extra`), then FILE.h5.snapshots/ next
    to each results file of `paths` that has one."""
    out = [d for d in extra if d]
    out += [p + ".snapshots" for p in paths if os.path.isdir(p + ".snapshots")]
    return list(dict.fromkeys(out))


def find_snapshots(folders, p, f, A):
    """(replica, path) of the snapshot files of (p, f, A) (f = 0: any A), by their names
    (p1_f0.2_A1_r0.xyz) in the first folder that has them, by replica."""
    for folder in folders:
        if not os.path.isdir(folder):
            continue
        found = []
        for name in sorted(os.listdir(folder)):
            m = SNAPSHOT_NAME.match(name)
            if not m:
                continue
            try:
                sp, sf, sa, r = float(m.group(1)), float(m.group(2)), float(m.group(3)), int(m.group(4))
            except ValueError:
                continue
            if close(sp, p) and close(sf, f) and (f == 0 or close(sa, A)):
                found.append((r, os.path.join(folder, name)))
        if found:
            return sorted(found)
    return []


def draw_side_view(ax, snap):
    """The layer seen along y (x-z), each sphere a disc of its diameter in data units,
    the far ones first and darker (as vibroshear.render_snapshot shades depth)."""
    import matplotlib.colors as mcolors
    from matplotlib.collections import EllipseCollection
    from .render_snapshot import SPECIES_COLOUR

    species, pos, radius = snap["species"], snap["pos"].copy(), snap["radius"]
    Lx = snap["box"][0] if snap["box"] is not None else pos[:, 0].max() + 0.5
    pos[:, 0] = np.mod(pos[:, 0], Lx)
    order = np.argsort(-pos[:, 1])  # far (large y) first: the viewer looks along +y
    y = pos[:, 1]
    span = y.max() - y.min()
    near = 1 - (y - y.min()) / span if span > 0 else np.ones_like(y)
    base = np.array([mcolors.to_rgb(SPECIES_COLOUR.get(s, "#888888")) for s in species])
    face = base * (0.55 + 0.45 * near)[:, None]
    discs = EllipseCollection(2 * radius[order], 2 * radius[order], np.zeros(len(order)), units="xy",
                              offsets=pos[order][:, [0, 2]], offset_transform=ax.transData,
                              facecolors=face[order], edgecolors=(base * 0.4)[order], linewidths=0.15)
    ax.add_collection(discs)
    ax.set_xlim(0, Lx)
    ax.set_ylim(float((pos[:, 2] - radius).min()) - 0.3, float((pos[:, 2] + radius).max()) + 0.3)
    ax.set_aspect("equal")
    top, bottom = species == "top", species == "bottom"
    return float(pos[top, 2].mean() - pos[bottom, 2].mean()) if top.any() and bottom.any() else float("nan")


def fig_snapshots(folders, branches=None, p=FIG2_PRESSURE, A=1.0, freqs=FIG2B_FREQUENCIES):
    """Fig. 2b: side views of the last frame of every replica's snapshot at (p, f, A) for
    each f of `freqs` (a row each); `branches`: (f, replica) -> branch name; (figure or
    None, notes)."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from .plot_style import fmt_num
    from .render_snapshot import SPECIES_COLOUR, SPECIES_LABEL
    from .snapshots import SnapshotError, read_snapshot

    found = {f: find_snapshots(folders, p, f, A) for f in freqs}
    missing = [f for f, v in found.items() if not v]
    notes = []
    if missing:
        notes.append("fig2b_snapshots: no snapshot of p = %s, A/d = %s at f d/V = %s in %s (a sweep with "
                     "output.snapshots; --snapshots DIR, or FILE.h5.snapshots/ next to a file given)"
                     % (fmt_num(p), fmt_num(A), ", ".join(fmt_num(f) for f in missing),
                        ", ".join(folders) if folders else "no snapshot folder"))
    rows = [f for f in freqs if found[f]]
    if not rows:
        return None, notes
    notes.append("fig2b_snapshots: drawn from %s (each file's last frame)" % ", ".join(
        sorted({"`%s`" % os.path.dirname(path) for f in rows for _, path in found[f]})))
    ncol = max(len(found[f]) for f in rows)
    fig, axes = plt.subplots(len(rows), ncol, figsize=(3.6 * ncol + 0.4, 2.9 * len(rows) + 0.8), squeeze=False)
    for i, f in enumerate(rows):
        for j in range(ncol):
            ax = axes[i, j]
            if j >= len(found[f]):
                ax.set_visible(False)
                continue
            replica, path = found[f][j]
            try:
                snap = read_snapshot(path, -1)
            except SnapshotError as exc:
                notes.append("fig2b_snapshots: %s: %s" % (path, exc))
                ax.set_visible(False)
                continue
            H = draw_side_view(ax, snap)
            branch = (branches or {}).get((f, replica), "")
            t = snap["info"].get("Time", "?")
            ax.set_title("$f d/V = %s$, replica %d%s\n$H = %s\\,d$ at $t = %s\\,d/V$" % (
                fmt_num(f), replica, (", " + branch) if branch else "", "%.1f" % H if math.isfinite(H) else "?",
                fmt_num(float("%.4g" % float(t))) if t != "?" else t), fontsize=8.5)
            ax.set_xlabel("$x/d$ (flow)", fontsize=8.5)
            if j == 0:
                ax.set_ylabel("$z/d$", fontsize=8.5)
            ax.tick_params(labelsize=7.5)
    handles = [Line2D([], [], ls="none", marker="o", ms=7, mfc=SPECIES_COLOUR[s], mec="0.25", mew=0.5,
                      label=SPECIES_LABEL[s]) for s in ("top", "grain", "bottom")]
    fig.suptitle("$p/(\\rho V^2) = %s$, $A/d = %s$: side views at the end of the window" % (fmt_num(p), fmt_num(A)),
                 fontsize=10)
    fig.tight_layout()
    fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=3, fontsize=8, frameon=False)
    return fig, notes


def snapshot_branches(sources, p=FIG2_PRESSURE, A=1.0, freqs=FIG2B_FREQUENCIES):
    """(f, replica) -> branch name of the jobs of bistable points among `sources`."""
    out = {}
    for res in sources:
        jobs = res.jobs
        for i in range(jobs.n):
            for f in freqs:
                if close(jobs["p"][i], p) and close(jobs["f"][i], f) and (f == 0 or close(jobs["A"][i], A)):
                    text = branch_text(res, i)
                    if text:
                        out.setdefault((f, int(jobs["replica"][i])), text)
    return out
