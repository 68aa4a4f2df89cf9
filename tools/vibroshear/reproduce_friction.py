"""Claims 1, 3 and 4 of vibroshear.reproduce, on friction: mu0 (f = 0) falls with p and is
0.2 at p >> 5 (two parts); the weakening from Gamma = 0.1 (eq. 2), from the file's
measured phases, at the study's amplitude and over every amplitude; mu = c/u with c = 0.1
above Gamma = 0.2 (eq. 3), the same at every pressure, and the series where mu rises
again with u.
"""

import math

import numpy as np

from .reproduce_data import (PHASE, STUDY_PRESSURES, fit_selection, phase_rule_text, phase_state,
                             pressure_coverage, reference_row, series_keys, series_rows)
from .reproduce_rules import (AGREES, CANNOT, DISAGREES, Section, Verdict, band_verdict, fmt, fmt_interval,
                              fmt_list, fmt_pm, interval_verdict, onset_interval, tally, worst)
from .reproduce_stats import chi2_sf, fit_c_over_u, weighted_line


def mu0_table(pts):
    """Per pressure with a finished f = 0 point: (p, mu0, its error, replicas, H_bar, I)."""
    out = []
    for p in sorted(float(v) for v in pts.pressures()):
        row = reference_row(pts, p)
        if row is None or not np.isfinite(pts["mu"][row]):
            continue
        H = float(pts["H_mean"][row])
        # I = (V / H_bar) d sqrt(rho / p): the shear rate in units of the pressure's time
        # scale (in the study's units V = d = rho = 1, I = 1 / (H_bar sqrt(p))).
        I = 1.0 / (H * math.sqrt(p)) if H > 0 else float("nan")
        out.append((p, float(pts["mu"][row]), float(pts["mu_err"][row]), int(pts.n_finished[row]), H, I))
    return out


def falls_verdict(ps, mu0s, errs, rules):
    """Does mu0 fall with p? The weighted line mu0 = a + b log10 p: agrees when b lies
    below 0 by more than rules.sigmas errors, disagrees when above 0 by as much, else
    cannot tell. Returns (verdict, b, b_err, chi^2/dof)."""
    if len(ps) < 2:
        nan = float("nan")
        return Verdict(CANNOT, "needs mu0 at two pressures or more; has p = %s" % fmt_list(ps)), nan, nan, nan
    b, b_err, red = weighted_line(np.log10(ps), np.asarray(mu0s), np.maximum(np.asarray(errs), 1e-12))
    what = "d mu0 / d log10 p = %s per decade over p = %s to %s" % (fmt_pm(b, b_err), fmt(min(ps)), fmt(max(ps)))
    if b + rules.sigmas * b_err < 0:
        return Verdict(AGREES, what), b, b_err, red
    if b - rules.sigmas * b_err > 0:
        return Verdict(DISAGREES, what + ": mu0 rises with p"), b, b_err, red
    return Verdict(CANNOT, what + ": within %s errors of no trend" % fmt(rules.sigmas)), b, b_err, red


