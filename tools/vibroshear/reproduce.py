"""Check a vibroshear results file against the study's claims, claim by claim.

    vibroshear-reproduce RESULTS.h5 [MORE.h5 ...] [--out DIR] [--report FILE]
                         [--pdf] [--dpi N] [--no-figures] [--RULE VALUE ...]
    python3 -m vibroshear.reproduce ...          (the same)

Several files are joined into one grid (vibroshear.load_many): sweeps of the
same scene and run settings over different grids, as the study's grid run in stages,
one pressure per sweep. Files of different settings, or holding the same state point,
are refused.

Writes a markdown report (standard output, or --report FILE) that puts each claim of
the study ("Superlubricity in granular shear flows under external vibrations", a LAMMPS
DEM study) beside what the file measured, with error bars, the rule used and a plain
verdict: **agrees**, **disagrees** or **cannot tell** (with why: pressures missing,
errors too large, the grid does not reach the claimed value...). It works on a partial
grid (some pressures, failed or missing jobs): what the data cannot decide is
"cannot tell", never a guess. The claims:

  1. mu0 (f = 0) of about 0.2, per pressure, and its trend with log p;
  2. sigma_H/H_bar against Gamma: onset near Gamma = 0.1, peak near 1.5 with an abrupt
     fall after it, a rise again above Gamma = 10 with a bimodal H distribution;
  3. weakening from Gamma = 0.1 (eq. 2), from the file's measured phases;
  4. mu = c/u with c = 0.1 above Gamma = 0.2 (eq. 3), the same at every pressure;
  5. superlubricity (mu < 0.01) for u > max(10, eq. 3);
  6. energy penalty eps (eq. 1) of about 50 at the superlubric limit for p >> 5;
  7. the phase diagram at A/d = 1 (Fig. 5): measured against predicted phases.

Every rule and threshold is a field of `Rules` below (the one place), printed in the
report, and each can be changed on the command line (--mu0-band 0.03, ...).

Figures (from the file, drawn by vibroshear.plot's functions), named after the
study's figures as we read them (a reading, not the study's captions):

  fig2c_sigma_H.png        Fig. 2c: sigma_H/H_bar against Gamma (log x), every pressure
                           and amplitude, Gamma = 0.1, 1.5 and 10 marked
  fig2c_H_histograms.png   Fig. 2c (inset): H/d histograms of one series at the points
                           nearest Gamma = 0.1, 1.5, 10 and 100 (the bifurcation)
  fig3a_mu_over_mu0.png    Fig. 3a: mu/mu0 against Gamma per pressure, Gamma = 0.1, 0.2
  fig3b_mu_vs_u.png        Fig. 3b: mu against u with mu = 0.1/u and mu = 0.01 (collapse)
  fig4_energy_penalty.png  Fig. 4: eps against u per pressure
  fig5_phase_diagram.png   Fig. 5: phases at A/d = 1 in the (p, 2 pi f d/V) plane with
                           eqs. 2, 3 and u = 10

State points are the file's /points (replicas combined, mu_err includes their spread);
the H histograms are per job (/jobs/H_histogram, every finished replica).
"""

import argparse
import dataclasses
import math
import os
import sys

import numpy as np

from . import results as vr  # the one reader of results files
from .points import Points, energy_penalty_err  # the data layer (no plotting)

PHASE = vr.PHASE_CODES
STUDY_PRESSURES = (1.0, 5.0, 10.0, 50.0, 100.0)  # the five pressures of the study's Fig. 3

AGREES, DISAGREES, CANNOT = "agrees", "disagrees", "cannot tell"


# ----------------------------------------------------------------------------------
# The rules: every threshold of the report, in one place
# ----------------------------------------------------------------------------------

def rule(default, text):
    return dataclasses.field(default=default, metadata={"help": text})


@dataclasses.dataclass
class Rules:
    """Thresholds of the verdicts; each is a command-line option (--name-with-dashes)."""
    sigmas: float = rule(2.0, "'beyond errors' means by more than this many combined standard errors")
    majority: float = rule(0.75, "a claim checked series by series agrees when at least this fraction of the decided series agree")
    gamma_factor: float = rule(3.0, "a measured Gamma agrees with a claimed one within this factor either way (the grid steps Gamma by 2.5)")
    mu0_claim: float = rule(0.2, "claimed mu0 (f = 0)")
    mu0_band: float = rule(0.05, "'about 0.2': mu0 +- sigmas err inside mu0_claim +- mu0_band")
    gamma_onset: float = rule(0.1, "claimed Gamma where sigma_H/H_bar starts to grow and mu starts to weaken (eq. 2)")
    sigma_rise_rel: float = rule(0.2, "sigma_H/H_bar has grown when it exceeds the f = 0 value by this fraction of it and by sigmas errors")
    persist: int = rule(2, "an onset is the first of this many consecutive points past the threshold (or the last point)")
    gamma_peak: float = rule(1.5, "claimed Gamma of the peak of sigma_H/H_bar")
    drop_ratio: float = rule(0.5, "'falls abruptly': sigma_H/H_bar at the next Gamma after the peak below this fraction of the peak")
    gamma_rise: float = rule(10.0, "claimed Gamma above which sigma_H/H_bar rises again; the peak is sought below it")
    rise_rel: float = rule(0.2, "'rises again': the largest value above gamma_rise exceeds the smallest between peak and gamma_rise by this fraction and by sigmas errors")
    dip_fraction: float = rule(0.5, "bimodal H histogram: two local maxima of the 3-bin-smoothed counts with a dip between them below this fraction of the smaller")
    dip_sigmas: float = rule(3.0, "... the smaller maximum above the dip by this many Poisson errors sqrt(max + dip)")
    mode_mass: float = rule(0.05, "... and each side of the dip holding at least this fraction of the samples")
    bimodal_share: float = rule(0.5, "the H distribution is bifurcated above gamma_rise when at least this share of the jobs there is bimodal")
    fit_gamma_min: float = rule(0.2, "mu = c/u is fitted on the points with Gamma above this (eq. 3) ...")
    fit_mu_min: float = rule(0.01, "... whose measured phase is weakening and mu above this (superlubric points sit on the floor of mu, not on c/u)")
    fit_min_points: int = rule(3, "least points for a fit of c (all pressures or one)")
    c_claim: float = rule(0.1, "claimed c of mu = c/u")
    c_rel_tol: float = rule(0.25, "c agrees when c +- sigmas err lies inside c_claim (1 +- c_rel_tol); per-pressure c agree when consistent within errors or all within this fraction of the common c")
    chi2_p_min: float = rule(0.05, "per-pressure c are consistent within errors when the chi^2 of their scatter about the common c has a p-value above this")
    mu_superlubric: float = rule(0.01, "superlubric: mu below this (the file's phase uses its own config value, reported)")
    u_superlubric: float = rule(10.0, "predicted superlubric for u > max(u_superlubric, sqrt(fit_gamma_min A p)) (eq. 3)")
    u_factor: float = rule(2.0, "a measured superlubric onset u agrees with the predicted one within this factor (the grid steps u by 1.6)")
    eps_claim: float = rule(50.0, "claimed energy penalty eps at the superlubric limit for p >> 5")
    eps_factor: float = rule(2.0, "eps agrees when the median at the limit is within this factor of eps_claim")
    eps_p_min: float = rule(50.0, "'p >> 5': the pressures at or above this")
    phase_amplitude: float = rule(1.0, "amplitude A/d of the phase diagram (Fig. 5)")
    phase_agreement: float = rule(0.8, "the phase diagram agrees when at least this fraction of its determined points have the predicted phase")
    list_max: int = rule(25, "disagreeing points listed at most (the rest counted)")


def rules_table(rules):
    rows = ["| rule | value | meaning |", "|---|---|---|"]
    for f in dataclasses.fields(rules):
        rows.append("| `%s` | %s | %s |" % (f.name, fmt(getattr(rules, f.name)), f.metadata["help"]))
    return "\n".join(rows)


# ----------------------------------------------------------------------------------
# Numbers in text
# ----------------------------------------------------------------------------------

def fmt(v, digits=3):
    """A number to `digits` significant figures; 'n/a' when not finite."""
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if v is None or not np.isfinite(v):
        return "n/a" if v is None or np.isnan(v) else ("inf" if v > 0 else "-inf")
    if v == 0:
        return "0"
    text = "%.*g" % (digits, v)
    return text.replace("e+0", "e").replace("e-0", "e-").replace("e+", "e")


