"""The analysis of vibroshear.accuracy: each results file a ladder of numerical settings
(Ladder), each row of its /points compared with the most accurate setting the file holds
at its state point (analyse, make_row), and the cheapest setting whose verdict holds
(cheapest); the settings and state points as short text.
"""

import math
import os

import numpy as np

from . import results as vr  # the one reader of results files

ResultsError = vr.ResultsError

# The setting axes, the direction that is more accurate (+1: larger), and their labels.
AXES = [
    ("stiffness", +1, "k_n/(p d)"),
    ("dt_fraction", -1, "dt/t_c"),
    ("particles", +1, "N"),
    ("production", +1, "window (d/V)"),
]
AXIS_NAMES = [a[0] for a in AXES]
OBSERVABLES = [
    # column, error column, file suffix, label, short name
    ("mu", "mu_err", "mu", r"$\mu$", "mu"),
    ("H_mean", "H_err", "H_mean", r"$\bar{H}/d$", "H_mean"),
    ("sigma_H_over_H", "sigma_H_over_H_err", "sigma_H", r"$\sigma_H/\bar{H}$", "sigma_H/H"),
]
RULES = ("relative", "errors", "both")
ERROR_SIGMAS = 2.0


# ----------------------------------------------------------------------------------
# Formatting
# ----------------------------------------------------------------------------------

def fmt_g(v, digits=3):
    if v is None or not np.isfinite(v):
        return "nan"
    return "%.*g" % (digits, v)


def fmt_pm(value, err):
    """value +- err, err to two significant digits and value to the same place."""
    if not np.isfinite(value):
        return "n/a"
    if not (np.isfinite(err) and err > 0):
        return "%.4g" % value
    digits = vr.error_decimals(err)
    return "%.*f ± %.*f" % (digits, value, digits, err)


def fmt_axis(name, value):
    """One setting as short text: k=1e3, dt=t_c/20, N=400, T=50."""
    if name == "stiffness":
        e = math.log10(value) if value > 0 else float("nan")
        if np.isfinite(e) and abs(e - round(e)) < 1e-9:
            return "k=1e%d" % round(e)
        return "k=%.3g" % value
    if name == "dt_fraction":
        inv = 1.0 / value
        if abs(inv - round(inv)) < 1e-6:
            return "dt=t_c/%d" % round(inv)
        return "dt=%.3gt_c" % value
    if name == "particles":
        return "N=%d" % int(value)
    if name == "production":
        return "T=%g" % value
    return "%s=%g" % (name, value)


def state_label(p, f, A, gamma=None, tex=False):
    if f == 0:
        text = "p = %g, f = 0" % p
    else:
        text = "p = %g, f = %g, A = %g" % (p, f, A)
        if gamma is not None and np.isfinite(gamma):
            text += (r", $\Gamma$ = %.2g" if tex else ", Gamma = %.2g") % gamma
    return text


# ----------------------------------------------------------------------------------
# Reading and analysing
# ----------------------------------------------------------------------------------

class Ladder:
    """One results file: its /points with their settings, its varying axes."""

    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(path)
        res = vr.load(path)
        if res.legacy:
            raise ResultsError(
                "%s: group /points is missing (a file written before /points existed): "
                "the accuracy study needs the state points with their replicas combined"
                % path)
        pts = res.points
        missing = [a for a in AXIS_NAMES if a not in pts]
        if missing:
            raise ResultsError(
                "%s: /points has no setting columns (%s missing): written before the "
                "numerical settings were sweep axes" % (path, ", ".join("/points/" + m for m in missing)))
        self.res = res
        self.points = pts
        self.n = pts.n
        self.values = {a: np.asarray(pts[a], dtype=float) for a in AXIS_NAMES}
        self.varying = [a for a in AXIS_NAMES if len(np.unique(self.values[a])) > 1]
        if not self.varying:
            held = ", ".join("%s = %g" % (a, self.values[a][0]) for a in AXIS_NAMES) \
                if self.n else "no points"
            raise ResultsError(
                "%s: no setting axis varies (%s): an accuracy study needs a ladder, "
                "give scene.stiffness, scene.dt_fraction, scene.particles or run.production "
                "a list or a space" % (path, held))
        self.ladder = " x ".join(self.varying)

    def setting(self, row):
        return tuple(float(self.values[a][row]) for a in AXIS_NAMES)

    def label(self, row):
        return ", ".join(fmt_axis(a, self.values[a][row]) for a in self.varying)


def state_key(p, f, A):
    return tuple(float("%.12g" % v) for v in (p, f, A))