def claim_mu0(pts, rules):
    lo, hi = rules.mu0_claim - rules.mu0_band, rules.mu0_claim + rules.mu0_band
    sec = Section(1, "Friction at rest mu0: falls with p; %s at p >> 5" % fmt(rules.mu0_claim),
                  "mu0 (f = 0) depends on p (the study's SI: it falls as p grows); the study takes mu0 = %s for "
                  "the energy penalty at p >> 5." % fmt(rules.mu0_claim),
                  "two parts. Falls with p: the weighted line of mu0 against log10 p over every pressure with a "
                  "finished f = 0 point; agrees when its slope lies below 0 by more than %s errors (the slope's "
                  "error scaled by sqrt(chi^2/dof) when that exceeds 1). %s at p >> 5: at each p >= %s, mu0 ± %s "
                  "err inside %s ± %s; every such pressure must agree (one disagreeing: disagrees)."
                  % (fmt(rules.sigmas), fmt(rules.mu0_claim), fmt(rules.eps_p_min), fmt(rules.sigmas),
                     fmt(rules.mu0_claim), fmt(rules.mu0_band)),
                  numbers="mu0 is the f = 0 reference point's mu (/points/mu: the mean of its replicas) ± its "
                  "/points/mu_err (the combined error of its replicas, docs/model.md §4); I = 1/(H_bar sqrt(p)).")
    table = mu0_table(pts)
    high = [row for row in table if row[0] >= rules.eps_p_min]
    sec.add("| p | mu0 | replicas | H_bar/d | inertial number I | against %s ± %s |" % (fmt(rules.mu0_claim), fmt(rules.mu0_band)),
            "|---|---|---|---|---|---|")
    have = [row[0] for row in table]
    high_verdicts = []
    for p, mu0, err, n, H, I in table:
        cell = "— (p < %s: not claimed)" % fmt(rules.eps_p_min)
        if p >= rules.eps_p_min:
            v = band_verdict(mu0, err, lo, hi, rules.sigmas, "mu0")
            high_verdicts.append(v)
            cell = str(v)
        sec.add("| %s | %s | %d | %s | %s | %s |" % (fmt(p), fmt_pm(mu0, err), n, fmt(H, 4) if math.isfinite(H) else "—",
                                                   fmt(I, 2) if math.isfinite(I) else "—", cell))
    missing = [p for p in STUDY_PRESSURES if not np.any(np.isclose(have, p))]
    for p in missing:
        sec.add("| %s | — | — | — | — | **cannot tell** (no finished f = 0 point) |" % fmt(p))
    sec.add("")
    if not table:
        sec.verdict = Verdict(CANNOT, "no finished f = 0 reference point (needs the reference jobs)")
        return sec
    ps, mu0s, errs = [r[0] for r in table], [r[1] for r in table], [r[2] for r in table]
    v_fall, b, b_err, red = falls_verdict(ps, mu0s, errs, rules)
    if np.isfinite(b):
        sec.add("Trend: d mu0 / d log10 p = %s per decade (chi^2/dof of the line %s); mu0 from %s to %s over p = %s "
                "to %s." % (fmt_pm(b, b_err), fmt(red), fmt(max(mu0s), 3), fmt(min(mu0s), 3), fmt(min(ps)), fmt(max(ps))))
    if high:
        v_high = Verdict(worst(high_verdicts), "measured %s at p = %s" % (
            fmt(min(r[1] for r in high), 3) if len(high) == 1 else "%s to %s" % (fmt(min(r[1] for r in high), 3),
                                                                                 fmt(max(r[1] for r in high), 3)),
            fmt_list([r[0] for r in high])))
    else:
        v_high = Verdict(CANNOT, "no finished f = 0 point at p >= %s (the file has p = %s)" % (fmt(rules.eps_p_min),
                                                                                          fmt_list(ps)))
    sec.parts = [("falls with p", v_fall), ("%s at p >> 5" % fmt(rules.mu0_claim), v_high)]
    note = "; no f = 0 point at p = %s" % fmt_list(missing) if missing else ""
    sec.verdict = Verdict(worst([v_fall, v_high]), "falls with p: %s; %s at p >> 5: %s%s"
                          % (v_fall.word, fmt(rules.mu0_claim), v_high.word, note))
    sec.short = "mu0 = %s at p = %s" % (", ".join(fmt(y, 2) for y in mu0s), fmt_list(ps))
    if len(table) >= 2 and all(math.isfinite(r[5]) for r in table):
        # Reported, not a verdict: at a fixed V the pressure sets the inertial number, and
        # a dense flow's friction is a function mu(I) of it (falling to a floor as I -> 0).
        sec.add("Against the inertial number (reported, no verdict): at fixed V a higher p is a smaller "
                "I = (V/H_bar) d sqrt(rho/p); mu0 = %s at I = %s (p = %s)."
                % (", ".join(fmt(y, 2) for y in mu0s), ", ".join(fmt(r[5], 2) for r in table), fmt_list(ps)))
    return sec


def amplitude_parts(verdicts, keys, rules, sec, unit="series"):
    """The verdicts of the series `keys` ((p, A) each) tallied at the study's amplitude
    (rules.phase_amplitude) and over every amplitude: sets sec.parts and sec.verdict (the
    study's amplitude's, the one it draws) and returns the two verdicts."""
    at = [v for v, (p, A) in zip(verdicts, keys) if np.isclose(A, rules.phase_amplitude)]
    v_at = tally(at, rules, unit) if at else Verdict(CANNOT, "no series at A/d = %s" % fmt(rules.phase_amplitude))
    v_all = tally(verdicts, rules, unit)
    sec.parts = [("at A/d = %s (the study's)" % fmt(rules.phase_amplitude), v_at), ("every amplitude", v_all)]
    sec.verdict = Verdict(v_at.word, "at A/d = %s: %s; every amplitude: %s" % (fmt(rules.phase_amplitude), v_at.why,
                                                                             v_all.word))
    return v_at, v_all