def fmt_pm(value, err):
    """value ± err: err to two significant figures, value to the same decimal place."""
    if not np.isfinite(value):
        return "n/a"
    if not (np.isfinite(err) and err > 0):
        return fmt(value)
    if abs(value) >= 1e5 or abs(value) < 1e-4 and value != 0:
        return "%.2e ± %.1e" % (value, err)
    digits = vr.error_decimals(err)
    return "%.*f ± %.*f" % (digits, value, digits, err)


def fmt_list(values):
    return ", ".join(fmt(v) for v in values) if len(values) else "none"


def fmt_interval(lo, hi):
    """A bracket (lo, hi] of an onset: '(0.04, 0.1]', '< 0.02', '> 50'."""
    if lo <= 0 and np.isinf(hi):
        return "undefined"
    if lo <= 0:
        return "≤ %s" % fmt(hi)
    if np.isinf(hi):
        return "> %s" % fmt(lo)
    return "(%s, %s]" % (fmt(lo), fmt(hi))


class Verdict:
    """A plain verdict (agrees, disagrees, cannot tell) and why, in a sentence."""

    def __init__(self, word, why=""):
        assert word in (AGREES, DISAGREES, CANNOT)
        self.word, self.why = word, why

    def __str__(self):
        return "**%s**%s" % (self.word, (": " + self.why) if self.why else "")


def worst(verdicts):
    """Verdict of a claim made of parts: disagrees if one part does, agrees if all do,
    else cannot tell."""
    words = [v.word for v in verdicts]
    if DISAGREES in words:
        return DISAGREES
    if words and all(w == AGREES for w in words):
        return AGREES
    return CANNOT


# ----------------------------------------------------------------------------------
# Small statistics
# ----------------------------------------------------------------------------------

def chi2_sf(chi2, dof):
    """P(X > chi2) for X chi^2-distributed with dof degrees of freedom: the regularized
    upper incomplete gamma function Q(dof/2, chi2/2) (series or continued fraction, as
    in Numerical Recipes), so that no scipy is needed."""
    a, x = 0.5 * dof, 0.5 * chi2
    if x <= 0:
        return 1.0
    lg = math.lgamma(a)
    if x < a + 1:
        term = total = 1.0 / a
        ap = a
        for _ in range(500):
            ap += 1
            term *= x / ap
            total += term
            if abs(term) < abs(total) * 1e-15:
                break
        return max(0.0, 1.0 - total * math.exp(-x + a * math.log(x) - lg))
    b = x + 1 - a
    c, d = 1e300, 1 / b
    h = d
    for i in range(1, 500):
        an = -i * (i - a)
        b += 2
        d = an * d + b
        d = 1e-300 if abs(d) < 1e-300 else d
        c = b + an / c
        c = 1e-300 if abs(c) < 1e-300 else c
        d = 1 / d
        h *= d * c
        if abs(d * c - 1) < 1e-15:
            break
    return math.exp(-x + a * math.log(x) - lg) * h


def band_verdict(value, err, lo, hi, k, what):
    """Whether value ± k err lies inside [lo, hi] (agrees), wholly outside (disagrees),
    or straddles an edge (cannot tell: errors too large)."""
    if not np.isfinite(value):
        return Verdict(CANNOT, "no value for %s" % what)
    e = err if np.isfinite(err) else 0.0
    if value - k * e >= lo and value + k * e <= hi:
        return Verdict(AGREES, "%s inside [%s, %s]" % (what, fmt(lo), fmt(hi)))
    if value + k * e < lo or value - k * e > hi:
        return Verdict(DISAGREES, "%s outside [%s, %s] by more than %s errors"
                       % (what, fmt(lo), fmt(hi), fmt(k)))
    return Verdict(CANNOT, "%s straddles an edge of [%s, %s] within %s errors (errors too large)"
                   % (what, fmt(lo), fmt(hi), fmt(k)))


def fit_c_over_u(u, mu, err):
    """Weighted least squares of mu = c/u (weights 1/err^2): c, its error (scaled by
    sqrt(chi2/dof) when that exceeds 1), chi^2/dof, the rms of ln(mu u / c)."""
    w = 1.0 / err ** 2
    s = np.sum(w / u ** 2)
    c = float(np.sum(w * mu / u) / s)
    chi2 = float(np.sum(w * (mu - c / u) ** 2))
    dof = len(u) - 1
    red = chi2 / dof if dof > 0 else float("nan")
    c_err = 1.0 / math.sqrt(s) * (math.sqrt(red) if dof > 0 and red > 1 else 1.0)
    rms = float(np.sqrt(np.mean(np.log(mu * u / c) ** 2)))
    return dict(c=c, err=c_err, chi2_dof=red, dof=dof, rms_log=rms, n=len(u))


def weighted_line(x, y, err):
    """Weighted fit y = a + b x: (b, its error scaled by sqrt(chi2/dof) when > 1, chi2/dof)."""
    w = 1.0 / err ** 2
    S, Sx, Sy = w.sum(), (w * x).sum(), (w * y).sum()
    Sxx, Sxy = (w * x * x).sum(), (w * x * y).sum()
    det = S * Sxx - Sx ** 2
    b = (S * Sxy - Sx * Sy) / det
    a = (Sxx * Sy - Sx * Sxy) / det
    dof = len(x) - 2
    chi2 = float(np.sum(w * (y - a - b * x) ** 2))
    red = chi2 / dof if dof > 0 else float("nan")
    b_err = math.sqrt(S / det) * (math.sqrt(red) if dof > 0 and red > 1 else 1.0)
    return b, b_err, red


# ----------------------------------------------------------------------------------
# Onsets and intervals
# ----------------------------------------------------------------------------------

PAST, BEFORE, UNSURE = 1, 0, -1   # a point past a threshold, before it, undetermined


def onset_interval(x, state, persist):
    """The onset bracket (lo, hi] along x (ascending) of `state` (PAST, BEFORE, UNSURE per
    point): hi is the x of the first PAST point that the next persist - 1 points (all
    the following ones for persist None) do not contradict (none of them BEFORE); lo the
    largest x of a BEFORE point ahead of it, 0 when there is none (the onset lies below
    the grid). No onset: (x of the last BEFORE point, inf)."""
    x, state = np.asarray(x, dtype=float), np.asarray(state)
    n = len(x)
    for i in range(n):
        if state[i] != PAST:
            continue
        stop = n if persist is None else min(n, i + persist)
        if np.any(state[i + 1:stop] == BEFORE):
            continue
        before = np.flatnonzero(state[:i] == BEFORE)
        return (float(x[before[-1]]) if len(before) else 0.0), float(x[i])
    before = np.flatnonzero(state == BEFORE)
    return (float(x[before[-1]]) if len(before) else 0.0), float("inf")


def interval_verdict(lo, hi, claim, factor, what="onset"):
    """A bracket (lo, hi] against a claimed value within a factor: disagrees when the
    bracket lies wholly outside [claim/factor, claim*factor]; agrees when it is closed
    (both ends measured), overlaps the window and is no wider than factor^2; else
    cannot tell, saying what is missing."""
    w_lo, w_hi = claim / factor, claim * factor
    if lo <= 0 and np.isinf(hi):
        return Verdict(CANNOT, "no point decided (every one undetermined, or none)")
    if hi < w_lo or lo > w_hi:
        return Verdict(DISAGREES, "%s %s outside [%s, %s]" % (what, fmt_interval(lo, hi),
                                                             fmt(w_lo), fmt(w_hi)))
    if lo <= 0:
        return Verdict(CANNOT, "%s below the smallest value measured (%s)" % (what, fmt(hi)))
    if np.isinf(hi):
        return Verdict(CANNOT, "no %s up to %s (needs larger values)" % (what, fmt(lo)))
    if hi / lo > factor ** 2:
        return Verdict(CANNOT, "%s bracket %s too wide (undetermined points)" % (what, fmt_interval(lo, hi)))
    return Verdict(AGREES, "%s %s overlaps [%s, %s]" % (what, fmt_interval(lo, hi), fmt(w_lo), fmt(w_hi)))


