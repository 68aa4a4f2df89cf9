"""The phase boundaries a sweep found (/boundaries) in vibroshear.reproduce's report: per
amplitude and pressure, the bracket of the weakening and the superlubric onset with its
status, against eqs. 2 and 3; and whether an onset moves with p: weakening read in Gamma
(eq. 2 puts it at Gamma = 0.1 at every pressure), superlubricity in u (eq. 3:
u = max(10, sqrt(0.2 A p))).

A bracket is an interval of the onset: closed (bracketed, zone, capped: the last point
below and the first above), half-open (none: every point on one side, so the onset lies
beyond the range measured) or missing (open: refinement not finished; no point of known
side). Two pressures' onsets differ when their intervals are disjoint; the onset is one
for every pressure when all intervals share a value.
"""

import math

import numpy as np

from .reproduce_rules import fmt, fmt_list

STATUS_TEXT = {
    "bracketed": "within grid.refine.ratio",
    "zone": "the points between undetermined at run.replicas.max, neighbours within the ratio",
    "capped": "grid.refine.max_points added, still wider than the ratio",
    "none": "every point on one side: the onset lies beyond the range",
    "open": "refinement off or not finished",
}


def onset_interval_of(b, row, boundary):
    """The onset's interval (lo, hi) of row `row` of /boundaries, in Gamma (weakening) or u
    (superlubric): lo 0 or hi inf where the onset lies beyond the range; None when the
    row has no interval (open, or no point of known side)."""
    key = "Gamma" if boundary == "weakening" else "u"
    lo, hi = float(b[key + "_low"][row]), float(b[key + "_high"][row])
    status = str(b["status"][row])
    if status == "open":
        return None
    if status == "none":
        if math.isfinite(lo):
            return (lo, math.inf)   # every point below: the onset lies above the largest
        if math.isfinite(hi):
            return (0.0, hi)        # every point above: below the smallest
        return None
    if math.isfinite(lo) and math.isfinite(hi):
        return (lo, hi)
    return None


def predicted_onset(boundary, p, A, rules):
    """Eq. 2's Gamma (weakening) or eq. 3's u (superlubric) of the onset at (p, A)."""
    if boundary == "weakening":
        return rules.gamma_onset
    return max(rules.u_superlubric, math.sqrt(rules.fit_gamma_min * A * p))


def fmt_onset(interval):
    if interval is None:
        return "—"
    lo, hi = interval
    if math.isinf(hi):
        return "> %s" % fmt(lo)
    if lo <= 0:
        return "< %s" % fmt(hi)
    return "%s – %s" % (fmt(lo), fmt(hi))


def movement(intervals):
    """Whether onsets at several pressures (a dict p -> (lo, hi)) are one: ("one", (lo, hi))
    when every interval shares the values lo..hi; else ("rises" | "falls" | "moves", pairs)
    with the pairs (p_a, p_b) of pressures whose intervals are disjoint, p_a < p_b, and
    whether every such pair has the higher pressure's onset above (rises), below (falls),
    or some of each (moves)."""
    ps = sorted(intervals)
    lo = max(intervals[p][0] for p in ps)
    hi = min(intervals[p][1] for p in ps)
    if lo <= hi:
        return "one", (lo, hi)
    up, down = [], []
    for i, pa in enumerate(ps):
        for pb in ps[i + 1:]:
            (la, ha), (lb, hb) = intervals[pa], intervals[pb]
            if ha < lb:
                up.append((pa, pb))
            elif hb < la:
                down.append((pa, pb))
    if up and not down:
        return "rises", up
    if down and not up:
        return "falls", down
    return "moves", up + down


def movement_text(word, detail, unit):
    if word == "one":
        lo, hi = detail
        where = ("%s %s to %s" % (unit, fmt(lo), fmt(hi)) if math.isfinite(hi) and lo > 0
                 else "%s above %s" % (unit, fmt(lo)) if lo > 0 else "%s below %s" % (unit, fmt(hi)))
        return "one onset fits every pressure: %s" % where
    pairs = ", ".join("p = %s and %s" % (fmt(a), fmt(b)) for a, b in detail)
    return {"rises": "the onset rises with p (%s disjoint)",
            "falls": "the onset falls with p (%s disjoint)",
            "moves": "the onset moves with p, not monotonically (%s disjoint)"}[word] % pairs


