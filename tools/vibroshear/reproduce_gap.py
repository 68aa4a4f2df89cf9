"""Claim 2 of vibroshear.reproduce, on the gap's fluctuations: sigma_H/H_bar against Gamma
grows from Gamma = 0.1, peaks near 1.5 and falls abruptly after it, rises again above
Gamma = 10, where the H distribution is bimodal (the dip test of every job's histogram);
against each pressure's floor at rest (the effectively unvibrated runs), at the study's
amplitude and over every amplitude.
"""

import math

import numpy as np

from . import results as vr  # the one reader of results files
from .reproduce_data import reference_row, series_keys, series_rows
from .reproduce_rules import (AGREES, BEFORE, CANNOT, DISAGREES, PAST, Section, Verdict, fmt, fmt_interval,
                              fmt_pm, interval_verdict, onset_interval, tally, worst)
from .reproduce_stats import bimodality, sarle_coefficient


MAD_SCALE = 1.4826  # 1.4826 MAD estimates a normal distribution's standard deviation


def sigma_floor(pts, p, rules):
    """sigma_H/H_bar at rest at pressure p, from the ensemble of effectively unvibrated
    runs (the jobs at f = 0 or with Gamma < rules.floor_gamma): (median, scatter of one
    run as 1.4826 MAD, runs). With fewer than rules.floor_min_runs runs: the f = 0
    point's value and error (runs: its replicas), or NaNs without one."""
    jobs = pts.jobs
    s = np.asarray(jobs.column("sigma_H_over_H"), dtype=float)
    g = np.asarray(jobs["Gamma"], dtype=float)
    ok = (jobs.code("status") != vr.STATUS_CODES["failed"]) & np.isfinite(s) & (np.asarray(jobs["p"]) == p)
    quiet = ok & ((np.asarray(jobs["reference"]) != 0) | (np.nan_to_num(g, nan=np.inf) < rules.floor_gamma))
    values = s[quiet]
    if len(values) >= rules.floor_min_runs:
        med = float(np.median(values))
        return med, MAD_SCALE * float(np.median(np.abs(values - med))), int(len(values))
    ref = reference_row(pts, p)
    if ref is None or not np.isfinite(pts["sigma_H_over_H"][ref]):
        return float("nan"), float("nan"), 0
    return float(pts["sigma_H_over_H"][ref]), float(pts["sigma_H_over_H_err"][ref]), int(pts.n_finished[ref])


