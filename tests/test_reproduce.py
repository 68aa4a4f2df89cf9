"""Tests of vibroshear.reproduce (the study's claims against a results file).

Builds synthetic results files whose truth is known (the study's picture, or a picture
changed where a claim should then fail), runs the claim checks on them and the command
line as a user would; the helpers (onsets, intervals, the dip test, chi^2) on
constructed inputs; and a real tiny sweep (tests/tiny_sweep.py) through the whole tool.

    PYTHONPATH=tools /usr/bin/python3 tests/test_reproduce.py [-v] [TestCase[.test]]
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import h5py

import tiny_sweep
import vibroshear
import vibroshear.plot
import vibroshear.reproduce as rp

HERE = os.path.dirname(os.path.abspath(__file__))
REPRODUCE = "vibroshear.reproduce"
PYTHON = sys.executable

PHASE_ENUM = {"none": -1, "no_weakening": 0, "weakening": 1, "superlubric": 2, "undetermined": 3}
STATUS_ENUM = {"ok": 0, "drifting": 1, "failed": 2}
STUDY_P = [1.0, 5.0, 10.0, 50.0, 100.0]
FREQS = list(np.logspace(-2, 1, 16))
BINS = 60
SAMPLES = 6000
AREA = 20 * 12 * math.sqrt(3) / 2




# ----------------------------------------------------------------------------------
# The study's picture, with knobs to break it
# ----------------------------------------------------------------------------------

class Picture:
    """The truth of a synthetic sweep: mu0 = mu0 (+ slope log10 p); mu = mu0 below
    Gamma = gamma_weak, mu = max(mu_min, min(mu0, c/u)) above 2 gamma_weak (a log blend
    between), mu = floor above u = u_sl; sigma_H/H_bar flat at s0 below gamma_rise0, up to s_peak
    at gamma_peak, a drop to s_low after it, growing again above Gamma = 10, where the
    H distribution has two modes (when bimodal)."""

    def __init__(self, **kw):
        self.mu0, self.mu0_slope, self.c = 0.2, 0.0, 0.1
        self.gamma_weak, self.u_sl, self.floor = 0.1, 10.0, 0.003
        self.s0, self.gamma_rise0, self.gamma_peak, self.s_peak, self.s_low = 0.002, 0.1, 1.5, 0.05, 0.005
        self.mu_min = 0.0
        self.bimodal = True
        self.rel_err = 0.02
        self.__dict__.update(kw)

    def mu0_at(self, p):
        return self.mu0 + self.mu0_slope * math.log10(p)

    def mu(self, p, f, A):
        mu0 = self.mu0_at(p)
        if f == 0:
            return mu0
        u, g = 2 * math.pi * f * A, A * (2 * math.pi * f) ** 2 / p
        if u > self.u_sl:
            return self.floor
        if g < self.gamma_weak:
            return mu0
        high = max(self.mu_min, min(mu0, self.c / u))
        if g >= 2 * self.gamma_weak:
            return high
        w = math.log(g / self.gamma_weak) / math.log(2.0)
        return math.exp((1 - w) * math.log(mu0) + w * math.log(high))

    def sigma(self, p, f, A):
        g = A * (2 * math.pi * f) ** 2 / p if f > 0 else 0.0
        if g < self.gamma_rise0:
            return self.s0
        if g <= self.gamma_peak:
            w = math.log(g / self.gamma_rise0) / math.log(self.gamma_peak / self.gamma_rise0)
            return self.s0 * (self.s_peak / self.s0) ** w
        if g <= 10:
            return self.s_low
        return self.s_low * (g / 10) ** 0.5


def classify(mu, err, mu0, mu0_err):
    """The file's phase rule (analysis defaults: 0.01, 0.9, 2 sigma) on a 95 % interval."""
    if mu + 1.96 * err < 0.01:
        return PHASE_ENUM["superlubric"]
    if mu - 1.96 * err < 0.01:
        return PHASE_ENUM["undetermined"]
    r = mu / mu0
    sr = r * math.hypot(err / mu, mu0_err / mu0)
    if r + 2 * sr < 0.9:
        return PHASE_ENUM["weakening"]
    if r - 2 * sr >= 0.9:
        return PHASE_ENUM["no_weakening"]
    return PHASE_ENUM["undetermined"]


def predicted(p, f, A):
    if f == 0:
        return 0
    g, u = A * (2 * math.pi * f) ** 2 / p, 2 * math.pi * f * A
    if g < 0.1:
        return 0
    return 2 if u > max(10.0, math.sqrt(0.2 * A * p)) else 1


def penalty(mu, mu0, p, f, A):
    w = 2 * math.pi * f
    return mu / mu0 + (1 / mu0) * (1 / (24 * math.sqrt(3))) * w ** 3 / p * A ** 2 + (2 / (mu0 * math.pi)) * w * A - 1


