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
        # mu0 = 0.22 - 0.015 log10 p: 0.1945 at p = 50, 0.19 at p = 100, errors 2 %.
        self.assertIn("| 50 | 0.1945 ± 0.0039 | 1 | 15 | 0.0094 | **agrees**: mu0 inside [0.15, 0.25] |", text)
        self.assertIn("| 100 | 0.1900 ± 0.0038 | 1 | 15 | 0.0067 | **agrees**", text)
        self.assertIn("| 1 | 0.2200 ± 0.0044 | 1 | 15 | 0.067 | — (p < 50: not claimed) |", text)
        self.assertIn("d mu0 / d log10 p = -0.0150 ± 0.0026 per decade", text)
        self.assertIn("falls with p: **agrees**", text)
        self.assertIn("0.2 at p >> 5: **agrees**: measured 0.19 to 0.195 at p = 50, 100", text)
        self.assertIn("at I = 0.067, 0.03, 0.021, 0.0094, 0.0067 (p = 1, 5, 10, 50, 100)", text)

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
        self.assertIn("2 of 2 series agree", str(self.sec[6].verdict))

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
        self.assertIn("falls with p: **cannot tell**: needs mu0 at two pressures or more; has p = 1", text)
        self.assertIn("0.2 at p >> 5: **cannot tell**: no finished f = 0 point at p >= 50 (the file has p = 1)", text)
        self.assertIn("no f = 0 point at p = 5, 10, 50, 100", str(self.sec[1].verdict))
        self.assertEqual(self.sec[1].verdict.word, rp.CANNOT)

    def test_failed_points_and_missing_reference(self):
        failed = {(1.0, float(FREQS[5]), 1.0), (5.0, float(FREQS[9]), 0.1), (5.0, 0.0, 0.0)}
        path = self.file("holes", pressures=[1.0, 5.0, 10.0], failed=failed, missing_reference=(10.0,))
        sec = verdicts(path)
        self.assertIn("| 5 | — | — | — | — | **cannot tell** (no finished f = 0 point) |", sec[1].markdown())
        self.assertIn("| 10 | — | — | — | — | **cannot tell**", sec[1].markdown())
        # Pressures in the file whose reference failed or is missing are named too.
        self.assertIn("no f = 0 point at p = 5, 10, 50, 100", str(sec[1].verdict))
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


