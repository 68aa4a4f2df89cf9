"""The rules of vibroshear.reproduce and the words of its verdicts: every threshold of the
report (Rules, each a command-line option), the three verdicts (agrees, disagrees, cannot
tell) and how one is reached from a value in a band, an onset bracket against a claimed
value, or the verdicts of several series; numbers as the report writes them; a claim's
section of the report (Section).
"""

import dataclasses

import numpy as np

from . import results as vr  # the one reader of results files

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
    mu0_claim: float = rule(0.2, "mu0 (f = 0) the study takes for eps at p >> 5 (p >= eps_p_min)")
    mu0_band: float = rule(0.05, "'about 0.2': mu0 +- sigmas err inside mu0_claim +- mu0_band")
    floor_gamma: float = rule(0.01, "sigma_H/H_bar's floor at rest: the runs of a pressure at f = 0 or with Gamma below this (effectively unvibrated), their median and 1.4826 MAD")
    floor_min_runs: int = rule(3, "least runs for that floor; with fewer the f = 0 point's value and error")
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
    eps_p_min: float = rule(50.0, "'p >> 5': the pressures at or above this (claims 1 and 6)")
    phase_amplitude: float = rule(1.0, "the study's amplitude A/d: of its Figs. 2a-c, 3b, 4 and 5, and of claims 2, 3 and 7's verdicts")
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
# Verdicts from values, brackets and series
# ----------------------------------------------------------------------------------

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
# A claim's section of the report
# ----------------------------------------------------------------------------------

CLAIM_MODULES = {1: "reproduce_friction", 2: "reproduce_gap", 3: "reproduce_friction", 4: "reproduce_friction",
                 5: "reproduce_phases", 6: "reproduce_phases", 7: "reproduce_phases"}


class Section:
    """One claim of the report: what the study says, the rule, what was measured
    (markdown lines), the verdict."""

    def __init__(self, number, title, claim, rule_text, numbers=""):
        self.number, self.title, self.claim, self.rule = number, title, claim, rule_text
        self.numbers = numbers  # what the section's numbers are
        self.lines = []
        self.verdict = Verdict(CANNOT, "not checked")
        self.parts = []  # (label, Verdict) of the claim's parts, when it has several
        self.short = ""

    def verdict_cell(self):
        """The verdict with its parts' words, for the report's summary."""
        text = "**%s**" % self.verdict.word
        if self.parts:
            text += " (%s)" % "; ".join("%s: %s" % (label, v.word) for label, v in self.parts)
        return text

    def add(self, *lines):
        self.lines.extend(lines)

    def markdown(self):
        out = ["## %d. %s" % (self.number, self.title), "",
               "- **Claim** (the study): %s" % self.claim,
               "- **Rule**: %s" % self.rule,
               "- **Verdict**: %s" % self.verdict]
        out += ["  - %s: %s" % (label, v) for label, v in self.parts]
        if self.numbers:
            out.append("- **Numbers**: %s" % self.numbers)
        out += ["- **Regenerate**: the command at the top of this report (vibroshear.reproduce, the claim's "
                "function in %s)" % CLAIM_MODULES.get(self.number, "vibroshear.reproduce"), ""]
        return "\n".join(out + self.lines + [""])
