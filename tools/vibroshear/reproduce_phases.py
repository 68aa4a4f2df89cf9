"""Claims 5 to 7 of vibroshear.reproduce, on the phases: superlubricity (mu < 0.01) for
u > max(10, eq. 3); the energy penalty eps (eq. 1) of about 50 at the superlubric limit
for p >> 5, bracketed across each series' onset; the phase diagram at A/d = 1 (Fig. 5),
measured against predicted phases, and over every amplitude.
"""

import math

import numpy as np

from .points import energy_penalty_err
from .reproduce_data import (PHASE, STUDY_PRESSURES, describe_point, phase_rule_text, phase_state,
                             series_keys, series_rows)
from .reproduce_rules import (AGREES, CANNOT, DISAGREES, Section, Verdict, fmt, fmt_interval, fmt_list,
                              fmt_pm, interval_verdict, onset_interval, tally)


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
                  % (phase_rule_text(pts.results), fmt(rules.u_factor), fmt(rules.u_factor), 100 * rules.majority),
                  numbers="u of the grid points (eq. 3.3); the phases are /points/phase, decided from mu's "
                  "interval (docs/model.md §3).")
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


def superlubric_brackets(pts, rules):
    """Per (p, A) series by u: (p, A, row of the last point not superlubric before the
    superlubric tail or None, row of the tail's first point or None); undetermined
    points are neither (claim 5's onset bracket)."""
    out = []
    for p, A, lo, hi, _, first in superlubric_onsets(pts, rules):
        rows = series_rows(pts, p, A, by="u")
        last = rows[np.flatnonzero(pts["u"][rows] == lo)[0]] if lo > 0 else None
        out.append((p, A, last, first))
    return out


def eps_bracket_verdict(eps, err, claim, k):
    """Does the bracket between two eps (each widened by k errors) hold `claim`?"""
    e = np.nan_to_num(np.asarray(err, dtype=float))
    lo, hi = float(np.min(eps - k * e)), float(np.max(eps + k * e))
    text = "eps %s to %s" % (fmt(float(min(eps)), 3), fmt(float(max(eps)), 3))
    if lo <= claim <= hi:
        return Verdict(AGREES, "%s holds %s" % (text, fmt(claim)))
    return Verdict(DISAGREES, "%s, %s %s" % (text, fmt(claim), "below it" if claim < lo else "above it"))


def claim_energy(pts, rules):
    k = rules.sigmas
    study = (2 / math.pi) * rules.u_superlubric / rules.mu0_claim
    sec = Section(6, "Energy penalty at the superlubric limit for p >> 5",
                  "eps (eq. 1) is about %s at the superlubric limit for p >> 5 (with mu0 = %s and u = %s, eq. 1's "
                  "term (2/(pi mu0)) u alone is %s)." % (fmt(rules.eps_claim), fmt(rules.mu0_claim),
                                                        fmt(rules.u_superlubric), fmt(study, 3)),
                  "per (p, A) series at p >= %s, the onset of superlubricity is bracketed by the last point not "
                  "superlubric and the first of the superlubric tail (claim 5's bracket); eps at the two, each "
                  "± %s errors, bracket eps at the onset. A series agrees when its bracket holds %s; at least "
                  "%.0f %% of the decided series must agree."
                  % (fmt(rules.eps_p_min), fmt(k), fmt(rules.eps_claim), 100 * rules.majority),
                  numbers="eps per point (/points/energy_penalty, eq. 1 with the point's mu and its pressure's "
                  "mu0); its error propagates mu's and mu0's errors (a lone run's error is a lower bound).")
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
    sec.add("All superlubric points at p >= %s: %d, eps median %s, range %s to %s."
            % (fmt(rules.eps_p_min), sl.sum(), fmt(np.median(eps[sl])), fmt(eps[sl].min()), fmt(eps[sl].max())))
    sec.add("", "| p | A/d | onset u | eps, last not superlubric | eps, first superlubric | verdict |",
            "|---|---|---|---|---|---|")
    verdicts = []
    for p, A, last, first in superlubric_brackets(pts, rules):
        if p < rules.eps_p_min or first is None:
            continue
        if last is None:
            v = Verdict(CANNOT, "the series is superlubric from its first point")
            cells = "— | %s" % fmt_pm(eps[first], err[first])
        else:
            v = eps_bracket_verdict(eps[[last, first]], err[[last, first]], rules.eps_claim, k)
            cells = "%s (u %s) | %s" % (fmt_pm(eps[last], err[last]), fmt(pts["u"][last]), fmt_pm(eps[first], err[first]))
        verdicts.append(v)
        lo_u = pts["u"][last] if last is not None else 0.0
        sec.add("| %s | %s | %s | %s (u %s) | %s |" % (fmt(p), fmt(A), fmt_interval(lo_u, pts["u"][first]), cells,
                                                     fmt(pts["u"][first]), v))
    missing = [p for p in wanted if p not in have]
    note = ("; p = %s missing" % fmt_list(missing)) if missing else ""
    if not verdicts:
        sec.verdict = Verdict(CANNOT, "no series at p >= %s with a superlubric tail%s" % (fmt(rules.eps_p_min), note))
        return sec
    sec.verdict = tally(verdicts, rules)
    sec.verdict.why += note
    n_ok = sum(v.word == AGREES for v in verdicts)
    sec.short = "the onset's eps bracket holds %s in %d of %d series" % (fmt(rules.eps_claim), n_ok, len(verdicts))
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
                  "phase have the predicted one; also counted over every amplitude."
                  % (fmt(A0), 100 * rules.phase_agreement),
                  numbers="/points/phase (measured: mu's and mu/mu0's intervals, docs/model.md §3) against "
                  "/points/phase_predicted (eqs. 2 and 3 at the point's Gamma and u).")
    rows = np.flatnonzero(~pts.reference & np.isclose(pts["A"], A0) & (pts["f"] > 0))
    every = np.flatnonzero(~pts.reference & (pts["f"] > 0))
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
    v_at = Verdict(word, "%.0f %% of %d determined points agree (rule: at least %.0f %%)%s"
                   % (100 * frac, len(det), 100 * rules.phase_agreement, note))
    det_all = every[np.isin(pts.phase[every], [PHASE[c] for c in cols])]
    n_all = int(np.sum(pts.phase[det_all] == pts.phase_predicted[det_all]))
    frac_all = n_all / len(det_all)
    v_all = Verdict(AGREES if frac_all >= rules.phase_agreement else DISAGREES,
                    "%d of %d determined points (%.0f %%) over every amplitude" % (n_all, len(det_all), 100 * frac_all))
    sec.add("", "Every amplitude: %d of %d determined points (%.0f %%) in the predicted phase." % (
        n_all, len(det_all), 100 * frac_all))
    sec.parts = [("at A/d = %s (the study's)" % fmt(A0), v_at), ("every amplitude", v_all)]
    sec.verdict = v_at
    sec.short = "%d of %d agree" % (len(agree), len(det))
    return sec
