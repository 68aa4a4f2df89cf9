"""Claims 1, 3 and 4 of vibroshear.reproduce, on friction: mu0 (f = 0) of about 0.2 and its
trend with log p; the weakening from Gamma = 0.1 (eq. 2), from the file's measured
phases; mu = c/u with c = 0.1 above Gamma = 0.2 (eq. 3), the same at every pressure.
"""

import math

import numpy as np

from .reproduce_data import (PHASE, STUDY_PRESSURES, fit_selection, phase_rule_text, phase_state,
                             pressure_coverage, reference_row, series_keys, series_rows)
from .reproduce_rules import (AGREES, CANNOT, DISAGREES, Section, Verdict, band_verdict, fmt, fmt_interval,
                              fmt_list, fmt_pm, interval_verdict, onset_interval, tally, worst)
from .reproduce_stats import chi2_sf, fit_c_over_u, weighted_line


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