def h_histogram(rng, H, sd, two):
    if two:
        h = np.concatenate([rng.normal(H - 1.3 * sd, 0.45 * sd, SAMPLES // 2),
                            rng.normal(H + 1.3 * sd, 0.45 * sd, SAMPLES // 2)])
    else:
        h = rng.normal(H, max(sd, 1e-4), SAMPLES)
    lo, hi = h.min(), h.max()
    return np.histogram(h, bins=BINS, range=(lo, hi))[0], lo, hi


def write_file(path, picture=None, pressures=STUDY_P, amplitudes=(0.1, 1.0), freqs=FREQS,
               failed=(), missing_reference=(), seed=5):
    """A results file (one replica per point, /points and /jobs) of `picture` on the grid;
    points in `failed` ((p, f, A) tuples) have no finished replica; pressures in
    `missing_reference` lack their f = 0 point. Returns the rows written as dicts."""
    pic = picture or Picture()
    rng = np.random.default_rng(seed)
    rows = []
    for p in pressures:
        if p not in missing_reference:
            rows.append(dict(p=p, f=0.0, A=0.0))
        for f in freqs:
            for A in amplitudes:
                rows.append(dict(p=p, f=float(f), A=A))
    n = len(rows)
    col = {k: np.full(n, np.nan) for k in (
        "p", "f", "A", "u", "Gamma", "mu", "mu_err", "mu_ci_low", "mu_ci_high", "mu0", "mu0_err",
        "mu_over_mu0", "mu_over_mu0_err", "H_mean", "H_err", "sigma_H_over_H", "sigma_H_over_H_err",
        "energy_penalty", "H_hist_lo", "H_hist_hi")}
    phase, ppred, status = (np.zeros(n, dtype=np.int8) for _ in range(3))
    reference = np.zeros(n, dtype=np.int8)
    hist = np.zeros((n, BINS), dtype=np.int64)
    mu0s = {p: (pic.mu0_at(p), pic.rel_err * pic.mu0_at(p)) for p in pressures}
    for i, r in enumerate(rows):
        p, f, A = r["p"], r["f"], r["A"]
        col["p"][i], col["f"][i], col["A"][i] = p, f, A
        col["u"][i], col["Gamma"][i] = 2 * math.pi * f * A, A * (2 * math.pi * f) ** 2 / p
        reference[i] = f == 0
        ppred[i] = predicted(p, f, A)
        if (p, f, A) in failed:
            status[i], phase[i] = STATUS_ENUM["failed"], PHASE_ENUM["none"]
            continue
        mu = pic.mu(p, f, A)
        err = pic.rel_err * mu
        mu0, mu0_err = mu0s[p]
        col["mu"][i], col["mu_err"][i] = mu, err
        col["mu_ci_low"][i], col["mu_ci_high"][i] = mu - 1.96 * err, mu + 1.96 * err
        if p not in missing_reference:
            col["mu0"][i], col["mu0_err"][i] = mu0, mu0_err
            col["mu_over_mu0"][i] = mu / mu0
            col["mu_over_mu0_err"][i] = mu / mu0 * math.hypot(err / mu, mu0_err / mu0)
            col["energy_penalty"][i] = penalty(mu, mu0, p, f, A)
            phase[i] = PHASE_ENUM["no_weakening"] if f == 0 else classify(mu, err, mu0, mu0_err)
        else:
            phase[i] = PHASE_ENUM["superlubric"] if mu + 1.96 * err < 0.01 else PHASE_ENUM["undetermined"]
        s = pic.sigma(p, f, A)
        H = 15.0
        col["H_mean"][i], col["H_err"][i] = H, 0.01
        col["sigma_H_over_H"][i], col["sigma_H_over_H_err"][i] = s, 0.03 * s
        two = pic.bimodal and col["Gamma"][i] > 10
        hist[i], col["H_hist_lo"][i], col["H_hist_hi"][i] = h_histogram(rng, H, s * H, two)
    finished = status != STATUS_ENUM["failed"]
    config = {"grid": {"pressure": list(pressures), "frequency": list(freqs), "amplitude": list(amplitudes)},
              "analysis": {"superlubric_mu": 0.01, "weakening_ratio": 0.9, "weakening_sigmas": 2.0,
                           "fit_gamma_min": 0.2}, "run": {"replicas": 1}}
    pe = h5py.enum_dtype(PHASE_ENUM, basetype="i1")
    se = h5py.enum_dtype(STATUS_ENUM, basetype="i1")
    with h5py.File(path, "w") as h5:
        h5.attrs["program"] = "vibroshear"
        h5.attrs["version"] = "test"
        h5.attrs["config"] = json.dumps(config)
        h5.attrs["layout_version"] = np.int64(1)
        for name in ("jobs", "points"):
            g = h5.create_group(name)
            for k, v in col.items():
                if name == "points" and k.startswith("H_hist"):
                    continue
                g.create_dataset(k, data=v)
            g.create_dataset("reference", data=reference)
            g.create_dataset("phase", data=phase, dtype=pe)
            g.create_dataset("phase_predicted", data=ppred, dtype=pe)
            g.create_dataset("status", data=status, dtype=se)
        g = h5["jobs"]
        g.create_dataset("point", data=np.arange(n, dtype=np.int64))
        g.create_dataset("replica", data=np.zeros(n, dtype=np.int64))
        g.create_dataset("H_histogram", data=hist)
        g = h5["points"]
        g.create_dataset("n_replicas", data=np.ones(n, dtype=np.int64))
        g.create_dataset("n_finished", data=finished.astype(np.int64))
    return rows


def points(path):
    return rp.load_points(path)


def run(*args):
    return subprocess.run([PYTHON, "-m", REPRODUCE, *args], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, MPLBACKEND="Agg"))


class TempDir:
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    @classmethod
    def file(cls, name, **kw):
        path = os.path.join(cls.tmp.name, name + ".h5")
        write_file(path, **kw)
        return path


# ----------------------------------------------------------------------------------
# Helpers on constructed inputs
# ----------------------------------------------------------------------------------

class HelpersTest(unittest.TestCase):
    P, B, U = rp.PAST, rp.BEFORE, rp.UNSURE

    def test_onset_interval(self):
        x = [0.01, 0.03, 0.1, 0.3, 1.0, 3.0]
        P, B, U = self.P, self.B, self.U
        self.assertEqual(rp.onset_interval(x, [B, B, B, P, P, P], 2), (0.1, 0.3))
        # A lone point past the threshold that the next one contradicts is no onset.
        self.assertEqual(rp.onset_interval(x, [B, P, B, B, P, P], 2), (0.3, 1.0))
        # Undetermined points widen the bracket back to the last point before.
        self.assertEqual(rp.onset_interval(x, [B, U, U, P, P, P], 2), (0.01, 0.3))
        # Everything past already: below the grid; nothing past: beyond it.
        self.assertEqual(rp.onset_interval(x, [P] * 6, 2), (0.0, 0.01))
        lo, hi = rp.onset_interval(x, [B] * 6, 2)
        self.assertEqual(lo, 3.0)
        self.assertTrue(math.isinf(hi))
        # persist None: every later point must agree (the superlubric tail).
        self.assertEqual(rp.onset_interval(x, [B, P, P, B, P, P], None), (0.3, 1.0))

    def test_interval_verdict(self):
        v = rp.interval_verdict
        self.assertEqual(v(0.04, 0.1, 0.1, 3).word, rp.AGREES)
        self.assertEqual(v(1.0, 2.5, 0.1, 3).word, rp.DISAGREES)
        self.assertEqual(v(0.0, 0.001, 0.1, 3).word, rp.DISAGREES)   # onset already below the window
        self.assertEqual(v(0.0, 0.1, 0.1, 3).word, rp.CANNOT)        # below the grid, which starts in the window
        self.assertEqual(v(0.05, float("inf"), 0.1, 3).word, rp.CANNOT)
        self.assertEqual(v(0.5, float("inf"), 0.1, 3).word, rp.DISAGREES)
        self.assertEqual(v(0.005, 0.2, 0.1, 3).word, rp.CANNOT)       # bracket wider than 3^2

    def test_band_verdict(self):
        self.assertEqual(rp.band_verdict(0.21, 0.01, 0.15, 0.25, 2, "x").word, rp.AGREES)
        self.assertEqual(rp.band_verdict(0.30, 0.01, 0.15, 0.25, 2, "x").word, rp.DISAGREES)
        self.assertEqual(rp.band_verdict(0.24, 0.02, 0.15, 0.25, 2, "x").word, rp.CANNOT)

    def test_chi2_survival(self):
        for chi2, dof in ((3.841459, 1), (5.991465, 2), (18.307038, 10), (124.342113, 100)):
            self.assertAlmostEqual(rp.chi2_sf(chi2, dof), 0.05, places=5)
        self.assertAlmostEqual(rp.chi2_sf(2.0, 2), math.exp(-1.0), places=10)

    def test_fit_c_over_u(self):
        u = np.geomspace(0.5, 9, 12)
        fit = rp.fit_c_over_u(u, 0.1 / u, 0.002 / u)
        self.assertAlmostEqual(fit["c"], 0.1, places=12)
        self.assertLess(fit["rms_log"], 1e-12)
        fit = rp.fit_c_over_u(u, 0.2 / u * (1 + 0.1 * (-1) ** np.arange(12)), 0.002 / u)
        self.assertAlmostEqual(fit["c"], 0.2, delta=0.01)
        self.assertAlmostEqual(fit["rms_log"], 0.1, delta=0.01)
        self.assertGreater(fit["chi2_dof"], 10)

    def test_tally(self):
        rules = rp.Rules()
        ok, no, un = rp.Verdict(rp.AGREES), rp.Verdict(rp.DISAGREES), rp.Verdict(rp.CANNOT, "why")
        self.assertEqual(rp.tally([ok, ok, ok, no, un], rules).word, rp.AGREES)
        self.assertEqual(rp.tally([ok, no, un], rules).word, rp.DISAGREES)
        self.assertEqual(rp.tally([un, un], rules).word, rp.CANNOT)

    def test_fmt_pm(self):
        self.assertEqual(rp.fmt_pm(0.1034567, 0.00123), "0.1035 ± 0.0012")
        self.assertEqual(rp.fmt_pm(49.6, 3.2), "49.6 ± 3.2")
        self.assertEqual(rp.fmt_pm(float("nan"), 1), "n/a")


class BimodalityTest(unittest.TestCase):
    rules = rp.Rules()

    def counts(self, samples, bins=BINS):
        return np.histogram(samples, bins=bins)[0]

    def test_two_modes_found(self):
        rng = np.random.default_rng(1)
        h = np.concatenate([rng.normal(14, 0.4, 3000), rng.normal(17, 0.4, 3000)])
        found, detail = rp.bimodality(self.counts(h), self.rules)
        self.assertTrue(found)
        self.assertLess(detail["dip"], 0.5 * detail["small"])
        # Unequal modes (a quarter of the samples in one) still count.
        h = np.concatenate([rng.normal(14, 0.4, 4500), rng.normal(17, 0.4, 1500)])
        self.assertTrue(rp.bimodality(self.counts(h), self.rules)[0])

    def test_one_mode_not(self):
        rng = np.random.default_rng(2)
        for seed in range(20):
            h = np.random.default_rng(seed).normal(15, 1.0, 6000)
            self.assertFalse(rp.bimodality(self.counts(h), self.rules)[0], "seed %d" % seed)
        self.assertFalse(rp.bimodality(self.counts(rng.uniform(10, 20, 6000)), self.rules)[0])
        self.assertFalse(rp.bimodality(self.counts(rng.gamma(2.0, 1.0, 6000)), self.rules)[0])

    def test_small_blip_in_a_tail_is_not_a_mode(self):
        rng = np.random.default_rng(3)
        h = np.concatenate([rng.normal(15, 0.5, 5900), rng.normal(19, 0.1, 100)])  # 1.7 % of samples
        self.assertFalse(rp.bimodality(self.counts(h), self.rules)[0])

    def test_overlapping_modes_are_one(self):
        rng = np.random.default_rng(4)
        h = np.concatenate([rng.normal(15, 1.0, 3000), rng.normal(16, 1.0, 3000)])  # no dip
        self.assertFalse(rp.bimodality(self.counts(h), self.rules)[0])

    def test_sarle_coefficient(self):
        rng = np.random.default_rng(5)
        for data, above in ((np.concatenate([rng.normal(14, 0.4, 3000), rng.normal(17, 0.4, 3000)]), True),
                            (rng.normal(15, 1.0, 6000), False)):
            counts, edges = np.histogram(data, bins=BINS)
            bc = rp.sarle_coefficient(counts, 0.5 * (edges[1:] + edges[:-1]))
            self.assertEqual(bc > 5 / 9, above, bc)

    def test_empty_histogram(self):
        self.assertFalse(rp.bimodality(np.zeros(BINS), self.rules)[0])


# ----------------------------------------------------------------------------------
# Claims on synthetic files
# ----------------------------------------------------------------------------------

def verdicts(path, rules=None):
    pts = points(path)
    rules = rules or rp.Rules()
    return {s.number: s for s in (claim(pts, rules) for claim in rp.CLAIMS)}


class StudyPictureTest(TempDir, unittest.TestCase):
    """A file that follows the study's picture on its five pressures: every claim agrees."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.path = cls.file("study")
        cls.sec = verdicts(cls.path)

    def test_every_claim_agrees(self):
        for number, sec in self.sec.items():
            self.assertEqual(sec.verdict.word, rp.AGREES, "claim %d: %s\n%s" % (number, sec.verdict, sec.markdown()))

    def test_mu0_rows(self):
        text = self.sec[1].markdown()
        # H_bar = 15 d everywhere: I = 1 / (H_bar sqrt(p)).
        self.assertIn("| 50 | 0.2000 ± 0.0040 | 1 | 15 | 0.0094 |", text)
        self.assertIn("| 100 | 0.2000 ± 0.0040 | 1 | 15 | 0.0067 |", text)
        self.assertIn("d mu0 / d log10 p = 0.0000 ±", text)
        self.assertIn("mu0 = 0.2, 0.2, 0.2, 0.2, 0.2 at I = 0.067, 0.03, 0.021, 0.0094, 0.0067 (p = 1, 5, 10, 50, 100)", text)

    def test_sigma_parts_and_numbers(self):
        text = self.sec[2].markdown()
        for part in ("onset near Gamma = 0.1 | **agrees**", "peak near Gamma = 1.5 | **agrees**",
                     "abrupt fall after the peak | **agrees**", "rise above Gamma = 10 | **agrees**",
                     "bimodal H above Gamma = 10 | **agrees**"):
            self.assertIn(part, text)
        self.assertIn("at or below it", text)
        # Above Gamma = 10 every histogram is bimodal in the truth, none below.
        pts = points(self.path)
        tests = rp.histogram_tests(pts, rp.Rules())
        self.assertTrue(all(t[2] == (t[1] > 10) for t in tests))

    def test_fit(self):
        pts = points(self.path)
        sel = rp.fit_selection(pts, rp.Rules())
        fit = rp.fit_c_over_u(pts["u"][sel], pts["mu"][sel], pts["mu_err"][sel])
        self.assertLess(abs(fit["c"] - 0.1), 2 * fit["err"] + 1e-12)
        self.assertIn("the same c at every pressure | **agrees**: consistent within errors", self.sec[4].markdown())

    def test_superlubric_counts(self):
        self.assertIn("0 + 0 points misclassified", str(self.sec[5].verdict))

    def test_energy_penalty_at_the_limit(self):
        pts = points(self.path)
        limit = [row for p, A, lo, hi, up, row in rp.superlubric_onsets(pts, rp.Rules())
                 if row is not None and p >= 50]
        self.assertTrue(limit)
        for row in limit:
            want = penalty(pts["mu"][row], pts["mu0"][row], pts["p"][row], pts["f"][row], pts["A"][row])
            self.assertAlmostEqual(pts["energy_penalty"][row], want, places=10)
        self.assertIn("median eps at the limit", str(self.sec[6].verdict))

    def test_phase_diagram_counts(self):
        pts = points(self.path)
        at1 = ~pts.reference & (pts["A"] == 1.0)
        det = at1 & (pts.phase >= 0) & (pts.phase <= 2)
        same = det & (pts.phase == pts.phase_predicted)
        self.assertLess(same.sum(), det.sum())   # the truth has mu = mu0 where 0.1/u > mu0
        self.assertIn("Agreement: %d of %d determined points" % (same.sum(), det.sum()), self.sec[7].markdown())
        wrong = np.flatnonzero(det & ~same)
        listed = self.sec[7].markdown().split("differs from the predicted one:")[1]
        self.assertEqual(listed.count("\n- "), len(wrong))


class BrokenPictureTest(TempDir, unittest.TestCase):
    """The study's picture changed in one place: that claim, and only it, disagrees."""

    def claim_word(self, number, **picture):
        return verdicts(self.file("broken_%d" % number, picture=Picture(**picture)))[number].verdict.word

    def test_mu0_of_0_3_disagrees(self):
        self.assertEqual(self.claim_word(1, mu0=0.3), rp.DISAGREES)

    def test_c_of_0_2_disagrees(self):
        sec = verdicts(self.file("c02", picture=Picture(c=0.2)))[4]
        self.assertEqual(sec.verdict.word, rp.DISAGREES)
        self.assertIn("| c = 0.1 | **disagrees**", sec.markdown())

    def test_weakening_from_gamma_1_disagrees(self):
        self.assertEqual(self.claim_word(3, gamma_weak=1.5), rp.DISAGREES)

    def test_no_drop_after_the_peak_disagrees(self):
        sec = verdicts(self.file("nodrop", picture=Picture(s_low=0.06)))[2]
        self.assertEqual(sec.verdict.word, rp.DISAGREES)
        self.assertIn("abrupt fall after the peak | **disagrees**", sec.markdown())

    def test_unimodal_histograms_disagree(self):
        sec = verdicts(self.file("unimodal", picture=Picture(bimodal=False)))[2]
        self.assertIn("bimodal H above Gamma = 10 | **disagrees**", sec.markdown())

    def test_late_superlubricity_disagrees(self):
        # mu stays at 0.02 up to u = 50, then drops: superlubric five times later than predicted.
        sec = verdicts(self.file("late", picture=Picture(u_sl=50.0, mu_min=0.02)))[5]
        self.assertEqual(sec.verdict.word, rp.DISAGREES)

    def test_energy_penalty_claim_far_off_disagrees(self):
        path = self.file("eps")
        self.assertEqual(verdicts(path)[6].verdict.word, rp.AGREES)
        self.assertEqual(verdicts(path, rp.Rules(eps_claim=500.0))[6].verdict.word, rp.DISAGREES)

    def test_late_weakening_breaks_the_phase_diagram(self):
        sec = verdicts(self.file("late_weak", picture=Picture(gamma_weak=10.0)))[7]
        self.assertEqual(sec.verdict.word, rp.DISAGREES)
        self.assertIn("measured no weakening, predicted weakening", sec.markdown())

    def test_pressure_dependent_c_disagrees(self):
        # c = 0.1 at p = 1 growing to 0.2 at p = 100: the per-pressure c differ.
        path = os.path.join(self.tmp.name, "cp.h5")
        write_file(path, pressures=[1.0], seed=1)
        rows = []
        for i, p in enumerate(STUDY_P):
            part = os.path.join(self.tmp.name, "cp%d.h5" % i)
            write_file(part, picture=Picture(c=0.1 * (1 + math.log10(p) / 2)), pressures=[p])
            rows.append(points(part))
        per_p = []
        for pts in rows:
            sel = rp.fit_selection(pts, rp.Rules())
            per_p.append((pts.pressures()[0], rp.fit_c_over_u(pts["u"][sel], pts["mu"][sel], pts["mu_err"][sel])))
        sec = rp.Section(0, "", "", "")
        self.assertEqual(rp.independence_verdict(per_p, rp.Rules(), sec).word, rp.DISAGREES)
        self.assertEqual(rp.independence_verdict(per_p[:1], rp.Rules(), sec).word, rp.CANNOT)


class PartialGridTest(TempDir, unittest.TestCase):
    """Only p = 1 (the sweep's first stage), failed points, a pressure without its
    reference: no crash, and 'cannot tell' where the data cannot decide."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.p1 = cls.file("p1", pressures=[1.0])
        cls.sec = verdicts(cls.p1)

    def test_pressure_independence_cannot_tell(self):
        text = self.sec[4].markdown()
        self.assertIn("the same c at every pressure | **cannot tell**: needs c at two pressures or more; has p = 1", text)
        self.assertEqual(self.sec[4].verdict.word, rp.CANNOT)  # c itself agrees, independence cannot tell

    def test_high_pressure_energy_cannot_tell(self):
        self.assertEqual(self.sec[6].verdict.word, rp.CANNOT)
        self.assertIn("needs finished points at p >= 50", self.sec[6].verdict.why)

    def test_mu0_trend_cannot_tell_and_missing_named(self):
        text = self.sec[1].markdown()
        self.assertIn("Trend: cannot tell (needs the reference point at two pressures or more; has p = 1)", text)
        self.assertIn("cannot tell at p = 5, 10, 50, 100", str(self.sec[1].verdict))
        self.assertEqual(self.sec[1].verdict.word, rp.AGREES)

    def test_failed_points_and_missing_reference(self):
        failed = {(1.0, float(FREQS[5]), 1.0), (5.0, float(FREQS[9]), 0.1), (5.0, 0.0, 0.0)}
        path = self.file("holes", pressures=[1.0, 5.0, 10.0], failed=failed, missing_reference=(10.0,))
        sec = verdicts(path)
        self.assertIn("| 5 | — | — | — | — | **cannot tell** (no finished f = 0 point) |", sec[1].markdown())
        self.assertIn("| 10 | — | — | — | — | **cannot tell**", sec[1].markdown())
        # Pressures in the file whose reference failed or is missing are named too.
        self.assertIn("cannot tell at p = 5, 10, 50, 100 (no finished reference point)", str(sec[1].verdict))
        self.assertIn("none (no replica finished) | 0 | 1 | 0 |", sec[7].markdown())
        proc = run(path, "--out", os.path.join(self.tmp.name, "holes_figs"), "--dpi", "60")
        self.assertEqual(proc.returncode, 0, proc.stderr)

    def test_empty_pressure_stage(self):
        """A file whose every point failed: the report says cannot tell throughout."""
        grid = [(1.0, 0.0, 0.0)] + [(1.0, float(f), A) for f in FREQS for A in (0.1, 1.0)]
        path = self.file("allfailed", pressures=[1.0], failed=set(grid))
        sec = verdicts(path)
        for number in range(1, 8):
            self.assertEqual(sec[number].verdict.word, rp.CANNOT, "claim %d: %s" % (number, sec[number].verdict))
        proc = run(path, "--out", os.path.join(self.tmp.name, "allfailed_figs"), "--dpi", "60")
        self.assertEqual(proc.returncode, 0, proc.stderr)


class StagesTest(TempDir, unittest.TestCase):
    """The study's grid run as several sweeps (one per pressure, as results/paper/ does):
    the joined files give the verdicts of one file of the whole grid, and files that
    cannot be one grid are refused with the reason."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.whole = cls.file("whole")
        cls.stages = [cls.file("stage_p%g" % p, pressures=[p]) for p in STUDY_P]

    def test_joined_stages_judge_as_the_whole_grid(self):
        whole = verdicts(self.whole)
        joined = verdicts(self.stages)
        for number in whole:
            self.assertEqual(joined[number].verdict.word, whole[number].verdict.word, "claim %d" % number)
            if number != 2:  # claim 2 reads the histograms, drawn from each file's own random numbers
                self.assertEqual(joined[number].markdown(), whole[number].markdown(), "claim %d" % number)

    def test_joined_tables_keep_replicas_with_their_points(self):
        vr = vibroshear

        res = vr.load_many(self.stages)
        self.assertEqual(res.points.n, vr.load(self.whole).points.n)
        self.assertEqual(res.sources, self.stages)
        for row in range(res.points.n):
            jobs = res.replicas_of(row)
            self.assertEqual(len(jobs), 1)
            for k in ("p", "f", "A"):
                self.assertEqual(res.jobs[k][jobs[0]], res.points[k][row])
        self.assertEqual(res.hist.shape, (res.jobs.n, BINS))
        self.assertEqual(res.summary, {})

    def test_the_fit_line_is_the_claims_fit(self):
        pts = rp.load_points(self.stages)
        sel = rp.fit_selection(pts, rp.Rules())
        fit = rp.fit_c_over_u(pts["u"][sel], pts["mu"][sel], pts["mu_err"][sel])
        self.assertEqual((pts.fit_c, pts.fit_c_err), (fit["c"], fit["err"]))

    def test_the_same_point_with_other_numbers_refused(self):
        other = self.file("other_p1", pressures=[1.0], picture=Picture(mu0=0.25))
        proc = run(self.stages[0], other, "--no-figures")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("both hold the state point p = 1, f = 0, A = 0, with different mu", proc.stderr)
        self.assertIn(self.stages[0], proc.stderr)
        self.assertIn(other, proc.stderr)

    def test_the_same_point_with_the_same_numbers_kept_once(self):
        """A pressure's reference run in two parts: identical rows, kept once."""
        vr = vibroshear

        joined = vr.load_many([self.stages[0], self.whole])  # p = 1 rows identical (same picture, same draws)
        whole = vr.load(self.whole)
        self.assertEqual(joined.points.n, whole.points.n)
        self.assertEqual(joined.jobs.n, whole.jobs.n)
        self.assertEqual(sorted(zip(joined.points["p"], joined.points["f"], joined.points["A"])),
                         sorted(zip(whole.points["p"], whole.points["f"], whole.points["A"])))
        for row in range(joined.points.n):
            (job,) = joined.replicas_of(row)
            self.assertEqual(joined.jobs["mu"][job], joined.points["mu"][row])
            self.assertEqual(joined.points["first_job"][row], job)

    def test_different_settings_refused_naming_the_key(self):
        import h5py

        path = self.file("other_scene", pressures=[5.0])
        with h5py.File(path, "a") as h5:
            config = json.loads(h5.attrs["config"])
            config["scene"] = {"particles": 800}
            h5.attrs["config"] = json.dumps(config)
        proc = run(self.stages[0], path, "--no-figures")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("sweeps of different settings cannot be joined: scene (null vs {\"particles\": 800}) differs",
                      proc.stderr)

    def test_points_at_other_settings_are_other_points(self):
        """Two rows of one (p, f, A) at different settings (a setting axis) are two points."""
        import h5py
        vr = vibroshear

        path = self.file("two_settings", pressures=[5.0])
        with h5py.File(path, "a") as h5:
            n = len(h5["points"]["p"])
            for group in ("points", "jobs"):
                h5[group].create_dataset("dt_fraction", data=np.full(n, 0.05))
        other = os.path.join(self.tmp.name, "two_settings_b.h5")
        write_file(other, pressures=[5.0])
        with h5py.File(other, "a") as h5:
            n = len(h5["points"]["p"])
            for group in ("points", "jobs"):
                h5[group].create_dataset("dt_fraction", data=np.full(n, 0.02))
        joined = vr.load_many([path, other])
        self.assertEqual(joined.points.n, 2 * n)

    def test_replicas_may_differ(self):
        import h5py
        vr = vibroshear

        path = self.file("more_replicas", pressures=[5.0])
        with h5py.File(path, "a") as h5:
            config = json.loads(h5.attrs["config"])
            config["run"]["replicas"] = 3
            h5.attrs["config"] = json.dumps(config)
        self.assertEqual(vr.load_many([self.stages[0], path]).points.n, 2 * (1 + 2 * len(FREQS)))

    def test_command_line_names_every_file(self):
        proc = run(*self.stages, "--no-figures")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for path in self.stages:
            self.assertIn("- File: `%s`" % path, proc.stdout)
        self.assertIn("The files' configs plan p = 1, 5, 10, 50, 100", proc.stdout)
        self.assertNotIn("Partial grid", proc.stdout)


class CommandLineTest(TempDir, unittest.TestCase):
    """The tool as a user runs it: the report, the figures, the rules, the errors."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.path = cls.file("cli", pressures=[1.0, 10.0, 100.0])
        cls.out = os.path.join(cls.tmp.name, "figs")
        cls.report = os.path.join(cls.tmp.name, "report.md")
        cls.proc = run(cls.path, "--out", cls.out, "--report", cls.report, "--pdf", "--dpi", "80")

    def test_report_holds_every_claim_and_the_rules(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        with open(self.report) as fh:
            text = fh.read()
        for k in range(1, 8):
            self.assertIn("\n## %d. " % k, text)
        self.assertIn("## Rules", text)
        for f in rp.dataclasses.fields(rp.Rules):
            self.assertIn("| `%s` |" % f.name, text)
        self.assertIn("the study's p = 5, 50 missing", text)
        self.assertIn("Fig. 3b", text)

    def test_figures_written(self):
        import matplotlib.image as mpimg

        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        for name in rp.FIGURES:
            png = os.path.join(self.out, name + ".png")
            self.assertTrue(os.path.isfile(png), png)
            self.assertGreater(os.path.getsize(png), 10000, png)
            img = mpimg.imread(png)
            self.assertGreater(float(img[..., :3].std()), 0.02, png)
            with open(os.path.join(self.out, name + ".pdf"), "rb") as fh:
                self.assertEqual(fh.read(4), b"%PDF")
            self.assertIn(png, self.proc.stderr)

    def test_a_rule_from_the_command_line(self):
        # mu0 = 0.2 exactly: a band of 0.001 around 0.25 makes it disagree.
        proc = run(self.path, "--no-figures", "--mu0-claim", "0.25", "--mu0-band", "0.001")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("| 1. Friction at rest mu0 and its dependence on p | **disagrees** |", proc.stdout)
        self.assertIn("| `mu0_claim` | 0.25 |", proc.stdout)
        proc = run(self.path, "--no-figures")
        self.assertIn("| 1. Friction at rest mu0 and its dependence on p | **agrees** |", proc.stdout)

    def test_missing_file_named(self):
        missing = os.path.join(self.tmp.name, "nope.h5")
        proc = run(missing, "--no-figures")
        self.assertEqual(proc.returncode, 2)
        self.assertIn(missing, proc.stderr)
        self.assertIn("no such file", proc.stderr)

    def test_setting_axes_refused_naming_them(self):
        import h5py

        path = self.file("settings")
        with h5py.File(path, "a") as h5:
            n = len(h5["points"]["p"])
            h5["points"].create_dataset("dt_fraction", data=np.where(np.arange(n) % 2 == 0, 0.02, 0.05))
            h5["points"].create_dataset("particles", data=np.full(n, 3150, dtype=np.int64))
        proc = run(path, "--no-figures")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("dt_fraction (0.02, 0.05)", proc.stderr)
        self.assertNotIn("particles", proc.stderr)  # one value: not an axis

    def test_fig5_is_the_unit_amplitude_only(self):
        pr = vibroshear.plot
        import matplotlib.pyplot as plt

        pts = points(self.path)
        fig = pr.fig_phase_diagram(pts, amplitudes=[1.0])
        titles = [ax.get_title() for ax in fig.axes if ax.get_visible() and ax.get_title()]
        plt.close(fig)
        self.assertEqual(titles, ["$A/d = 1$"])


class RealSweepTest(TempDir, unittest.TestCase):
    """A real tiny sweep (configs/tiny.json, two replicas) through the whole tool; needs
    VIBROSHEAR_BIN (ctest sets it), else skipped."""

    def test_tiny_sweep_goes_through(self):
        tiny_sweep.vibroshear_bin()
        _, h5 = tiny_sweep.run(self.tmp.name, "tiny", lambda c: c["run"].update(replicas=2))
        out = os.path.join(self.tmp.name, "figs")
        proc = run(h5, "--out", out, "--dpi", "60")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for k in range(1, 8):
            self.assertIn("\n## %d. " % k, proc.stdout)
        self.assertIn("the study's p = 5, 10, 50, 100 missing", proc.stdout)
        self.assertTrue(os.path.isfile(os.path.join(out, "fig3b_mu_vs_u.png")))
        self.assertNotIn("Traceback", proc.stderr)

    def test_stages_join_to_the_one_sweep_bit_for_bit(self):
        """configs/tiny.json's two pressures as one sweep and as two: the joined tables are
        the one sweep's, every number (job ids and seeds do not depend on the grid), and a
        job's series is read from its own file."""
        vr = vibroshear

        tiny_sweep.vibroshear_bin()
        _, whole = tiny_sweep.run(self.tmp.name, "tiny_whole", lambda c: None)
        parts = [tiny_sweep.run(self.tmp.name, "tiny_p%g" % p, lambda c, p=p: c["grid"].update(pressure=[p]))[1]
                 for p in (1, 4)]
        one, joined = vr.load(whole), vr.load_many(parts)
        for table in ("points", "jobs"):
            a, b = getattr(one, table), getattr(joined, table)
            self.assertEqual(a.n, b.n)
            for name in a:
                if name in ("wall_time",):
                    continue
                np.testing.assert_array_equal(np.asarray(a[name]), np.asarray(b[name]), "%s/%s" % (table, name))
        last = joined.jobs.n - 1
        np.testing.assert_array_equal(joined.series(last)["mu"], one.series(last)["mu"])
        self.assertTrue(joined.has_series())
        # A part run again (p = 1 twice): its points are the same bit for bit, kept once.
        again = vr.load_many([parts[0], whole])
        self.assertEqual((again.points.n, again.jobs.n), (one.points.n, one.jobs.n))
        np.testing.assert_array_equal(again.points["mu"], one.points["mu"])
        np.testing.assert_array_equal(again.series(last)["H"], one.series(last)["H"])


if __name__ == "__main__":
    unittest.main()