def tally(verdicts, rules, unit="series"):
    """Combines the verdicts of several series: agrees when at least rules.majority of
    the decided ones agree, disagrees when fewer do, cannot tell when none is decided."""
    n_ok = sum(v.word == AGREES for v in verdicts)
    n_no = sum(v.word == DISAGREES for v in verdicts)
    n_un = len(verdicts) - n_ok - n_no
    counts = "%d of %d %s agree, %d disagree, %d cannot tell" % (n_ok, len(verdicts), unit, n_no, n_un)
    if n_ok + n_no == 0:
        reasons = sorted({v.why.split(" (")[0] for v in verdicts if v.why})
        return Verdict(CANNOT, counts + ("" if not reasons else " (" + "; ".join(reasons[:3]) + ")")
                       if verdicts else "no series to judge")
    share = n_ok / (n_ok + n_no)
    word = AGREES if share >= rules.majority else DISAGREES
    return Verdict(word, "%s (%.0f %% of the decided; rule: at least %.0f %%)"
                   % (counts, 100 * share, 100 * rules.majority))


# ----------------------------------------------------------------------------------
# Bimodality of an H histogram
# ----------------------------------------------------------------------------------

def bimodality(counts, rules):
    """The dip test of `rules` on histogram counts: returns (bimodal, detail dict with the
    two maxima, the dip, the smaller side's mass). Counts are smoothed by a 3-bin moving
    sum, so that a one-bin wiggle is no mode; the Poisson error of the smoothed counts
    understates the noise of autocorrelated samples, hence 3 sigmas by default."""
    counts = np.asarray(counts, dtype=float)
    total = counts.sum()
    if total <= 0 or len(counts) < 5:
        return False, dict(reason="no samples")
    c = np.convolve(counts, np.ones(3), mode="same")
    padded = np.concatenate([[-1.0], c, [-1.0]])
    maxima = [i for i in range(len(c)) if padded[i + 1] > padded[i] and padded[i + 1] >= padded[i + 2]]
    top = int(np.argmax(c))
    best = None
    for m in maxima:
        if m == top:
            continue
        a, b = sorted((m, top))
        d = a + int(np.argmin(c[a:b + 1]))
        dip, small = c[d], c[m]
        side = counts[:d].sum() + 0.5 * counts[d] if m < top else counts[d + 1:].sum() + 0.5 * counts[d]
        ok = (dip <= rules.dip_fraction * small
              and small - dip > rules.dip_sigmas * math.sqrt(small + dip)
              and side >= rules.mode_mass * total and total - side >= rules.mode_mass * total)
        if ok and (best is None or small > best["small"]):
            best = dict(top=top, second=m, dip=float(dip), small=float(small), mass=float(side / total))
    return best is not None, best or {}


def sarle_coefficient(counts, centres):
    """Sarle's bimodality coefficient (g^2 + 1) / (k + 3 (n-1)^2 / ((n-2)(n-3))) of the
    binned samples (g skewness, k excess kurtosis); above 5/9 suggests bimodality.
    Reported beside the dip test, not used for the verdict."""
    w = np.asarray(counts, dtype=float)
    n = w.sum()
    if n < 4:
        return float("nan")
    m = np.sum(w * centres) / n
    d = centres - m
    m2, m3, m4 = (np.sum(w * d ** k) / n for k in (2, 3, 4))
    if m2 <= 0:
        return float("nan")
    g, k = m3 / m2 ** 1.5, m4 / m2 ** 2 - 3
    return float((g ** 2 + 1) / (k + 3 * (n - 1) ** 2 / ((n - 2) * (n - 3))))


# ----------------------------------------------------------------------------------
# The data: the file's state points, through vibroshear.points
# ----------------------------------------------------------------------------------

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


# ----------------------------------------------------------------------------------
# The claims
# ----------------------------------------------------------------------------------

class Section:
    """One claim of the report: what the study says, the rule, what was measured
    (markdown lines), the verdict."""

    def __init__(self, number, title, claim, rule_text):
        self.number, self.title, self.claim, self.rule = number, title, claim, rule_text
        self.lines = []
        self.verdict = Verdict(CANNOT, "not checked")
        self.short = ""

    def add(self, *lines):
        self.lines.extend(lines)

    def markdown(self):
        out = ["## %d. %s" % (self.number, self.title), "",
               "- **Claim** (the study): %s" % self.claim,
               "- **Rule**: %s" % self.rule,
               "- **Verdict**: %s" % self.verdict, ""]
        return "\n".join(out + self.lines + [""])


def claim_mu0(pts, rules):
    sec = Section(1, "Friction at rest mu0 and its dependence on p",
                  "mu0 (f = 0) is about %s at the study's pressures." % fmt(rules.mu0_claim),
                  "per pressure, mu0 ± %s err of the f = 0 reference point inside %s ± %s; "
                  "all pressures must agree (one disagreeing pressure: disagrees). Trend: weighted "
                  "fit of mu0 against log10 p (reported, the study gives no number for it)."
                  % (fmt(rules.sigmas), fmt(rules.mu0_claim), fmt(rules.mu0_band)))
    lo, hi = rules.mu0_claim - rules.mu0_band, rules.mu0_claim + rules.mu0_band
    sec.add("| p | mu0 | replicas | H_bar/d | inertial number I | verdict |", "|---|---|---|---|---|---|")
    verdicts, xs, ys, es, inertial, no_reference = [], [], [], [], [], []  # inertial: I per measured p
    for p in sorted(set(STUDY_PRESSURES) | set(float(v) for v in pts.pressures())):
        row = reference_row(pts, p)
        if row is None or not np.isfinite(pts["mu"][row]):
            sec.add("| %s | — | — | — | — | **cannot tell** (no finished f = 0 point) |" % fmt(p))
            no_reference.append(p)
            continue
        mu0, err = pts["mu"][row], pts["mu_err"][row]
        v = band_verdict(mu0, err, lo, hi, rules.sigmas, "mu0")
        verdicts.append(v)
        xs.append(math.log10(p)), ys.append(mu0), es.append(err)
        # I = (V / H_bar) d sqrt(rho / p): the shear rate in units of the pressure's time
        # scale (in the study's units V = d = rho = 1, I = 1 / (H_bar sqrt(p))).
        H = float(pts["H_mean"][row])
        I = 1.0 / (H * math.sqrt(p)) if H > 0 else float("nan")
        inertial.append(I)
        sec.add("| %s | %s | %d | %s | %s | %s |" % (fmt(p), fmt_pm(mu0, err), pts.n_finished[row],
                                                   fmt(H, 4) if math.isfinite(H) else "—",
                                                   fmt(I, 2) if math.isfinite(I) else "—", v))
    sec.add("")
    if not verdicts:
        sec.verdict = Verdict(CANNOT, "no finished f = 0 reference point (needs the reference jobs)")
        return sec
    word = worst(verdicts)
    measured = "at p = %s" % fmt_list([10 ** x for x in xs])
    extra = "; cannot tell at p = %s (no finished reference point)" % fmt_list(no_reference) if no_reference else ""
    sec.verdict = Verdict(word, "%d of %d measured pressures agree, %s%s"
                          % (sum(v.word == AGREES for v in verdicts), len(verdicts), measured, extra))
    sec.short = "mu0 = %s at p = %s" % (", ".join(fmt(y, 2) for y in ys), fmt_list([10 ** x for x in xs]))
    far = int(np.argmax(np.abs(np.array(ys) - rules.mu0_claim)))
    sec.add("Largest deviation from %s: %s at p = %s (%.0f %%)."
            % (fmt(rules.mu0_claim), fmt(ys[far] - rules.mu0_claim, 2), fmt(10 ** xs[far]),
               100 * (ys[far] - rules.mu0_claim) / rules.mu0_claim))
    if len(xs) >= 2:
        b, b_err, red = weighted_line(np.array(xs), np.array(ys), np.maximum(np.array(es), 1e-12))
        spread = max(ys) - min(ys)
        sig = "significant" if abs(b) > rules.sigmas * b_err else "not significant"
        sec.add("Trend: d mu0 / d log10 p = %s per decade (%s at %s sigma; chi^2/dof of the line %s); "
                "spread max - min = %s over p = %s to %s."
                % (fmt_pm(b, b_err), sig, fmt(rules.sigmas), fmt(red), fmt(spread, 2),
                   fmt(10 ** min(xs)), fmt(10 ** max(xs))))
    else:
        sec.add("Trend: cannot tell (needs the reference point at two pressures or more; has p = %s)."
                % fmt_list([10 ** x for x in xs]))
    if len(inertial) >= 2 and all(math.isfinite(I) for I in inertial):
        # Reported, not a verdict: at a fixed V the pressure sets the inertial number, and
        # a dense flow's friction is a function mu(I) of it (falling to a floor as I -> 0).
        sec.add("Against the inertial number (reported, no verdict): at fixed V a higher p is a smaller "
                "I = (V/H_bar) d sqrt(rho/p); mu0 = %s at I = %s (p = %s)."
                % (", ".join(fmt(y, 2) for y in ys), ", ".join(fmt(I, 2) for I in inertial),
                   fmt_list([10 ** x for x in xs])))
    return sec


