"""The data vibroshear.reproduce judges: a results file's state points (or several files'
joined) as vibroshear.points.Points, and the views of them the claims share: the series
(p, A) in Gamma or u, the f = 0 reference of a pressure, the pressures the study has and
the file lacks, the points of the fit mu = c/u, the phases as onset states.
"""

import os

import numpy as np

from . import results as vr  # the one reader of results files
from .points import Points  # the data layer (no plotting)
from .reproduce_rules import BEFORE, PAST, UNSURE, Rules, fmt, fmt_list, fmt_pm
from .reproduce_stats import fit_c_over_u

PHASE = vr.PHASE_CODES
STUDY_PRESSURES = (1.0, 5.0, 10.0, 50.0, 100.0)  # the five pressures of the study's Fig. 3


def varying_settings(res):
    """The numerical settings that vary between a results file's points (setting axes), as
    "name (values)" strings; empty for a sweep at one setting, as the study's grid is."""
    out = []
    for name in vr.SETTING_COLUMNS:
        if name in res.points:
            values = np.unique(np.asarray(res.points[name], dtype=float))
            values = values[np.isfinite(values)]
            if len(values) > 1:
                out.append("%s (%s)" % (name, ", ".join("%g" % v for v in values)))
    return out


def load_points(paths, rules=None):
    """The points of the file (or of several files, joined) as vibroshear.points.Points
    (the figures' view of /points). A file with setting axes is refused: its points at
    different settings would be judged as one grid (compare settings with
    vibroshear.compare_settings or vibroshear.accuracy). Joined files have no /summary fit
    of their own: the figures then draw the fit of claim 4 (`rules`)."""
    paths = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
    results = [vr.load(path) for path in paths]  # a missing or unreadable file named first
    for res in results:
        varying = varying_settings(res)
        if varying:
            raise vr.ResultsError("%s: its points differ in numerical settings (%s): the study's claims are for "
                                  "one setting; run reproduce on a sweep without setting axes"
                                  % (res.path, "; ".join(varying)))
    pts = Points(vr.combine(results))
    if len(paths) > 1:
        sel = fit_selection(pts, rules or Rules())
        if sel.sum() >= 1:
            fit = fit_c_over_u(pts["u"][sel], pts["mu"][sel], pts["mu_err"][sel])
            pts.fit_c, pts.fit_c_err = fit["c"], fit["err"]
            pts.fit_gamma_min = (rules or Rules()).fit_gamma_min
    return pts


def series_keys(pts):
    """(p, A) of every vibrated series with a finished point, sorted."""
    sel = pts.valid & ~pts.reference & (pts["A"] > 0)
    return sorted({(float(p), float(A)) for p, A in zip(pts["p"][sel], pts["A"][sel])})


def series_rows(pts, p, A, by="Gamma"):
    """Rows of the finished vibrated points of series (p, A), by ascending `by`."""
    rows = np.flatnonzero(pts.valid & ~pts.reference & (pts["p"] == p) & (pts["A"] == A)
                          & np.isfinite(pts[by]))
    return rows[np.argsort(pts[by][rows], kind="stable")]


def reference_row(pts, p):
    rows = np.flatnonzero(pts.valid & pts.reference & (pts["p"] == p))
    return int(rows[0]) if len(rows) else None


def pressure_coverage(pts):
    """Sentence: the study's pressures the file has finished points at, and those it lacks."""
    have = pts.pressures()
    missing = [p for p in STUDY_PRESSURES if not np.any(np.isclose(have, p))]
    text = "pressures with data: %s" % fmt_list(have)
    if missing:
        text += "; the study's p = %s missing" % fmt_list(missing)
    return text, missing


def phase_rule_text(res):
    """The rule the file's phases were decided by (its config's analysis section)."""
    analysis = (res.config or {}).get("analysis", {}) if isinstance(res.config, dict) else {}
    ratio = analysis.get("weakening_ratio", 0.9)
    k = analysis.get("weakening_sigmas", 2.0)
    s = analysis.get("superlubric_mu", 0.01)
    src = "the file's config" if "weakening_ratio" in analysis else "the defaults (the file's config does not state them)"
    return ("the file's measured phase per point (/points/phase), decided by the rule of %s: "
            "superlubric when mu's interval lies below %s; weakening when mu/mu0 + %s sigma < %s; "
            "no weakening when mu/mu0 - %s sigma >= %s; undetermined otherwise"
            % (src, fmt(s), fmt(k), fmt(ratio), fmt(k), fmt(ratio)))


def fit_selection(pts, rules):
    """Points of the fit mu = c/u: finished, vibrated, Gamma > fit_gamma_min, measured
    phase weakening, mu > fit_mu_min, a positive finite error."""
    sel = (pts.valid & ~pts.reference & (pts["Gamma"] > rules.fit_gamma_min) & (pts["mu"] > rules.fit_mu_min)
           & np.isfinite(pts["mu_err"]) & (pts["mu_err"] > 0) & (pts["u"] > 0))
    if pts.phase is not None:
        sel &= pts.phase == PHASE["weakening"]
    return sel


def phase_state(codes, past):
    """PAST for the phase codes in `past`, UNSURE for undetermined, BEFORE otherwise."""
    return np.where(np.isin(codes, past), PAST, np.where(codes == PHASE["undetermined"], UNSURE, BEFORE))


def describe_point(pts, i):
    return "p = %s, f d/V = %s, A/d = %s (Gamma %s, u %s): mu = %s, mu/mu0 = %s" % (
        fmt(pts["p"][i]), fmt(pts["f"][i]), fmt(pts["A"][i]), fmt(pts["Gamma"][i]), fmt(pts["u"][i]),
        fmt_pm(pts["mu"][i], pts["mu_err"][i]), fmt_pm(pts["mu_over_mu0"][i], pts["mu_over_mu0_err"][i]))
