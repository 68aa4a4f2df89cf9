"""Claim 2 of vibroshear.reproduce, on the gap's fluctuations: sigma_H/H_bar against Gamma
grows from Gamma = 0.1, peaks near 1.5 and falls abruptly after it, rises again above
Gamma = 10, where the H distribution is bimodal (the dip test of every job's histogram).
"""

import math

import numpy as np

from . import results as vr  # the one reader of results files
from .reproduce_data import reference_row, series_keys, series_rows
from .reproduce_rules import (AGREES, BEFORE, CANNOT, DISAGREES, PAST, Section, Verdict, fmt, fmt_interval,
                              fmt_pm, interval_verdict, onset_interval, tally, worst)
from .reproduce_stats import bimodality, sarle_coefficient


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