def sigma_state(pts, rows, ref, rules):
    """PAST where sigma_H/H_bar exceeds the reference value by rules.sigma_rise_rel of it
    and by rules.sigmas combined errors, else BEFORE."""
    s, e = pts["sigma_H_over_H"][rows], pts["sigma_H_over_H_err"][rows]
    s0, e0 = pts["sigma_H_over_H"][ref], pts["sigma_H_over_H_err"][ref]
    comb = np.hypot(np.nan_to_num(e), np.nan_to_num(e0))
    margin = np.maximum(rules.sigmas * comb, rules.sigma_rise_rel * s0)
    return np.where(np.isfinite(s) & (s - s0 > margin), PAST, BEFORE)


def sigma_peak(g, s, rules):
    """The peak of sigma_H/H_bar below Gamma = rules.gamma_rise: (row index in the
    series, bracket (lo, hi) of its Gamma), or None when no point lies below."""
    below = np.flatnonzero(g < rules.gamma_rise)
    if not len(below):
        return None
    i = int(below[np.argmax(s[below])])
    lo = g[i - 1] if i > 0 else 0.0
    hi = g[i + 1] if i + 1 <= below[-1] else float("inf")
    return i, (float(lo), float(hi))


def peak_verdict(g, i, bracket, rules):
    """The peak against the claimed Gamma; a maximum at an end of the range searched is
    no peak seen (its Gamma is only bounded)."""
    lo, hi = bracket
    if np.isinf(hi) and lo * rules.gamma_factor < rules.gamma_peak:
        return Verdict(CANNOT, "largest value at the last point below Gamma = %s (%s): no fall seen below it"
                       % (fmt(rules.gamma_rise), fmt(g[i])))
    if lo <= 0 and hi > rules.gamma_peak / rules.gamma_factor:
        return Verdict(CANNOT, "largest value at the smallest Gamma measured (%s)" % fmt(g[i]))
    return interval_verdict(lo, hi, rules.gamma_peak, rules.gamma_factor, "peak")


def drop_after_peak(g, s, e, i, rules):
    """Ratio sigma(next Gamma)/sigma(peak) with its error, and the verdict of 'falls
    abruptly'."""
    if i + 1 >= len(g):
        return float("nan"), float("nan"), Verdict(CANNOT, "no point after the peak")
    r = s[i + 1] / s[i]
    r_err = r * math.hypot(np.nan_to_num(e[i + 1]) / s[i + 1], np.nan_to_num(e[i]) / s[i])
    fall = s[i] - s[i + 1]
    if r < rules.drop_ratio and fall > rules.sigmas * math.hypot(np.nan_to_num(e[i]), np.nan_to_num(e[i + 1])):
        return r, r_err, Verdict(AGREES, "ratio %s" % fmt(r, 2))
    return r, r_err, Verdict(DISAGREES, "ratio %s, not below %s" % (fmt(r, 2), fmt(rules.drop_ratio)))


def rise_above(g, s, e, i, rules):
    """Does sigma_H/H_bar rise again above Gamma = rules.gamma_rise, after the smallest
    value between the peak (index i) and gamma_rise? (ratio, verdict)"""
    between = np.flatnonzero((np.arange(len(g)) > i) & (g <= rules.gamma_rise))
    above = np.flatnonzero(g > rules.gamma_rise)
    if not len(above):
        return float("nan"), Verdict(CANNOT, "no point above Gamma = %s (needs larger Gamma)" % fmt(rules.gamma_rise))
    if not len(between):
        return float("nan"), Verdict(CANNOT, "no point between the peak and Gamma = %s" % fmt(rules.gamma_rise))
    j = between[np.argmin(s[between])]
    k = above[np.argmax(s[above])]
    ratio = s[k] / s[j]
    comb = math.hypot(np.nan_to_num(e[j]), np.nan_to_num(e[k]))
    if s[k] - s[j] > rules.sigmas * comb and ratio > 1 + rules.rise_rel:
        return ratio, Verdict(AGREES, "ratio %s" % fmt(ratio, 2))
    return ratio, Verdict(DISAGREES, "ratio %s" % fmt(ratio, 2))


def histogram_tests(pts, rules):
    """The dip test and Sarle's coefficient on every finished vibrated job's H histogram:
    a list of (job row, Gamma, bimodal, Sarle's BC)."""
    res = pts.results
    jobs = res.jobs
    if res.hist is None:
        return None
    out = []
    status = jobs.code("status")
    lo_col, hi_col = jobs.column("H_hist_lo"), jobs.column("H_hist_hi")
    for row in range(jobs.n):
        if status[row] == vr.STATUS_CODES["failed"] or jobs["reference"][row] or not np.isfinite(jobs["Gamma"][row]):
            continue
        counts = res.hist[row]
        if counts.sum() <= 0 or not (np.isfinite(lo_col[row]) and np.isfinite(hi_col[row])):
            continue
        edges = np.linspace(lo_col[row], hi_col[row], len(counts) + 1)
        is_bi, _ = bimodality(counts, rules)
        out.append((row, float(jobs["Gamma"][row]), is_bi,
                    sarle_coefficient(counts, 0.5 * (edges[1:] + edges[:-1]))))
    return out


def bimodality_part(pts, rules, sec):
    tests = histogram_tests(pts, rules)
    if tests is None:
        sec.add("Bimodality: the file has no /jobs/H_histogram.")
        return Verdict(CANNOT, "no H histograms in the file")
    above = [t for t in tests if t[1] > rules.gamma_rise]
    below = [t for t in tests if t[1] <= rules.gamma_rise]

    def share(ts):
        return (sum(t[2] for t in ts), len(ts))

    nb, n = share(above)
    mb, m = share(below)
    bc_above = np.nanmedian([t[3] for t in above]) if above else float("nan")
    bc_below = np.nanmedian([t[3] for t in below]) if below else float("nan")
    sec.add("Bimodality (dip test, every finished job's H histogram): %d of %d jobs bimodal above "
            "Gamma = %s, %d of %d at or below it. Sarle's coefficient (not used for the verdict; > 5/9 "
            "suggests bimodality): median %s above, %s below."
            % (nb, n, fmt(rules.gamma_rise), mb, m, fmt(bc_above, 2), fmt(bc_below, 2)))
    if n == 0:
        return Verdict(CANNOT, "no job above Gamma = %s (needs larger Gamma)" % fmt(rules.gamma_rise))
    word = AGREES if nb / n >= rules.bimodal_share else DISAGREES
    return Verdict(word, "%d of %d histograms above Gamma = %s bimodal (rule: at least %.0f %%)"
                   % (nb, n, fmt(rules.gamma_rise), 100 * rules.bimodal_share))