def boundaries_section(res, rules):
    """The report's lines on the file's /boundaries."""
    out = ["## The phase boundaries found", ""]
    b = getattr(res, "boundaries", None)
    if b is None or not b.n:
        return out + ["The file has no /boundaries table (written by a vibroshear before it had one); the claims' "
                      "own onset brackets above are read from the points.", ""]
    out += ["What the sweep found (/boundaries, one row per (p, A) and boundary): the first crossing in u from "
            "a point below the boundary to one above it, as `vibroshear sweep` decided each point's side from "
            "its interval (results_schema/README.md, \"/boundaries\"). Weakening is read in Gamma (eq. 2 "
            "predicts its onset at Gamma = %s at every pressure), superlubricity in u (eq. 3: u = max(%s, "
            "sqrt(%s A p))). Status: %s." % (fmt(rules.gamma_onset), fmt(rules.u_superlubric),
                                             fmt(rules.fit_gamma_min),
                                             "; ".join("%s (%s)" % kv for kv in STATUS_TEXT.items())), ""]
    names = [str(x) for x in b["boundary"]]
    p_all, A_all = np.asarray(b["p"], float), np.asarray(b["A"], float)
    counts = {}
    for s in b["status"]:
        counts[str(s)] = counts.get(str(s), 0) + 1
    out += ["%d rows: %s." % (b.n, ", ".join("%d %s" % (counts[k], k) for k in STATUS_TEXT if k in counts)), ""]
    for boundary, unit in (("weakening", "Gamma"), ("superlubric", "u")):
        rows = [r for r in range(b.n) if names[r] == boundary]
        if not rows:
            continue
        out += ["### %s onset" % boundary.capitalize(), "",
                "| A/d | p | u_low – u_high | Gamma_low – Gamma_high | onset in %s | predicted | status | points "
                "(refined) |" % unit, "|---|---|---|---|---|---|---|---|"]
        verdicts = []
        for A in sorted(set(A_all[rows])):
            intervals, unfinished = {}, []
            for r in sorted((r for r in rows if A_all[r] == A), key=lambda r: p_all[r]):
                p = p_all[r]
                interval = onset_interval_of(b, r, boundary)
                pred = predicted_onset(boundary, p, A, rules)
                out.append("| %s | %s | %s | %s | %s | %s | %s | %d (%d) |" % (
                    fmt(A), fmt(p), fmt_onset(_pair(b, "u", r)), fmt_onset(_pair(b, "Gamma", r)),
                    fmt_onset(interval), fmt(pred), b["status"][r], int(b.column("points", 0)[r]),
                    int(b.column("refined", 0)[r])))
                if interval is None:
                    unfinished.append(p)
                else:
                    intervals[p] = interval
            if len(intervals) >= 2:
                word, detail = movement(intervals)
                verdicts.append((A, word, movement_text(word, detail, unit), unfinished))
            else:
                verdicts.append((A, None, "fewer than two pressures with an interval (%s)"
                                 % ("only p = %s" % fmt_list(sorted(intervals)) if intervals else "none has one"),
                                 unfinished))
        out += ["", "Does the %s onset move with p? (intervals disjoint: it moves; all sharing a value: one onset "
                "fits)" % boundary, ""]
        for A, word, text, unfinished in verdicts:
            extra = "; no interval at p = %s" % fmt_list(unfinished) if unfinished else ""
            out.append("- A/d = %s: %s%s" % (fmt(A), text, extra))
        one = sum(1 for v in verdicts if v[1] == "one")
        judged = sum(1 for v in verdicts if v[1] is not None)
        out += ["- In all: at %d of %d amplitudes with two or more intervals, one %s onset fits every pressure."
                % (one, judged, boundary), ""]
    return out


def _pair(b, key, row):
    lo, hi = float(b[key + "_low"][row]), float(b[key + "_high"][row])
    if not (math.isfinite(lo) or math.isfinite(hi)):
        return None
    return (lo if math.isfinite(lo) else 0.0, hi if math.isfinite(hi) else math.inf)