def claim_weakening(pts, rules):
    sec = Section(3, "Weakening from Gamma = 0.1 (eq. 2; Fig. 4 at A/d = %s)" % fmt(rules.phase_amplitude),
                  "mu falls below mu0 from Gamma = %s on, at every pressure (the study's Fig. 4: A/d = %s)."
                  % (fmt(rules.gamma_onset), fmt(rules.phase_amplitude)),
                  "per (p, A) series, the onset bracket (last no-weakening point, first weakened point] "
                  "with weakened = measured phase weakening or superlubric, from %s; the onset must hold "
                  "for %d consecutive points; agrees when the bracket overlaps [%s, %s]; at least %.0f %% of "
                  "the decided series must agree, at A/d = %s (the verdict) and over every amplitude."
                  % (phase_rule_text(pts.results), rules.persist, fmt(rules.gamma_onset / rules.gamma_factor),
                     fmt(rules.gamma_onset * rules.gamma_factor), 100 * rules.majority, fmt(rules.phase_amplitude)),
                  numbers="Gamma of the grid points (eq. 3.4); the phases are /points/phase, decided from mu/mu0's "
                  "interval (docs/model.md §3).")
    if pts.phase is None:
        sec.verdict = Verdict(CANNOT, "the file has no /points/phase")
        return sec
    sec.add("| p | A/d | Gamma range | onset Gamma | verdict |", "|---|---|---|---|---|")
    verdicts, by_p, keys = [], {}, series_keys(pts)
    for p, A in keys:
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
    amplitude_parts(verdicts, keys, rules, sec)
    coverage, missing = pressure_coverage(pts)
    if missing and sec.verdict.word != CANNOT:
        sec.verdict.why += "; %s" % coverage
    allh = [h for hs in by_p.values() for h in hs]
    sec.short = "onset median %s" % (fmt(np.median(allh)) if allh else "n/a")
    return sec


def claim_collapse(pts, rules):
    lo, hi = rules.c_claim * (1 - rules.c_rel_tol), rules.c_claim * (1 + rules.c_rel_tol)
    sec = Section(4, "Pressure-independent mu = c/u above Gamma = 0.2 (eq. 3)",
                  "above Gamma = %s, mu = c/u with c = %s, the same at every pressure (Fig. 3a)."
                  % (fmt(rules.fit_gamma_min), fmt(rules.c_claim)),
                  "weighted least squares (weights 1/mu_err^2) of mu = c/u on the points with Gamma > %s, "
                  "measured phase weakening and mu > %s (mu = c/u cannot hold where it would exceed mu0, and "
                  "superlubric points sit on the floor of mu); c's error scaled by sqrt(chi^2/dof) when that "
                  "exceeds 1. c agrees when c ± %s err lies inside [%s, %s]. Pressure independence: c fitted "
                  "per pressure (at least %d points), consistent when the chi^2 of their scatter about the "
                  "common c has p-value > %s, or all within %.0f %% of it; needs two pressures or more."
                  % (fmt(rules.fit_gamma_min), fmt(rules.fit_mu_min), fmt(rules.sigmas), fmt(lo), fmt(hi),
                     rules.fit_min_points, fmt(rules.chi2_p_min), 100 * rules.c_rel_tol),
                  numbers="c and its error from the fit (docs/model.md eq. 3.8) of /points mu and mu_err (the "
                  "combined error of a point's replicas; a lone run's own error, a lower bound); the error of c "
                  "is scaled by sqrt(chi^2/dof) and not widened further. The points where mu rises again with u "
                  "are listed with their share of the chi^2.")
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
    rises_part(pts, rules, sec, sel, fit)
    sec.add("", "| part | verdict |", "|---|---|", "| c = %s | %s |" % (fmt(rules.c_claim), v_c),
            "| the same c at every pressure | %s |" % v_ind)
    sec.verdict = Verdict(worst([v_c, v_ind]), "c = %s: %s; pressure independence: %s"
                          % (fmt_pm(fit["c"], fit["err"]), v_c.word, v_ind.word))
    sec.short = "c = %s" % fmt_pm(fit["c"], fit["err"])
    return sec


def widest_pair(c, e):
    """The pair (i, j) of values c with errors e farthest apart in combined errors, and
    that distance |c_i - c_j| / sqrt(e_i^2 + e_j^2)."""
    best = (0, 0, 0.0)
    for i in range(len(c)):
        for j in range(i + 1, len(c)):
            z = abs(c[i] - c[j]) / math.hypot(e[i], e[j])
            if z > best[2]:
                best = (i, j, float(z))
    return best