def claim_sigma_h(pts, rules):
    sec = Section(2, "Fluctuations of the gap: sigma_H/H_bar against Gamma",
                  "sigma_H/H_bar starts to grow at Gamma about %s, peaks near Gamma = %s and falls "
                  "abruptly after; it rises again above Gamma = %s, where the H distribution is "
                  "bifurcated (bimodal)." % (fmt(rules.gamma_onset), fmt(rules.gamma_peak), fmt(rules.gamma_rise)),
                  "per (p, A) series against its pressure's f = 0 value. Onset (sought at Gamma up "
                  "to the claimed peak, past which the value falls back): first Gamma where "
                  "sigma_H/H_bar exceeds the f = 0 value by %s of it and by %s combined errors (for %d "
                  "consecutive points); peak: the largest value below Gamma = %s; both agree when their "
                  "bracket (neighbouring grid points) overlaps [claim / %s, claim x %s]. Abrupt fall: the "
                  "next point below %s of the peak, beyond errors. Rise: the largest value above Gamma = %s "
                  "over the smallest between peak and %s, by %s and beyond errors. Each part: at least "
                  "%.0f %% of the decided series. Bimodality: dip test (see rules). The claim agrees "
                  "when every part does."
                  % (fmt(rules.sigma_rise_rel), fmt(rules.sigmas), rules.persist, fmt(rules.gamma_rise),
                     fmt(rules.gamma_factor), fmt(rules.gamma_factor), fmt(rules.drop_ratio),
                     fmt(rules.gamma_rise), fmt(rules.gamma_rise), fmt(1 + rules.rise_rel),
                     100 * rules.majority))
    sec.add("| p | A/d | Gamma range | f = 0 value | onset Gamma | peak Gamma (value) | drop ratio | rise above %s |"
            % fmt(rules.gamma_rise), "|---|---|---|---|---|---|---|---|")
    parts = {"onset": [], "peak": [], "drop": [], "rise": []}
    onsets, peaks = [], []
    for p, A in series_keys(pts):
        ref = reference_row(pts, p)
        rows = series_rows(pts, p, A)
        rows = rows[np.isfinite(pts["sigma_H_over_H"][rows])]
        if ref is None or not len(rows) or not np.isfinite(pts["sigma_H_over_H"][ref]):
            for key in parts:
                parts[key].append(Verdict(CANNOT, "no f = 0 reference at p = %s" % fmt(p)))
            sec.add("| %s | %s | — | — | cannot tell (no f = 0 reference) | | | |" % (fmt(p), fmt(A)))
            continue
        g, s, e = pts["Gamma"][rows], pts["sigma_H_over_H"][rows], pts["sigma_H_over_H_err"][rows]
        # The onset is sought up to the claimed peak: past it the value falls back.
        rising = g <= rules.gamma_peak
        lo, hi = onset_interval(g[rising], sigma_state(pts, rows[rising], ref, rules), rules.persist)
        v_on = interval_verdict(lo, hi, rules.gamma_onset, rules.gamma_factor)
        if not rising.any():
            v_on = Verdict(CANNOT, "no point at Gamma <= %s" % fmt(rules.gamma_peak))
        parts["onset"].append(v_on)
        if v_on.word != CANNOT and np.isfinite(hi):
            onsets.append(hi)
        peak = sigma_peak(g, s, rules)
        if peak is None:
            v_pk = Verdict(CANNOT, "no point below Gamma = %s" % fmt(rules.gamma_rise))
            r, r_err, v_dr = float("nan"), float("nan"), Verdict(CANNOT, "no peak")
            rise, v_ri = float("nan"), Verdict(CANNOT, "no peak")
            peak_text = "—"
        else:
            i, (plo, phi) = peak
            v_pk = peak_verdict(g, i, (plo, phi), rules)
            if v_pk.word != CANNOT:
                peaks.append(g[i])
            r, r_err, v_dr = drop_after_peak(g, s, e, i, rules)
            rise, v_ri = rise_above(g, s, e, i, rules)
            peak_text = "%s (%s) %s" % (fmt(g[i]), fmt(s[i]), v_pk.word)
        parts["peak"].append(v_pk)
        parts["drop"].append(v_dr)
        parts["rise"].append(v_ri)
        sec.add("| %s | %s | %s–%s | %s | %s %s | %s | %s %s | %s %s |" % (
            fmt(p), fmt(A), fmt(g[0], 2), fmt(g[-1], 2), fmt_pm(pts["sigma_H_over_H"][ref], pts["sigma_H_over_H_err"][ref]),
            fmt_interval(lo, hi), v_on.word, peak_text, fmt_pm(r, r_err), v_dr.word, fmt(rise, 2), v_ri.word))
    sec.add("")
    verdicts = {key: tally(vs, rules) for key, vs in parts.items()}
    verdicts["bimodal"] = bimodality_part(pts, rules, sec)
    sec.add("", "| part | verdict |", "|---|---|")
    names = {"onset": "onset near Gamma = %s" % fmt(rules.gamma_onset),
             "peak": "peak near Gamma = %s" % fmt(rules.gamma_peak),
             "drop": "abrupt fall after the peak", "rise": "rise above Gamma = %s" % fmt(rules.gamma_rise),
             "bimodal": "bimodal H above Gamma = %s" % fmt(rules.gamma_rise)}
    for key, v in verdicts.items():
        sec.add("| %s | %s |" % (names[key], v))
    if onsets:
        sec.add("", "Onset Gamma of the decided series (first point past the threshold): median %s, range %s to %s."
                % (fmt(np.median(onsets)), fmt(min(onsets)), fmt(max(onsets))))
    if peaks:
        sec.add("Peak Gamma of the decided series: median %s, range %s to %s."
                % (fmt(np.median(peaks)), fmt(min(peaks)), fmt(max(peaks))))
    word = worst(list(verdicts.values()))
    sec.verdict = Verdict(word, "; ".join("%s: %s" % (names[k], v.word) for k, v in verdicts.items()))
    sec.short = "onset median %s, peak median %s" % (fmt(np.median(onsets)) if onsets else "n/a",
                                                    fmt(np.median(peaks)) if peaks else "n/a")
    return sec


def phase_state(codes, past):
    """PAST for the phase codes in `past`, UNSURE for undetermined, BEFORE otherwise."""
    return np.where(np.isin(codes, past), PAST, np.where(codes == PHASE["undetermined"], UNSURE, BEFORE))


def claim_weakening(pts, rules):
    sec = Section(3, "Weakening from Gamma = 0.1 (eq. 2)",
                  "mu falls below mu0 from Gamma = %s on, at every pressure and amplitude." % fmt(rules.gamma_onset),
                  "per (p, A) series, the onset bracket (last no-weakening point, first weakened point] "
                  "with weakened = measured phase weakening or superlubric, from %s; the onset must hold "
                  "for %d consecutive points; agrees when the bracket overlaps [%s, %s]; at least %.0f %% of "
                  "the decided series must agree."
                  % (phase_rule_text(pts.results), rules.persist, fmt(rules.gamma_onset / rules.gamma_factor),
                     fmt(rules.gamma_onset * rules.gamma_factor), 100 * rules.majority))
    if pts.phase is None:
        sec.verdict = Verdict(CANNOT, "the file has no /points/phase")
        return sec
    sec.add("| p | A/d | Gamma range | onset Gamma | verdict |", "|---|---|---|---|---|")
    verdicts, by_p = [], {}
    for p, A in series_keys(pts):
        rows = series_rows(pts, p, A)
        g = pts["Gamma"][rows]
        state = phase_state(pts.phase[rows], [PHASE["weakening"], PHASE["superlubric"]])
        lo, hi = onset_interval(g, state, rules.persist)
        v = interval_verdict(lo, hi, rules.gamma_onset, rules.gamma_factor)
        verdicts.append(v)
        if v.word != CANNOT and np.isfinite(hi):
            by_p.setdefault(p, []).append(hi)
        sec.add("| %s | %s | %s–%s | %s | %s |" % (fmt(p), fmt(A), fmt(g[0], 2), fmt(g[-1], 2),
                                                   fmt_interval(lo, hi), v))
    sec.add("")
    for p, his in sorted(by_p.items()):
        sec.add("- p = %s: onset Gamma (first weakened point) median %s, range %s to %s over %d series."
                % (fmt(p), fmt(np.median(his)), fmt(min(his)), fmt(max(his)), len(his)))
    coverage, missing = pressure_coverage(pts)
    sec.verdict = tally(verdicts, rules)
    if missing and sec.verdict.word != CANNOT:
        sec.verdict.why += "; %s" % coverage
    allh = [h for hs in by_p.values() for h in hs]
    sec.short = "onset median %s" % (fmt(np.median(allh)) if allh else "n/a")
    return sec


def fit_selection(pts, rules):
    """Points of the fit mu = c/u: finished, vibrated, Gamma > fit_gamma_min, measured
    phase weakening, mu > fit_mu_min, a positive finite error."""
    sel = (pts.valid & ~pts.reference & (pts["Gamma"] > rules.fit_gamma_min) & (pts["mu"] > rules.fit_mu_min)
           & np.isfinite(pts["mu_err"]) & (pts["mu_err"] > 0) & (pts["u"] > 0))
    if pts.phase is not None:
        sel &= pts.phase == PHASE["weakening"]
    return sel