def analyse(paths, tolerance, rule):
    """All rows of all files, with their reference and verdicts (a list of dicts), and
    the ladders."""
    if tolerance <= 0:
        raise ValueError("--tolerance must be positive, not %g" % tolerance)
    if rule not in RULES:
        raise ValueError("--rule is one of %s, not %r" % (", ".join(RULES), rule))
    ladders = [Ladder(p) for p in paths]
    rows = []
    for li, lad in enumerate(ladders):
        pts = lad.points
        keys = [state_key(pts["p"][i], pts["f"][i], pts["A"][i]) for i in range(lad.n)]
        for key in sorted(set(keys), key=lambda k: (k[0], k[1] != 0, k[1], k[2])):
            idx = [i for i in range(lad.n) if keys[i] == key]
            best = []
            for name, sign, _ in AXES:
                vals = lad.values[name][idx]
                best.append(float(vals.max() if sign > 0 else vals.min()))
            best = tuple(best)
            ref = [i for i in idx if lad.setting(i) == best]
            if not ref:
                raise ResultsError(
                    "%s: state point %s has no row at the most accurate setting (%s): "
                    "the settings are not a full product" % (
                        lad.path, state_label(*key),
                        ", ".join(fmt_axis(a, v) for a, v in zip(AXIS_NAMES, best))))
            r0 = ref[0]
            for i in idx:
                rows.append(make_row(lad, li, i, r0, key, tolerance, rule))
    return ladders, rows


def make_row(lad, li, i, r0, key, tolerance, rule):
    pts = lad.points
    n_rep = int(pts["n_replicas"][i])
    steps = float(pts.column("steps")[i])
    row = dict(
        file=lad.name, ladder=lad.ladder, ladder_index=li, state=key,
        p=key[0], f=key[1], A=key[2], Gamma=float(pts.column("Gamma")[i]),
        setting=lad.label(i), reference=int(i == r0), reference_setting=lad.label(r0),
        n_replicas=n_rep, n_finished=int(pts.column("n_finished", n_rep)[i]),
        status=str(pts["status"][i]) if "status" in pts else "",
        steps=steps, particle_steps=steps * lad.values["particles"][i],
        cpu=float(pts.column("wall_time")[i]),
        cpu_ref=float(pts.column("wall_time")[r0]),
        wall_nx=int(pts.column("wall_nx", -1)[i]), wall_ny=int(pts.column("wall_ny", -1)[i]),
        auto_stiffness=int(pts.column("auto_stiffness", 0)[i]),
    )
    for a in AXIS_NAMES:
        row[a] = float(lad.values[a][i])
    # H grows with the layer's grains per wall area: a smaller N in a smaller box is
    # compared at the reference's grains per area, H (nx ny / (nx ny)_ref) (N_ref / N).
    nw = float(pts.column("wall_nx", 1)[i]) * float(pts.column("wall_ny", 1)[i])
    nw_ref = float(pts.column("wall_nx", 1)[r0]) * float(pts.column("wall_ny", 1)[r0])
    h_scale = (nw / nw_ref) * (lad.values["particles"][r0] / lad.values["particles"][i])
    row["H_scale"] = float(h_scale)
    for col, ecol, _, _, _ in OBSERVABLES:
        x, e = float(pts.column(col)[i]), float(pts.column(ecol)[i])
        xr, er = float(pts.column(col)[r0]), float(pts.column(ecol)[r0])
        if col == "H_mean":
            x, e = x * h_scale, e * h_scale
        d = abs(x - xr)
        comb = math.hypot(e, er) if (np.isfinite(e) and np.isfinite(er)) else float("nan")
        if i == r0:
            comb = 0.0
        finite = np.isfinite(x) and np.isfinite(xr)
        rel_ok = bool(finite and d <= tolerance * abs(xr))
        err_ok = bool(finite and (d == 0 or (np.isfinite(comb) and d <= ERROR_SIGMAS * comb)))
        within = {"relative": rel_ok, "errors": err_ok, "both": rel_ok and err_ok}[rule]
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = d / abs(xr) if finite and xr != 0 else float("nan")
            sig = d / comb if finite and comb > 0 else (0.0 if i == r0 else float("nan"))
        if not finite:
            verdict = "failed"
        elif within:
            verdict = "yes"
        elif err_ok and not rel_ok:
            verdict = "unresolved"   # beyond T, but within the noise: the data cannot tell
        else:
            verdict = "no"
        row[col] = dict(x=x, err=e, ref=xr, ref_err=er, diff=d if finite else float("nan"),
                        rel=rel, comb=comb, sigmas=sig, rel_ok=rel_ok, err_ok=err_ok,
                        within=bool(within), finite=bool(finite), verdict=verdict)
    return row


def cheapest(rows, state, observables):
    """The row of least CPU time at `state` whose verdict holds for every observable
    in `observables`, or None; rows from every file."""
    cands = [r for r in rows if r["state"] == state
             and all(r[o]["within"] for o in observables) and np.isfinite(r["cpu"])]
    if not cands:
        return None
    return min(cands, key=lambda r: (r["cpu"], r["particle_steps"]))


def states_of(rows):
    seen = []
    for r in rows:
        if r["state"] not in seen:
            seen.append(r["state"])
    return sorted(seen, key=lambda k: (k[0], k[1] != 0, k[1], k[2]))