def mu_rises(pts, rules):
    """Where mu rises again with u beyond its errors in the regime of the fit mu = c/u:
    per (p, A) series by u, a point k whose mu exceeds the previous point's by more than
    rules.sigmas combined errors, both at Gamma > rules.fit_gamma_min with mu above
    rules.fit_mu_min, after mu had fallen (an earlier point lies above the previous one
    by as much). A list of (p, A, rows of the previous point, k and the next point or
    None)."""
    out = []
    for p, A in series_keys(pts):
        rows = series_rows(pts, p, A, by="u")
        rows = rows[np.isfinite(pts["mu"][rows]) & np.isfinite(pts["mu_err"][rows])]
        mu, e = pts["mu"][rows], pts["mu_err"][rows]
        fit = (pts["Gamma"][rows] > rules.fit_gamma_min) & (mu > rules.fit_mu_min)
        for k in range(2, len(rows)):
            if not (fit[k] and fit[k - 1]) or mu[k] - mu[k - 1] <= rules.sigmas * math.hypot(e[k], e[k - 1]):
                continue
            fell = mu[:k - 1] - mu[k - 1] > rules.sigmas * np.hypot(e[:k - 1], e[k - 1])
            if fell.any():
                out.append((p, A, (rows[k - 1], rows[k], rows[k + 1] if k + 1 < len(rows) else None)))
    return out


def rises_part(pts, rules, sec, sel, fit):
    """The report's lines on mu rising again with u, and their share of the fit's chi^2."""
    rises = mu_rises(pts, rules)
    if not rises:
        sec.add("", "mu(u) falls monotonically within errors in the regime of the fit (Gamma > %s, mu > %s) in every "
                "series (no point above its predecessor by more than %s combined errors after mu had fallen)."
                % (fmt(rules.fit_gamma_min), fmt(rules.fit_mu_min), fmt(rules.sigmas)))
        return rises
    recompacts = sum(pts["H_mean"][trio[1]] < pts["H_mean"][trio[0]] for _, _, trio in rises)
    sec.add("", "mu rises again with u beyond its errors in the regime of the fit (Gamma > %s, mu > %s: more than %s "
            "combined errors above the previous point, after it had fallen) in %d series; at %d of these %d rises "
            "H_bar is below the previous point's (the layer recompacts):"
            % (fmt(rules.fit_gamma_min), fmt(rules.fit_mu_min), fmt(rules.sigmas),
               len({(p, A) for p, A, _ in rises}), recompacts, len(rises)))
    for p, A, trio in rises:
        pts_text = ", ".join("%s (Gamma %s, u %s, H_bar %s d)" % (fmt_pm(pts["mu"][i], pts["mu_err"][i]),
                                                                fmt(pts["Gamma"][i]), fmt(pts["u"][i]),
                                                                fmt(pts["H_mean"][i], 3))
                             for i in trio if i is not None)
        sec.add("- p = %s, A/d = %s: mu = %s" % (fmt(p), fmt(A), pts_text))
    rows = np.flatnonzero(sel)
    w = 1.0 / pts["mu_err"][rows] ** 2
    terms = w * (pts["mu"][rows] - fit["c"] / pts["u"][rows]) ** 2
    risen = np.isin(rows, [trio[1] for _, _, trio in rises])
    if risen.any():
        sec.add("Of the fit's chi^2 = %s (%d points) the %d risen point(s) in it carry %s (%.0f %%)."
                % (fmt(terms.sum()), len(rows), int(risen.sum()), fmt(terms[risen].sum()),
                   100 * terms[risen].sum() / terms.sum()))
    return rises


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
    i, j, z = widest_pair(c, e)
    sec.add("The two pressures farthest apart: c at p = %s and p = %s differ by %s combined errors. Each c's "
            "error is already scaled by sqrt(chi^2/dof) of its own fit, which holds the points' scatter beyond "
            "their error bars; it is used as it is, not widened further."
            % (fmt(per_p[i][0]), fmt(per_p[j][0]), fmt(z, 2)))
    where = "over p = %s" % fmt_list([p for p, _ in per_p])
    if missing:
        where += " (p = %s: cannot tell)" % fmt_list(missing)
    if pval > rules.chi2_p_min:
        return Verdict(AGREES, "consistent within errors %s" % where)
    if rel <= rules.c_rel_tol:
        return Verdict(AGREES, "not within errors (p-value %s) but all within %.0f %% of the mean %s"
                       % (fmt(pval, 2), 100 * rules.c_rel_tol, where))
    return Verdict(DISAGREES, "c differs between pressures beyond errors and by up to %.0f %% %s" % (100 * rel, where))
