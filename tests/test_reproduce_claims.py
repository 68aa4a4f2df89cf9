"""Tests of the claims of vibroshear.reproduce on synthetic results files whose truth is
known: the study's picture (every claim agrees), the picture broken claim by claim (that
claim disagrees), and partial grids (what the data cannot decide is "cannot tell").

    PYTHONPATH=tools /usr/bin/python3 tests/test_reproduce_claims.py [-v] [TestCase[.test]]
"""

import math
import os
import unittest

import numpy as np

import vibroshear.reproduce as rp
from study_picture import FREQS, STUDY_P, Picture, TempDir, penalty, points, run, verdicts, write_file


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


if __name__ == "__main__":
    unittest.main()