def claim_collapse(pts, rules):
    lo, hi = rules.c_claim * (1 - rules.c_rel_tol), rules.c_claim * (1 + rules.c_rel_tol)
    sec = Section(4, "Pressure-independent mu = c/u above Gamma = 0.2 (eq. 3)",
                  "above Gamma = %s, mu = c/u with c = %s, the same at every pressure (Fig. 3b)."
                  % (fmt(rules.fit_gamma_min), fmt(rules.c_claim)),
                  "weighted least squares (weights 1/mu_err^2) of mu = c/u on the points with Gamma > %s, "
                  "measured phase weakening and mu > %s (mu = c/u cannot hold where it would exceed mu0, and "
                  "superlubric points sit on the floor of mu); c's error scaled by sqrt(chi^2/dof) when that "
                  "exceeds 1. c agrees when c ± %s err lies inside [%s, %s]. Pressure independence: c fitted "
                  "per pressure (at least %d points), consistent when the chi^2 of their scatter about the "
                  "common c has p-value > %s, or all within %.0f %% of it; needs two pressures or more."
                  % (fmt(rules.fit_gamma_min), fmt(rules.fit_mu_min), fmt(rules.sigmas), fmt(lo), fmt(hi),
                     rules.fit_min_points, fmt(rules.chi2_p_min), 100 * rules.c_rel_tol))
    sel = fit_selection(pts, rules)
    if sel.sum() < rules.fit_min_points:
        sec.verdict = Verdict(CANNOT, "%d point(s) qualify for the fit, needs %d (weakened points with Gamma > %s)"
                              % (sel.sum(), rules.fit_min_points, fmt(rules.fit_gamma_min)))
        return sec
    fit = fit_c_over_u(pts["u"][sel], pts["mu"][sel], pts["mu_err"][sel])
    v_c = band_verdict(fit["c"], fit["err"], lo, hi, rules.sigmas, "c")
    sec.add("All pressures: c = %s from %d points; chi^2/dof = %s; rms of ln(mu u / c) = %s "
            "(the points scatter about the fit by a factor %s rms)."
            % (fmt_pm(fit["c"], fit["err"]), fit["n"], fmt(fit["chi2_dof"]), fmt(fit["rms_log"], 2),
               fmt(math.exp(fit["rms_log"]), 3)))
    summary = pts.results.summary
    if "fit_c" in summary:
        gmin = summary.get("fit_gamma_min")
        sec.add("The file's own /summary fit (%s, every finished point): c = %s."
                % ("its rule: Gamma > %s" % fmt(float(gmin)) if gmin is not None else "its rule not stated in the file",
                   fmt_pm(float(summary["fit_c"]), float(summary.get("fit_c_err", float("nan"))))))
    sec.add("", "| p | points | c | chi^2/dof | rms ln(mu u/c) |", "|---|---|---|---|---|")
    per_p = []
    for p in pts.pressures():
        s = sel & (pts["p"] == p)
        if s.sum() < rules.fit_min_points:
            sec.add("| %s | %d | cannot tell (fewer than %d points) | | |" % (fmt(p), s.sum(), rules.fit_min_points))
            continue
        fp = fit_c_over_u(pts["u"][s], pts["mu"][s], pts["mu_err"][s])
        per_p.append((p, fp))
        sec.add("| %s | %d | %s | %s | %s |" % (fmt(p), fp["n"], fmt_pm(fp["c"], fp["err"]),
                                               fmt(fp["chi2_dof"]), fmt(fp["rms_log"], 2)))
    sec.add("")
    v_ind = independence_verdict(per_p, rules, sec)
    sec.add("", "| part | verdict |", "|---|---|", "| c = %s | %s |" % (fmt(rules.c_claim), v_c),
            "| the same c at every pressure | %s |" % v_ind)
    sec.verdict = Verdict(worst([v_c, v_ind]), "c = %s: %s; pressure independence: %s"
                          % (fmt_pm(fit["c"], fit["err"]), v_c.word, v_ind.word))
    sec.short = "c = %s" % fmt_pm(fit["c"], fit["err"])
    return sec


def pressure_coverage_from(per_p):
    """The pressures of (p, fit) pairs, and the study's pressures among them missing."""
    have = [p for p, _ in per_p]
    missing = [p for p in STUDY_PRESSURES if not np.any(np.isclose(have, p))]
    return have, missing


def independence_verdict(per_p, rules, sec):
    """Are the per-pressure c the same within errors (or within c_rel_tol)?"""
    _, missing = pressure_coverage_from(per_p)
    if len(per_p) < 2:
        return Verdict(CANNOT, "needs c at two pressures or more; has p = %s"
                       % fmt_list([p for p, _ in per_p]))
    c = np.array([f["c"] for _, f in per_p])
    e = np.array([f["err"] for _, f in per_p])
    w = 1 / e ** 2
    mean = float(np.sum(w * c) / np.sum(w))
    chi2 = float(np.sum(w * (c - mean) ** 2))
    pval = chi2_sf(chi2, len(c) - 1)
    rel = float(np.max(np.abs(c - mean)) / mean)
    sec.add("Per-pressure c: weighted mean %s; chi^2 = %s for %d dof (p-value %s); the farthest c is "
            "%.0f %% from the mean; max/min = %s."
            % (fmt(mean), fmt(chi2), len(c) - 1, fmt(pval, 2), 100 * rel, fmt(c.max() / c.min(), 3)))
    where = "over p = %s" % fmt_list([p for p, _ in per_p])
    if missing:
        where += " (p = %s: cannot tell)" % fmt_list(missing)
    if pval > rules.chi2_p_min:
        return Verdict(AGREES, "consistent within errors %s" % where)
    if rel <= rules.c_rel_tol:
        return Verdict(AGREES, "not within errors (p-value %s) but all within %.0f %% of the mean %s"
                       % (fmt(pval, 2), 100 * rules.c_rel_tol, where))
    return Verdict(DISAGREES, "c differs between pressures beyond errors and by up to %.0f %% %s" % (100 * rel, where))


def superlubric_onsets(pts, rules):
    """Per (p, A) series by u: (p, A, bracket (lo, hi] of the smallest u beyond which every
    point is measured superlubric, predicted u, row of the first superlubric point of that
    tail or None)."""
    out = []
    for p, A in series_keys(pts):
        rows = series_rows(pts, p, A, by="u")
        u = pts["u"][rows]
        state = phase_state(pts.phase[rows], [PHASE["superlubric"]])
        lo, hi = onset_interval(u, state, None)
        first = rows[np.flatnonzero(u == hi)[0]] if np.isfinite(hi) else None
        u_pred = max(rules.u_superlubric, math.sqrt(rules.fit_gamma_min * A * p))
        out.append((p, A, lo, hi, u_pred, first))
    return out


def describe_point(pts, i):
    return "p = %s, f d/V = %s, A/d = %s (Gamma %s, u %s): mu = %s, mu/mu0 = %s" % (
        fmt(pts["p"][i]), fmt(pts["f"][i]), fmt(pts["A"][i]), fmt(pts["Gamma"][i]), fmt(pts["u"][i]),
        fmt_pm(pts["mu"][i], pts["mu_err"][i]), fmt_pm(pts["mu_over_mu0"][i], pts["mu_over_mu0_err"][i]))


def listed(pts, rows, rules, label):
    lines = ["- %s: %s" % (label, describe_point(pts, i)) for i in rows[:rules.list_max]]
    if len(rows) > rules.list_max:
        lines.append("- ... and %d more" % (len(rows) - rules.list_max))
    return lines