class FairVerdictsTest(TempDir, unittest.TestCase):
    """The rules of the verdicts on synthetic points whose answer is known: mu0's two parts,
    sigma_H/H_bar's floor at rest from the unvibrated runs, the verdicts at the study's
    amplitude and over every amplitude, mu rising again with u, and eps at the onset as
    a bracket."""

    def test_mu0_parts(self):
        sec = verdicts(self.file("rising", picture=Picture(mu0=0.2, mu0_slope=0.01)))[1]
        self.assertEqual(dict(sec.parts)["falls with p"].word, rp.DISAGREES)
        self.assertEqual(sec.verdict.word, rp.DISAGREES)
        sec = verdicts(self.file("flat", picture=Picture(mu0=0.2, mu0_slope=0.0)))[1]
        self.assertEqual(dict(sec.parts)["falls with p"].word, rp.CANNOT)
        self.assertEqual(dict(sec.parts)["0.2 at p >> 5"].word, rp.AGREES)
        # 0.3 - 0.1 log10 p: 0.13 at p = 50, 0.10 at p = 100.
        sec = verdicts(self.file("low", picture=Picture(mu0=0.3, mu0_slope=-0.1)))[1]
        self.assertEqual(dict(sec.parts)["falls with p"].word, rp.AGREES)
        high = dict(sec.parts)["0.2 at p >> 5"]
        self.assertEqual(high.word, rp.DISAGREES)
        self.assertIn("measured 0.1 to 0.13 at p = 50, 100", high.why)
        self.assertEqual(sec.verdict.word, rp.DISAGREES)

    def quiet_file(self):
        """p = 5: the f = 0 point at sigma_H/H_bar = 0.002, the 9 vibrated points with
        Gamma < 0.01 scattered about it, the two of smallest Gamma at A/d = 0.1 at 0.0034."""
        import h5py

        path = self.file("quiet", pressures=[5.0])
        values = [0.0034, 0.0034, 0.0011, 0.0029, 0.0012, 0.0028, 0.0013, 0.0027, 0.0014]
        with h5py.File(path, "a") as h5:
            g, A, f = h5["points/Gamma"][()], h5["points/A"][()], h5["points/f"][()]
            quiet = [i for i in np.lexsort((g, -A)) if f[i] > 0 and g[i] < 0.01]  # A/d = 1 first, by Gamma
            quiet = sorted(quiet, key=lambda i: (A[i] != 0.1, g[i]))
            self.assertEqual(len(quiet), 9)
            for table in ("points", "jobs"):
                s, e = h5[table + "/sigma_H_over_H"], h5[table + "/sigma_H_over_H_err"]
                sv, ev = s[()], e[()]
                for i, v in zip(quiet, values):
                    sv[i], ev[i] = v, 0.03 * v
                s[...], e[...] = sv, ev
        return path

    def test_sigma_floor_from_the_unvibrated_runs(self):
        path = self.quiet_file()
        pts = points(path)
        med, scatter, n = rp.sigma_floor(pts, 5.0, rp.Rules())
        # The 10 runs: median 0.00235, median absolute deviation 0.001.
        self.assertEqual(n, 10)
        self.assertAlmostEqual(med, 0.00235, places=12)
        self.assertAlmostEqual(scatter, 1.4826 * 0.001, places=12)
        sec = verdicts(path)[2]
        self.assertIn("| 5 | 0.1 | 7.9e-5–79 | 0.0024 ± 0.0015 (10 runs) | (0.125, 0.314] agrees", sec.markdown())
        # Against the f = 0 point alone (too few runs for a floor) the two lone runs at 0.0034 fire.
        sec = verdicts(path, rp.Rules(floor_min_runs=100))[2]
        self.assertIn("| 5 | 0.1 | 7.9e-5–79 | 0.002000 ± 0.000060 (1 runs) | ≤ 7.9e-5 disagrees", sec.markdown())

    def test_verdicts_at_the_study_amplitude_and_every_amplitude(self):
        # Weakening 15 times later at A/d = 0.1 only: Fig. 4's amplitude agrees, the rest not.
        path = self.file("late_small", picture=Picture(gamma_weak_at={0.1: 15.0}))
        sec = verdicts(path)
        parts = dict(sec[3].parts)
        self.assertEqual(parts["at A/d = 1 (the study's)"].word, rp.AGREES)
        self.assertEqual(parts["every amplitude"].word, rp.DISAGREES)
        self.assertEqual(sec[3].verdict.word, rp.AGREES)
        self.assertIn("5 of 5 series agree", parts["at A/d = 1 (the study's)"].why)
        pts = points(path)
        det = pts.valid & ~pts.reference & np.isin(pts.phase, [0, 1, 2])
        same = det & (pts.phase == pts.phase_predicted)
        self.assertIn("%d of %d determined points" % (same.sum(), det.sum()), dict(sec[7].parts)["every amplitude"].why)
        self.assertEqual(dict(sec[7].parts)["at A/d = 1 (the study's)"].word, rp.AGREES)
        for number in (2, 3, 7):
            self.assertEqual([label for label, _ in sec[number].parts],
                             ["at A/d = 1 (the study's)", "every amplitude"])
        self.assertIn("| 3. Weakening from Gamma = 0.1 (eq. 2; Fig. 4 at A/d = 1) | **agrees** (at A/d = 1 (the "
                      "study's): agrees; every amplitude: disagrees) |", run(path, "--no-figures").stdout)

    def test_mu_rising_again_with_u(self):
        import h5py

        path = self.file("rise", pressures=[50.0])
        with h5py.File(path, "a") as h5:
            p, f, A, u = (h5["points/" + k][()] for k in ("p", "f", "A", "u"))
            rows = [i for i in np.argsort(u) if A[i] == 0.1 and f[i] > 0]
            k = [i for i in rows if u[i] > 2][:3]   # three points in the fall of mu(u)
            for table in ("points", "jobs"):
                mu, err = h5[table + "/mu"][()], h5[table + "/mu_err"][()]
                mu[k], err[k] = [0.035, 0.066, 0.016], [0.002, 0.003, 0.001]
                h5[table + "/mu"][...], h5[table + "/mu_err"][...] = mu, err
        pts = points(path)
        rises = rp.mu_rises(pts, rp.Rules())
        self.assertEqual([(p_, A_, tuple(int(i) for i in trio)) for p_, A_, trio in rises], [(50.0, 0.1, tuple(k))])
        self.assertEqual(rp.mu_rises(points(self.file("norise", pressures=[50.0])), rp.Rules()), [])
        text = verdicts(path)[4].markdown()
        self.assertIn("mu rises again with u beyond its errors", text)
        self.assertIn("- p = 50, A/d = 0.1: mu = 0.0350 ± 0.0020", text)
        self.assertIn("0.0660 ± 0.0030", text)

    def test_c_errors_not_widened_twice(self):
        text = verdicts(self.file("c_err"))[4].markdown()
        self.assertIn("not widened further", text)
        self.assertNotIn("too small", text)
        i, j, z = rp.widest_pair(np.array([0.08, 0.1, 0.16]), np.array([0.004, 0.01, 0.015]))
        self.assertEqual((i, j), (0, 2))
        self.assertAlmostEqual(z, 0.08 / math.hypot(0.004, 0.015))

    def test_eps_at_the_onset_as_a_bracket(self):
        v = rp.eps_bracket_verdict(np.array([21.0, 97.0]), np.array([1.0, 2.0]), 50.0, 2.0)
        self.assertEqual(v.word, rp.AGREES)
        v = rp.eps_bracket_verdict(np.array([60.0, 97.0]), np.array([1.0, 2.0]), 50.0, 2.0)
        self.assertEqual((v.word, v.why), (rp.DISAGREES, "eps 60 to 97, 50 below it"))
        self.assertEqual(rp.eps_bracket_verdict(np.array([47.0, 49.0]), np.array([1.0, 1.0]), 50.0, 2.0).word,
                         rp.AGREES)  # 49 + 2 errors reaches 50
        pts = points(self.file("eps_bracket"))
        sec = rp.claim_energy(pts, rp.Rules())
        for p, A, last, first in rp.superlubric_brackets(pts, rp.Rules()):
            if p < 50 or first is None:
                continue
            want = [penalty(pts["mu"][i], pts["mu0"][i], p, pts["f"][i], A) for i in (last, first)]
            self.assertLess(pts["u"][last], pts["u"][first])
            self.assertEqual(pts.phase[first], rp.PHASE["superlubric"])
            self.assertNotEqual(pts.phase[last], rp.PHASE["superlubric"])
            self.assertIn(rp.fmt_pm(want[0], rp.energy_penalty_err(pts)[last]), sec.markdown())
        self.assertIn("(2/(pi mu0)) u alone is 31.8", sec.markdown())

    def test_fall_and_rise_disagree_only_beyond_errors(self):
        rules = rp.Rules()
        g = np.array([0.5, 1.5, 2.1, 20.0])
        # The peak at Gamma = 1.5 (0.30 +- 0.01), the next point 1.4 times further.
        def fall(next_value, next_err):
            s = np.array([0.1, 0.30, next_value, 0.2])
            e = np.array([0.01, 0.01, next_err, 0.01])
            return rp.drop_after_peak(g, s, e, 1, rules)[2]
        self.assertEqual(fall(0.06, 0.01).word, rp.AGREES)
        self.assertEqual(fall(0.25, 0.01).word, rp.DISAGREES)   # 0.25 - 0.15 = 10 errors above half the peak
        v = fall(0.20, 0.09)                                     # 0.67 +- 0.30: straddles 0.5
        self.assertEqual(v.word, rp.CANNOT)
        self.assertIn("over x1.4 in Gamma", v.why)
        self.assertEqual(fall(0.12, 0.09).word, rp.CANNOT)      # below half, but the fall within errors
        # The rise above Gamma = 10 against the dip between the peak and 10 (0.1 at 2.1).
        def rise(top, top_err):
            s = np.array([0.1, 0.30, 0.10, top])
            e = np.array([0.01, 0.01, 0.005, top_err])
            return rp.rise_above(g, s, e, 1, rules)[1]
        self.assertEqual(rise(0.2, 0.01).word, rp.AGREES)
        self.assertEqual(rise(0.09, 0.005).word, rp.DISAGREES)
        self.assertEqual(rise(0.11, 0.02).word, rp.CANNOT)      # 1.1: short of 1.2 within errors
        self.assertEqual(rise(0.15, 0.03).word, rp.CANNOT)      # 1.5: a rise within errors


if __name__ == "__main__":
    unittest.main()
