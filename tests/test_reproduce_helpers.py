"""Tests of the helpers of vibroshear.reproduce on constructed inputs: onsets, intervals,
bands and tallies of verdicts, chi^2, the fit mu = c/u, numbers in text, and the dip
test of an H histogram's bimodality; the section on the boundaries found.

    PYTHONPATH=tools /usr/bin/python3 tests/test_reproduce_helpers.py [-v] [TestCase[.test]]
"""

import math
import unittest

import numpy as np

import vibroshear.reproduce as rp
from study_picture import BINS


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

    def test_change_word(self):
        c = rp.change_word
        self.assertEqual(c(rp.AGREES, rp.AGREES), "the same")
        self.assertEqual(c(rp.CANNOT, rp.CANNOT), "the same (cannot tell)")
        self.assertEqual(c(rp.AGREES, rp.CANNOT), "decidable now")
        self.assertEqual(c(rp.CANNOT, rp.DISAGREES), "no longer decidable")
        self.assertEqual(c(rp.DISAGREES, rp.AGREES), "moves")

    def test_fmt_pm(self):
        self.assertEqual(rp.fmt_pm(0.1034567, 0.00123), "0.1035 ± 0.0012")
        self.assertEqual(rp.fmt_pm(49.6, 3.2), "49.6 ± 3.2")
        self.assertEqual(rp.fmt_pm(float("nan"), 1), "n/a")


class BoundariesTest(unittest.TestCase):
    """The report's section on /boundaries (reproduce_boundaries): an onset's interval
    from a row's status, whether onsets at several pressures are one, and the section on
    a constructed table."""

    @staticmethod
    def table(rows):
        from vibroshear.tables import Table

        t = Table("made.h5", "/boundaries", len(rows))
        names = ("p", "A", "boundary", "u_low", "u_high", "Gamma_low", "Gamma_high", "status", "points",
                 "refined")
        for k, name in enumerate(names):
            values = [r[k] for r in rows]
            t[name] = np.array(values, dtype=str if isinstance(values[0], str) else float)
        return t

    def test_phase_diagram_draws_the_closed_brackets(self):
        # vibroshear.plot's phase diagram (Fig. 5 of the report): the closed brackets
        # (bracketed, zone, capped) are bars in 2 pi f at their pressure, in their
        # amplitude's panel; open and none rows are not drawn.
        import types

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from vibroshear.plot_phase_diagram import draw_brackets

        t = self.table([(1, 1, "weakening", 0.2, 0.3, 0.05, 0.11, "bracketed", 9, 3),
                        (1, 1, "superlubric", 5.0, 9.0, 20.0, 60.0, "zone", 9, 3),
                        (10, 1, "weakening", 0.2, 0.6, 0.05, 0.3, "open", 7, 1),
                        (10, 2, "superlubric", 8.0, 12.0, 20.0, 60.0, "capped", 9, 8)])
        t["f_low"], t["f_high"] = t["u_low"] / (2 * np.pi * t["A"]), t["u_high"] / (2 * np.pi * t["A"])
        res = types.SimpleNamespace(results=types.SimpleNamespace(boundaries=t))
        fig, ax = plt.subplots()
        self.assertEqual(draw_brackets(ax, res, 1.0), {"weakening", "superlubric"})
        bars = {line.get_gid(): line.get_ydata() for line in ax.lines}
        np.testing.assert_allclose(bars["bracket:weakening"], [0.2, 0.3])      # 2 pi f = u / A
        np.testing.assert_allclose(bars["bracket:superlubric"], [5.0, 9.0])
        self.assertEqual(len(ax.lines), 2)  # the open row at p = 10 is not drawn
        self.assertEqual(draw_brackets(ax, res, 2.0), {"superlubric"})
        self.assertEqual(draw_brackets(ax, types.SimpleNamespace(results=types.SimpleNamespace(boundaries=None)), 1.0),
                         set())
        plt.close(fig)

    def test_interval_of_each_status(self):
        nan, inf = math.nan, math.inf
        t = self.table([
            (1, 1, "weakening", 0.2, 0.3, 0.05, 0.11, "bracketed", 9, 3),
            (1, 1, "superlubric", 5.0, 9.0, 20.0, 60.0, "zone", 9, 3),
            (5, 1, "weakening", 0.4, nan, 0.2, nan, "none", 7, 0),
            (5, 1, "superlubric", nan, 2.0, nan, 1.0, "none", 7, 0),
            (10, 1, "weakening", 0.2, 0.6, 0.05, 0.3, "open", 7, 1),
            (10, 1, "superlubric", nan, nan, nan, nan, "none", 7, 0)])
        of = rp.onset_interval_of
        self.assertEqual(of(t, 0, "weakening"), (0.05, 0.11))      # weakening in Gamma
        self.assertEqual(of(t, 1, "superlubric"), (5.0, 9.0))      # superlubricity in u
        self.assertEqual(of(t, 2, "weakening"), (0.2, inf))        # all below: above the range
        self.assertEqual(of(t, 3, "superlubric"), (0.0, 2.0))      # all above: below it
        self.assertIsNone(of(t, 4, "weakening"))                   # not finished
        self.assertIsNone(of(t, 5, "superlubric"))                 # no point of known side

    def test_movement(self):
        mv, inf = rp.movement, math.inf
        self.assertEqual(mv({1: (0.05, 0.2), 5: (0.1, 0.3), 10: (0.15, inf)}), ("one", (0.15, 0.2)))
        self.assertEqual(mv({1: (1, 2), 5: (3, 4), 10: (5, 6)}), ("rises", [(1, 5), (1, 10), (5, 10)]))
        self.assertEqual(mv({1: (5, 6), 10: (1, 2)}), ("falls", [(1, 10)]))
        word, pairs = mv({1: (1, 2), 5: (5, 6), 10: (3, 4)})
        self.assertEqual(word, "moves")
        self.assertEqual(sorted(pairs), [(1, 5), (1, 10), (5, 10)])
        self.assertIn("one onset fits every pressure: Gamma 0.15 to 0.2",
                      rp.movement_text("one", (0.15, 0.2), "Gamma"))
        self.assertIn("rises with p (p = 1 and 5 disjoint)", rp.movement_text("rises", [(1, 5)], "u"))

    def test_section(self):
        class Res:
            pass

        res = Res()
        res.boundaries = self.table([
            (1, 1, "weakening", 0.2, 0.3, 0.05, 0.11, "bracketed", 9, 3),
            (10, 1, "weakening", 0.3, 0.4, 0.09, 0.16, "zone", 9, 3),
            (1, 1, "superlubric", 5.0, 6.0, 20.0, 30.0, "bracketed", 9, 3),
            (10, 1, "superlubric", 12.0, 14.0, 80.0, 110.0, "capped", 9, 8)])
        text = "\n".join(rp.boundaries_section(res, rp.Rules()))
        self.assertIn("4 rows: 2 bracketed, 1 zone, 1 capped.", text)
        self.assertIn("| 1 | 10 | 0.3 – 0.4 | 0.09 – 0.16 | 0.09 – 0.16 | 0.1 | zone | 9 (3) |", text)
        self.assertIn("- A/d = 1: one onset fits every pressure: Gamma 0.09 to 0.11", text)
        self.assertIn("- A/d = 1: the onset rises with p (p = 1 and 10 disjoint)", text)
        res.boundaries = None
        self.assertIn("no /boundaries table", "\n".join(rp.boundaries_section(res, rp.Rules())))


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


if __name__ == "__main__":
    unittest.main()