def claim_superlubric(pts, rules):
    sec = Section(5, "Superlubricity (mu < 0.01) for u > max(10, eq. 3)",
                  "mu < %s where u > max(%s, sqrt(%s A p)) (u > 10 and eq. 3)."
                  % (fmt(rules.mu_superlubric), fmt(rules.u_superlubric), fmt(rules.fit_gamma_min)),
                  "per (p, A) series by u, the measured onset bracket (last point not superlubric, smallest u "
                  "beyond which every point is superlubric], from %s; agrees when it overlaps [u_pred / %s, "
                  "u_pred x %s]; at least %.0f %% of the decided series must agree. Also counted: points "
                  "predicted superlubric (the file's phase_predicted) that are not, and the reverse."
                  % (phase_rule_text(pts.results), fmt(rules.u_factor), fmt(rules.u_factor), 100 * rules.majority))
    if pts.phase is None:
        sec.verdict = Verdict(CANNOT, "the file has no /points/phase")
        return sec
    sec.add("| p | A/d | u range | measured onset u | predicted u | verdict |", "|---|---|---|---|---|---|")
    verdicts = []
    for p, A, lo, hi, u_pred, _ in superlubric_onsets(pts, rules):
        v = interval_verdict(lo, hi, u_pred, rules.u_factor)
        verdicts.append(v)
        u = pts["u"][series_rows(pts, p, A, by="u")]
        sec.add("| %s | %s | %s–%s | %s | %s | %s |" % (fmt(p), fmt(A), fmt(u[0], 2), fmt(u[-1], 2),
                                                       fmt_interval(lo, hi), fmt(u_pred), v))
    vib = pts.valid & ~pts.reference
    determined = vib & np.isin(pts.phase, [PHASE["no_weakening"], PHASE["weakening"], PHASE["superlubric"]])
    pred_sl = determined & (pts.phase_predicted == PHASE["superlubric"])
    meas_sl = determined & (pts.phase == PHASE["superlubric"])
    false_pred = np.flatnonzero(pred_sl & ~meas_sl)
    false_meas = np.flatnonzero(meas_sl & ~pred_sl)
    sec.add("", "Of %d vibrated points with a determined phase (%d undetermined): %d predicted superlubric, %d "
            "measured superlubric; %d predicted superlubric but not measured so, %d measured superlubric but "
            "not predicted." % (determined.sum(), (vib & (pts.phase == PHASE["undetermined"])).sum(),
                                pred_sl.sum(), meas_sl.sum(), len(false_pred), len(false_meas)))
    sec.add(*listed(pts, false_pred, rules, "predicted superlubric, measured not"))
    sec.add(*listed(pts, false_meas, rules, "measured superlubric, not predicted"))
    sec.verdict = tally(verdicts, rules)
    sec.verdict.why += "; %d + %d points misclassified" % (len(false_pred), len(false_meas))
    sec.short = "%d predicted-not-measured, %d measured-not-predicted" % (len(false_pred), len(false_meas))
    return sec


def claim_energy(pts, rules):
    lo, hi = rules.eps_claim / rules.eps_factor, rules.eps_claim * rules.eps_factor
    sec = Section(6, "Energy penalty at the superlubric limit for p >> 5",
                  "eps (eq. 1) is about %s at the superlubric limit for p >> 5." % fmt(rules.eps_claim),
                  "the points at p >= %s measured superlubric; 'at the limit': per (p, A) series the "
                  "first point of its superlubric tail (claim 5's onset). Agrees when the median eps at "
                  "the limit lies in [%s, %s] (a factor %s); the error of eps propagates mu's and mu0's."
                  % (fmt(rules.eps_p_min), fmt(lo), fmt(hi), fmt(rules.eps_factor)))
    eps, err = pts["energy_penalty"], energy_penalty_err(pts)
    high = pts.valid & ~pts.reference & (pts["p"] >= rules.eps_p_min) & np.isfinite(eps)
    wanted = [p for p in STUDY_PRESSURES if p >= rules.eps_p_min]
    have = sorted(set(float(p) for p in pts["p"][high]))
    if pts.phase is None or not high.any():
        sec.verdict = Verdict(CANNOT, "needs finished points at p >= %s (p = %s); the file has p = %s"
                              % (fmt(rules.eps_p_min), fmt_list(wanted), fmt_list(pts.pressures())))
        return sec
    sl = high & (pts.phase == PHASE["superlubric"])
    if not sl.any():
        sec.verdict = Verdict(CANNOT, "no superlubric point at p >= %s (p = %s measured)"
                              % (fmt(rules.eps_p_min), fmt_list(have)))
        return sec
    e = eps[sl]
    sec.add("All superlubric points at p >= %s: %d, eps median %s, range %s to %s."
            % (fmt(rules.eps_p_min), sl.sum(), fmt(np.median(e)), fmt(e.min()), fmt(e.max())))
    limit = [row for p, A, lo_, hi_, u_pred, row in superlubric_onsets(pts, rules)
             if row is not None and p >= rules.eps_p_min]
    sec.add("", "| p | A/d | u | eps at the limit |", "|---|---|---|---|")
    for row in limit:
        sec.add("| %s | %s | %s | %s |" % (fmt(pts["p"][row]), fmt(pts["A"][row]), fmt(pts["u"][row]),
                                          fmt_pm(eps[row], err[row])))
    missing = [p for p in wanted if p not in have]
    note = ("; p = %s missing" % fmt_list(missing)) if missing else ""
    if not limit:
        sec.verdict = Verdict(CANNOT, "no series at p >= %s with a superlubric tail%s" % (fmt(rules.eps_p_min), note))
        return sec
    med = float(np.median(eps[limit]))
    word = AGREES if lo <= med <= hi else DISAGREES
    sec.verdict = Verdict(word, "median eps at the limit %s over %d series (range %s to %s)%s"
                          % (fmt(med), len(limit), fmt(eps[limit].min()), fmt(eps[limit].max()), note))
    sec.short = "eps at the limit median %s" % fmt(med)
    return sec


PHASE_ROWS = [("no_weakening", "no weakening"), ("weakening", "weakening"), ("superlubric", "superlubric"),
              ("undetermined", "undetermined"), ("none", "none (no replica finished)")]


def claim_phase_diagram(pts, rules):
    A0 = rules.phase_amplitude
    sec = Section(7, "Phase diagram at A/d = %s (Fig. 5)" % fmt(A0),
                  "the phases follow eqs. 2 and 3: no weakening below Gamma = 0.1, superlubric for "
                  "u > max(10, eq. 3), weakening in between.",
                  "each vibrated point at A/d = %s: measured phase (/points/phase) against predicted "
                  "(/points/phase_predicted); agrees when at least %.0f %% of the points with a determined "
                  "phase have the predicted one." % (fmt(A0), 100 * rules.phase_agreement))
    rows = np.flatnonzero(~pts.reference & np.isclose(pts["A"], A0) & (pts["f"] > 0))
    if pts.phase is None or not len(rows):
        sec.verdict = Verdict(CANNOT, "no point at A/d = %s in the file" % fmt(A0))
        return sec
    cols = ["no_weakening", "weakening", "superlubric"]
    sec.add("| measured \\ predicted | " + " | ".join(c.replace("_", " ") for c in cols) + " |",
            "|---" * (len(cols) + 1) + "|")
    for key, label in PHASE_ROWS:
        counts = [int(np.sum((pts.phase[rows] == PHASE[key]) & (pts.phase_predicted[rows] == PHASE[c]))) for c in cols]
        sec.add("| %s | %s |" % (label, " | ".join(str(c) for c in counts)))
    det = rows[np.isin(pts.phase[rows], [PHASE[c] for c in cols])]
    agree = det[pts.phase[det] == pts.phase_predicted[det]]
    wrong = det[pts.phase[det] != pts.phase_predicted[det]]
    have = sorted(set(float(p) for p in pts["p"][rows]))
    missing = [p for p in STUDY_PRESSURES if not np.any(np.isclose(have, p))]
    sec.add("")
    if not len(det):
        sec.verdict = Verdict(CANNOT, "no point at A/d = %s with a determined phase" % fmt(A0))
        return sec
    frac = len(agree) / len(det)
    sec.add("Agreement: %d of %d determined points (%.0f %%); %d undetermined, %d without a finished replica."
            % (len(agree), len(det), 100 * frac, np.sum(pts.phase[rows] == PHASE["undetermined"]),
               np.sum(pts.phase[rows] == PHASE["none"])), "")
    names = {v: k.replace("_", " ") for k, v in PHASE.items()}
    lines = ["- %s, measured %s, predicted %s" % (describe_point(pts, i), names[int(pts.phase[i])],
                                                 names[int(pts.phase_predicted[i])]) for i in wrong[:rules.list_max]]
    if len(wrong) > rules.list_max:
        lines.append("- ... and %d more" % (len(wrong) - rules.list_max))
    if lines:
        sec.add("Points whose measured phase differs from the predicted one:", *lines)
    word = AGREES if frac >= rules.phase_agreement else DISAGREES
    note = ("; p = %s missing at this amplitude" % fmt_list(missing)) if missing else ""
    sec.verdict = Verdict(word, "%.0f %% of %d determined points agree (rule: at least %.0f %%)%s"
                          % (100 * frac, len(det), 100 * rules.phase_agreement, note))
    sec.short = "%d of %d agree" % (len(agree), len(det))
    return sec


CLAIMS = [claim_mu0, claim_sigma_h, claim_weakening, claim_collapse, claim_superlubric,
          claim_energy, claim_phase_diagram]


# ----------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------