def sigma_state(pts, rows, floor, rules):
    """PAST where sigma_H/H_bar exceeds the floor (value, one run's scatter) by
    rules.sigma_rise_rel of it and by rules.sigmas times the larger of the scatter and the
    point's own error, else BEFORE."""
    s, e = pts["sigma_H_over_H"][rows], pts["sigma_H_over_H_err"][rows]
    s0, spread = floor[0], floor[1]
    scale = np.maximum(np.nan_to_num(e), np.nan_to_num(spread))
    margin = np.maximum(rules.sigmas * scale, rules.sigma_rise_rel * s0)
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
    abruptly': agrees when the next point lies below drop_ratio of the peak and the fall
    is beyond errors, disagrees when it lies above drop_ratio of the peak beyond errors,
    cannot tell in between (the errors straddle the rule)."""
    if i + 1 >= len(g):
        return float("nan"), float("nan"), Verdict(CANNOT, "no point after the peak")
    r = s[i + 1] / s[i]
    e_peak, e_next = np.nan_to_num(e[i]), np.nan_to_num(e[i + 1])
    r_err = r * math.hypot(e_next / s[i + 1], e_peak / s[i])
    step = "over x%s in Gamma" % fmt(g[i + 1] / g[i], 2)
    fall = s[i] - s[i + 1]
    if r < rules.drop_ratio and fall > rules.sigmas * math.hypot(e_peak, e_next):
        return r, r_err, Verdict(AGREES, "ratio %s %s" % (fmt(r, 2), step))
    above = s[i + 1] - rules.drop_ratio * s[i]
    if above > rules.sigmas * math.hypot(e_next, rules.drop_ratio * e_peak):
        return r, r_err, Verdict(DISAGREES, "ratio %s %s, above %s beyond errors"
                                 % (fmt(r, 2), step, fmt(rules.drop_ratio)))
    return r, r_err, Verdict(CANNOT, "ratio %s %s: within errors of %s, or a fall within errors"
                             % (fmt_pm(r, r_err), step, fmt(rules.drop_ratio)))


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
    e_dip, e_top = np.nan_to_num(e[j]), np.nan_to_num(e[k])
    if s[k] - s[j] > rules.sigmas * math.hypot(e_dip, e_top) and ratio > 1 + rules.rise_rel:
        return ratio, Verdict(AGREES, "ratio %s" % fmt(ratio, 2))
    # No rise: the largest value above gamma_rise is below (1 + rise_rel) of the dip beyond
    # errors; in between the errors straddle the rule.
    short = (1 + rules.rise_rel) * s[j] - s[k]
    if short > rules.sigmas * math.hypot(e_top, (1 + rules.rise_rel) * e_dip):
        return ratio, Verdict(DISAGREES, "ratio %s, below %s beyond errors" % (fmt(ratio, 2), fmt(1 + rules.rise_rel)))
    return ratio, Verdict(CANNOT, "ratio %s: within errors of %s, or a rise within errors"
                          % (fmt(ratio, 2), fmt(1 + rules.rise_rel)))


def histogram_tests(pts, rules, amplitude=None):
    """The dip test and Sarle's coefficient on every finished vibrated job's H histogram
    (at A/d = amplitude only when given): a list of (job row, Gamma, bimodal, Sarle's BC)."""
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
        if amplitude is not None and not np.isclose(jobs["A"][row], amplitude):
            continue
        counts = res.hist[row]
        if counts.sum() <= 0 or not (np.isfinite(lo_col[row]) and np.isfinite(hi_col[row])):
            continue
        edges = np.linspace(lo_col[row], hi_col[row], len(counts) + 1)
        is_bi, _ = bimodality(counts, rules)
        out.append((row, float(jobs["Gamma"][row]), is_bi,
                    sarle_coefficient(counts, 0.5 * (edges[1:] + edges[:-1]))))
    return out


def bimodality_part(pts, rules, sec, amplitude=None):
    tests = histogram_tests(pts, rules, amplitude)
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
    where = "every amplitude" if amplitude is None else "A/d = %s" % fmt(amplitude)
    sec.add("Bimodality (dip test, every finished job's H histogram, %s): %d of %d jobs bimodal above "
            "Gamma = %s, %d of %d at or below it. Sarle's coefficient (not used for the verdict; > 5/9 "
            "suggests bimodality): median %s above, %s below."
            % (where, nb, n, fmt(rules.gamma_rise), mb, m, fmt(bc_above, 2), fmt(bc_below, 2)))
    if n == 0:
        return Verdict(CANNOT, "no job above Gamma = %s (needs larger Gamma)" % fmt(rules.gamma_rise))
    word = AGREES if nb / n >= rules.bimodal_share else DISAGREES
    return Verdict(word, "%d of %d histograms above Gamma = %s bimodal (rule: at least %.0f %%)"
                   % (nb, n, fmt(rules.gamma_rise), 100 * rules.bimodal_share))


def series_parts(pts, p, A, floor, rules):
    """The four parts of claim 2 on one series: (verdicts by part, table row, onset Gamma
    or None, peak Gamma or None)."""
    rows = series_rows(pts, p, A)
    rows = rows[np.isfinite(pts["sigma_H_over_H"][rows])]
    if not len(rows) or not np.isfinite(floor[0]):
        v = Verdict(CANNOT, "no floor at rest at p = %s (no f = 0 point, no unvibrated run)" % fmt(p))
        return ({k: v for k in ("onset", "peak", "drop", "rise")},
                "| %s | %s | — | — | cannot tell (no floor at rest) | | | |" % (fmt(p), fmt(A)), None, None)
    g, s, e = pts["Gamma"][rows], pts["sigma_H_over_H"][rows], pts["sigma_H_over_H_err"][rows]
    # The onset is sought up to the claimed peak: past it the value falls back.
    rising = g <= rules.gamma_peak
    lo, hi = onset_interval(g[rising], sigma_state(pts, rows[rising], floor, rules), rules.persist)
    v_on = interval_verdict(lo, hi, rules.gamma_onset, rules.gamma_factor)
    if not rising.any():
        v_on = Verdict(CANNOT, "no point at Gamma <= %s" % fmt(rules.gamma_peak))
    peak = sigma_peak(g, s, rules)
    if peak is None:
        v_pk = Verdict(CANNOT, "no point below Gamma = %s" % fmt(rules.gamma_rise))
        r, r_err, v_dr = float("nan"), float("nan"), Verdict(CANNOT, "no peak")
        rise, v_ri = float("nan"), Verdict(CANNOT, "no peak")
        peak_text, g_peak, step_text = "—", None, ""
    else:
        i, (plo, phi) = peak
        v_pk = peak_verdict(g, i, (plo, phi), rules)
        g_peak = g[i] if v_pk.word != CANNOT else None
        r, r_err, v_dr = drop_after_peak(g, s, e, i, rules)
        rise, v_ri = rise_above(g, s, e, i, rules)
        peak_text = "%s (%s) %s" % (fmt(g[i]), fmt(s[i]), v_pk.word)
        step_text = " (x%s)" % fmt(g[i + 1] / g[i], 2) if i + 1 < len(g) else ""
    row = "| %s | %s | %s–%s | %s (%d runs) | %s %s | %s | %s%s %s | %s %s |" % (
        fmt(p), fmt(A), fmt(g[0], 2), fmt(g[-1], 2), fmt_pm(floor[0], floor[1]), floor[2],
        fmt_interval(lo, hi), v_on.word, peak_text, fmt_pm(r, r_err), step_text, v_dr.word, fmt(rise, 2), v_ri.word)
    onset = hi if v_on.word != CANNOT and np.isfinite(hi) else None
    return dict(onset=v_on, peak=v_pk, drop=v_dr, rise=v_ri), row, onset, g_peak


def claim_sigma_h(pts, rules):
    A0 = rules.phase_amplitude
    sec = Section(2, "Fluctuations of the gap: sigma_H/H_bar against Gamma (Fig. 2c at A/d = %s)" % fmt(A0),
                  "sigma_H/H_bar starts to grow at Gamma about %s, peaks near Gamma = %s and falls "
                  "abruptly after; it rises again above Gamma = %s, where the H distribution is "
                  "bifurcated (bimodal) (the study's Fig. 2c: A/d = %s)."
                  % (fmt(rules.gamma_onset), fmt(rules.gamma_peak), fmt(rules.gamma_rise), fmt(A0)),
                  "per (p, A) series against its pressure's floor at rest: the median of sigma_H/H_bar over the "
                  "effectively unvibrated runs (f = 0 or Gamma < %s), their scatter one run's error (1.4826 MAD). "
                  "Onset (sought at Gamma up to the claimed peak, past which the value falls back): first Gamma "
                  "where sigma_H/H_bar exceeds the floor by %s of it and by %s times the larger of that scatter "
                  "and its own error (for %d consecutive points); peak: the largest value below Gamma = %s; both "
                  "agree when their bracket (neighbouring grid points) overlaps [claim / %s, claim x %s]. Abrupt "
                  "fall: the next point below %s of the peak, beyond errors (above it beyond errors: disagrees; "
                  "between: cannot tell). Rise: the largest value above Gamma = %s over the smallest between peak "
                  "and %s, by %s and beyond errors (short of it beyond errors: disagrees). Each part: at least "
                  "%.0f %% of the decided series. Bimodality: dip test (see rules). Agrees when every part does; "
                  "judged at A/d = %s (the verdict) and over every amplitude."
                  % (fmt(rules.floor_gamma), fmt(rules.sigma_rise_rel), fmt(rules.sigmas), rules.persist,
                     fmt(rules.gamma_rise), fmt(rules.gamma_factor), fmt(rules.gamma_factor), fmt(rules.drop_ratio),
                     fmt(rules.gamma_rise), fmt(rules.gamma_rise), fmt(1 + rules.rise_rel), 100 * rules.majority,
                     fmt(A0)),
                  numbers="sigma_H/H_bar and its error per point (/points; a lone run's error is a lower bound); "
                  "the floor from /jobs sigma_H_over_H of the unvibrated runs, median ± 1.4826 MAD (runs counted).")
    sec.add("| p | A/d | Gamma range | floor at rest | onset Gamma | peak Gamma (value) | drop ratio (Gamma step) | rise above %s |"
            % fmt(rules.gamma_rise), "|---|---|---|---|---|---|---|---|")
    keys = series_keys(pts)
    floors = {p: sigma_floor(pts, p, rules) for p in sorted({k[0] for k in keys})}
    per_series, onsets, peaks = [], {}, {}
    for p, A in keys:
        parts, row, onset, peak = series_parts(pts, p, A, floors[p], rules)
        per_series.append(parts)
        sec.add(row)
        onsets[(p, A)], peaks[(p, A)] = onset, peak
    sec.add("")
    names = {"onset": "onset near Gamma = %s" % fmt(rules.gamma_onset),
             "peak": "peak near Gamma = %s" % fmt(rules.gamma_peak),
             "drop": "abrupt fall after the peak", "rise": "rise above Gamma = %s" % fmt(rules.gamma_rise),
             "bimodal": "bimodal H above Gamma = %s" % fmt(rules.gamma_rise)}
    judged = []
    for label, amplitude in (("at A/d = %s (the study's)" % fmt(A0), A0), ("every amplitude", None)):
        chosen = [i for i, k in enumerate(keys) if amplitude is None or np.isclose(k[1], amplitude)]
        verdicts = {key: tally([per_series[i][key] for i in chosen], rules) for key in ("onset", "peak", "drop", "rise")}
        verdicts["bimodal"] = bimodality_part(pts, rules, sec, amplitude)
        sec.add("", "| part, %s | verdict |" % label, "|---|---|")
        for key, v in verdicts.items():
            sec.add("| %s | %s |" % (names[key], v))
        sec.add("")
        judged.append((label, Verdict(worst(list(verdicts.values())),
                                      "; ".join("%s: %s" % (names[k], v.word) for k, v in verdicts.items()))))
        on = [onsets[keys[i]] for i in chosen if onsets[keys[i]] is not None]
        pk = [peaks[keys[i]] for i in chosen if peaks[keys[i]] is not None]
        if on:
            sec.add("Onset Gamma of the decided series, %s (first point past the threshold): median %s, range %s "
                    "to %s." % (label, fmt(np.median(on)), fmt(min(on)), fmt(max(on))))
        if pk:
            sec.add("Peak Gamma of the decided series, %s: median %s, range %s to %s."
                    % (label, fmt(np.median(pk)), fmt(min(pk)), fmt(max(pk))))
    at_rest = {p: int(np.sum((np.asarray(pts.jobs["p"]) == p) & (np.asarray(pts.jobs["reference"]) != 0)
                             & (pts.jobs.code("status") != vr.STATUS_CODES["failed"]))) for p in floors}
    sec.add("", "Floor at rest per pressure (median ± 1.4826 MAD of the unvibrated runs: the f = 0 runs and the "
            "vibrated ones with Gamma < %s): %s." % (fmt(rules.floor_gamma), "; ".join(
                "p = %s: %s (%d runs, %d at f = 0)" % (fmt(p), fmt_pm(f[0], f[1]), f[2], at_rest[p])
                for p, f in floors.items())))
    sec.parts = judged
    sec.verdict = Verdict(judged[0][1].word, "at A/d = %s: %s; every amplitude: %s"
                          % (fmt(A0), judged[0][1].why, judged[1][1].word))
    on = [v for v in onsets.values() if v is not None]
    pk = [v for v in peaks.values() if v is not None]
    sec.short = "onset median %s, peak median %s" % (fmt(np.median(on)) if on else "n/a",
                                                    fmt(np.median(pk)) if pk else "n/a")
    return sec