FIGURES = {
    "fig2c_sigma_H": "Fig. 2c: sigma_H/H_bar against Gamma, every pressure and amplitude; Gamma = 0.1, 1.5, 10 marked",
    "fig2c_H_histograms": "Fig. 2c: H/d histograms of one series at the points nearest Gamma = 0.1, 1.5, 10, 100",
    "fig3a_mu_over_mu0": "Fig. 3a: mu/mu0 against Gamma per pressure; Gamma = 0.1 and 0.2 marked",
    "fig3b_mu_vs_u": "Fig. 3b: mu against u with mu = 0.1/u and mu = 0.01 (the collapse)",
    "fig4_energy_penalty": "Fig. 4: energy penalty eps against u per pressure",
    "fig5_phase_diagram": "Fig. 5: measured phases at A/d = 1 in the (p, 2 pi f d/V) plane with eqs. 2, 3 and u = 10",
}
HISTOGRAM_GAMMAS = (0.1, 1.5, 10.0, 100.0)


def histogram_series(pts, rules):
    """The series whose histograms stand for Fig. 2c: at A/d = phase_amplitude if there is
    one, the pressure whose series reaches the largest Gamma (most bifurcation)."""
    keys = series_keys(pts)
    if not keys:
        return None
    at_a = [k for k in keys if np.isclose(k[1], rules.phase_amplitude)] or keys
    return max(at_a, key=lambda k: (pts["Gamma"][series_rows(pts, *k)].max(), -k[0]))


def figure_makers(pts, rules):
    """name -> function making the figure, from vibroshear.plot."""
    from . import plot as pr

    colours = pr.pressure_colours(pts.pressures())
    marks_2c = ((rules.gamma_onset, r"$\Gamma = %s$" % pr.fmt_num(rules.gamma_onset), "--", "right"),
                (rules.gamma_peak, r"$%s$" % pr.fmt_num(rules.gamma_peak), ":", "center"),
                (rules.gamma_rise, r"$%s$" % pr.fmt_num(rules.gamma_rise), "-.", "left"))
    makers = {
        "fig2c_sigma_H": lambda: pr.fig_vs_gamma(pts, colours, "sigma_H_over_H", "sigma_H_over_H_err",
                                                 r"relative gap fluctuation $\sigma_H / \bar{H}$",
                                                 reference_value=pr.reference_sigma(pts), marks=marks_2c),
        "fig3a_mu_over_mu0": lambda: pr.fig_vs_gamma(pts, colours, "mu_over_mu0", "mu_over_mu0_err",
                                                     r"friction ratio $\mu / \mu_0$", hline=1.0),
        "fig3b_mu_vs_u": lambda: pr.fig_mu_vs_u(pts, colours),
        "fig4_energy_penalty": lambda: pr.fig_energy_penalty(pts, colours, rules.eps_claim),
        "fig5_phase_diagram": lambda: pr.fig_phase_diagram(pts, amplitudes=[rules.phase_amplitude]),
    }
    chosen = histogram_series(pts, rules)
    if chosen is not None and pts.hist is not None:
        makers["fig2c_H_histograms"] = lambda: pr.fig_histograms_at_gamma(pts, colours, chosen[0], chosen[1],
                                                                          HISTOGRAM_GAMMAS)
    return makers


def write_figures(pts, rules, out, dpi, pdf):
    """Draws the figures into `out`; returns (written paths, notes on figures not made)."""
    from . import plot as pr
    import matplotlib
    import matplotlib.pyplot as plt

    matplotlib.use("Agg")  # files only, no window

    os.makedirs(out, exist_ok=True)
    pr.setup_style()
    written, notes = [], []
    makers = figure_makers(pts, rules)
    for name in FIGURES:
        if name not in makers:
            notes.append("%s.png not made: no H histograms of a vibrated series in the file" % name)
            continue
        fig = makers[name]()
        written += pr.save_figure(fig, out, name, dpi, pdf)
        plt.close(fig)
    if not np.any(np.isclose(pts["A"][pts.valid & ~pts.reference], rules.phase_amplitude)):
        notes.append("fig5_phase_diagram.png: no finished point at A/d = %s (the panel is empty)"
                     % fmt(rules.phase_amplitude))
    return written, notes


# ----------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------

def overview(pts, path):
    res = pts.results
    jobs = res.jobs
    status = jobs.code("status")
    coverage, missing = pressure_coverage(pts)
    parts = res.parts
    planned = []
    for part in parts:
        grid = (part.config or {}).get("grid", {}) if isinstance(part.config, dict) else {}
        p_axis = grid.get("pressure")
        if isinstance(p_axis, list):
            planned += [v for v in p_axis if v not in planned]
        elif p_axis is not None:
            planned = None
            break
    lines = ["# Reproduction of the study's claims", ""]
    for part in parts:
        lines.append("- File: `%s` (vibroshear %s, commit %s, written %s; %d points, %d jobs)" % (
            part.path, part.attrs.get("version", "?"), part.attrs.get("git_commit", "?"),
            part.attrs.get("created", "?"), part.points.n, part.jobs.n))
    lines += ["- %d state points (%d with a finished replica), %d jobs: %d ok, %d drifting, %d failed" % (
                 pts.n, int(pts.valid.sum()), jobs.n, int(np.sum(status == 0)), int(np.sum(status == 1)),
                 int(np.sum(status == 2))),
             "- %s" % coverage]
    if planned:
        lines.append("- The %s plan%s p = %s" % ("file's config" if len(parts) == 1 else "files' configs",
                                                "s" if len(parts) == 1 else "", fmt_list(sorted(planned))))
    if missing:
        lines.append("- **Partial grid**: what needs the missing pressures is 'cannot tell' or judged on "
                     "the pressures present, as each verdict says.")
    return lines


def build_report(pts, path, rules, figures=None, notes=()):
    sections = [claim(pts, rules) for claim in CLAIMS]
    out = overview(pts, path)
    out += ["", "## Summary", "", "| claim | verdict | measured |", "|---|---|---|"]
    for s in sections:
        out.append("| %d. %s | **%s** | %s |" % (s.number, s.title, s.verdict.word, s.short or "—"))
    out.append("")
    for s in sections:
        out.append(s.markdown())
    out += ["## Figures", "", "Our reading of the study's figures (a reading, not its captions):", ""]
    for name, text in FIGURES.items():
        made = figures is not None and any(os.path.basename(f) == name + ".png" for f in figures)
        out.append("- `%s.png`%s: %s" % (name, "" if made or figures is None else " (not made)", text))
    out += ["- %s" % n for n in notes]
    out += ["", "## Rules", "", "Every threshold above, set in `Rules` of tools/reproduce.py and changeable on "
            "its command line (`--name-with-dashes VALUE`):", "", rules_table(rules), ""]
    return "\n".join(out) + "\n", sections


def parse_args(argv):
    parser = argparse.ArgumentParser(description="Check a vibroshear results file against the study's claims.")
    parser.add_argument("results", nargs="+",
                        help="results file (HDF5) written by vibroshear sweep; several are joined into one grid")
    parser.add_argument("--out", default=".", help="directory for the figures (made if absent; default .)")
    parser.add_argument("--report", help="write the markdown report here instead of standard output")
    parser.add_argument("--pdf", action="store_true", help="also write each figure as PDF")
    parser.add_argument("--dpi", type=int, default=200, help="PNG resolution (default 200)")
    parser.add_argument("--no-figures", action="store_true", help="the report only")
    group = parser.add_argument_group("rules (every threshold of the verdicts)")
    for f in dataclasses.fields(Rules):
        group.add_argument("--" + f.name.replace("_", "-"), type=type(f.default), default=f.default,
                           metavar="X", help="%s (default %s)" % (f.metadata["help"].replace("%", "%%"), f.default))
    args = parser.parse_args(argv)
    rules = Rules(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Rules)})
    return args, rules


def main(argv=None):
    args, rules = parse_args(argv)
    try:
        pts = load_points(args.results, rules)
    except vr.ResultsError as exc:
        print("reproduce: error: %s" % exc, file=sys.stderr)
        return 2
    figures, notes = None, []
    if not args.no_figures:
        figures, notes = write_figures(pts, rules, args.out, args.dpi, args.pdf)
    text, _ = build_report(pts, " + ".join(args.results), rules, figures, notes)
    if args.report:
        with open(args.report, "w") as fh:
            fh.write(text)
        print("wrote %s" % args.report, file=sys.stderr)
    else:
        sys.stdout.write(text)
    for f in figures or []:
        print("wrote %s" % f, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
