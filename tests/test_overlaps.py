"""vibroshear.overlaps: eq. (10.2) as the C++ computes it, the table's counts, and the fit
recovering known constants."""
import math
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from vibroshear import overlaps

import tiny_sweep


class ByHand(unittest.TestCase):
    def test_prediction_by_hand(self):
        # p = 10, f = 1, A = 1, k_n = 1e5, m = pi/6: u = 2 pi, Gamma = 4 pi^2 / 10 > 1
        u = 2 * math.pi
        m = math.pi / 6
        chain = 173.0 * 10 / 1e5
        speeds = (2.81 * u) ** 2 + 5.15 ** 2 * 10 * 1.0
        expected = math.sqrt(chain ** 2 + m / 1e5 * speeds)
        cal = overlaps.CALIBRATION
        self.assertAlmostEqual(float(overlaps.predicted(10, 1, 1, 1e5, m, cal)), expected, places=15)
        # Gamma < 1 enters as Gamma^q
        gamma = 0.1 * (2 * math.pi * 0.5) ** 2 / 10
        speeds = (2.81 * 2 * math.pi * 0.05) ** 2 + 5.15 ** 2 * 10 * gamma ** 0.92
        expected = math.sqrt(chain ** 2 + m / 1e5 * speeds)
        self.assertAlmostEqual(float(overlaps.predicted(10, 0.5, 0.1, 1e5, m, cal)), expected, places=15)

    def test_flow_prediction_by_hand(self):
        # calibrated_flow (the default): the lift Gamma^q / (1 + (Gamma/G0)^s), which grows
        # with Gamma and fades past G0; p = 10, f = 1, A = 1: Gamma = 4 pi^2 / 10
        c = overlaps.CALIBRATION_FLOW
        m = math.pi / 6
        u = 2 * math.pi
        gamma = 4 * math.pi ** 2 / 10
        lift = gamma ** c["q"] / (1 + (gamma / c["G0"]) ** c["s"])
        expected = math.sqrt((c["a"] * 10 / 1e5) ** 2 + m / 1e5 * ((c["b"] * u) ** 2 + c["c"] ** 2 * 10 * lift))
        self.assertAlmostEqual(float(overlaps.predicted(10, 1, 1, 1e5, m)), expected, places=15)
        # far past G0 the load's term is gone: the chain and the plane's impacts are left
        big = overlaps.predicted(1, 10, 2, 1e7, m)
        plane_only = math.sqrt((c["a"] / 1e7) ** 2 + m / 1e7 * (c["b"] * 2 * math.pi * 20) ** 2)
        self.assertAlmostEqual(float(big) / plane_only, 1.0, delta=1e-6)

    def test_heaviest_mass_follows_dispersity(self):
        self.assertAlmostEqual(overlaps.heaviest_mass({}), math.pi / 6)
        cfg = {"scene": {"dispersity": {"distribution": "uniform", "width": 0.4}}}
        self.assertAlmostEqual(overlaps.heaviest_mass(cfg), math.pi / 6 * 1.2 ** 3)

    def test_table_counts(self):
        rows = {"p": np.array([1.0, 1.0, 10.0]), "f": np.array([1.0, 1.0, 1.0]), "A": np.ones(3),
                "k_n": np.array([1e4, 1e4, 1e5]), "m": np.full(3, math.pi / 6),
                "bound": np.full(3, 0.05), "margin": np.full(3, 1.5)}
        pred = overlaps.predicted(rows["p"], rows["f"], rows["A"], rows["k_n"], rows["m"])
        rows["measured"] = pred * np.array([1.0, 3.0, 0.6])
        tab = overlaps.table(rows)
        self.assertEqual([r["p"] for r in tab], [1.0, 10.0, None])
        self.assertEqual(tab[0]["jobs"], 2)
        self.assertAlmostEqual(tab[0]["within_2"], 0.5)   # 3x is outside a factor 2
        self.assertAlmostEqual(tab[0]["below_margin"], 0.5)
        self.assertAlmostEqual(tab[2]["within_2"], 2 / 3)
        self.assertEqual(tab[2]["above_bound"], 2)  # 0.134 and 0.40 d at p = 1; 0.035 d at p = 10

    def test_fit_recovers_known_constants(self):
        self._recovers({"a": 150.0, "b": 3.2, "c": 4.0, "q": 0.8}, 300, 3, overlaps.CALIBRATION, 0.03)

    def test_fit_recovers_known_flow_constants(self):
        # the default model's form, started from its shipped constants
        self._recovers({"a": 160.0, "b": 3.1, "c": 9.0, "q": 1.4, "G0": 1.5, "s": 4.5}, 600, 5, None, 0.05)

    def _recovers(self, truth, n, seed, start, delta):
        """Peaks made by the model with `truth` (1 % noise) over a grid like the study's:
        the fit from `start` finds `truth` within `delta`."""
        try:
            import scipy  # noqa: F401
        except ImportError:
            self.skipTest("scipy is not installed")
        rng = np.random.default_rng(seed)
        p = rng.choice([1.0, 5.0, 10.0, 50.0, 100.0], n)
        f = 10 ** rng.uniform(-2, 1, n)
        A = rng.choice([0.1, 0.5, 1.0, 2.0], n)
        k_n = 1e4 * p * 10 ** rng.uniform(0, 2, n)
        m = np.full(n, math.pi / 6)
        rows = {"p": p, "f": f, "A": A, "k_n": k_n, "m": m,
                "measured": overlaps.predicted(p, f, A, k_n, m, truth) * np.exp(rng.normal(0, 0.01, n))}
        got = overlaps.fit(rows, start)
        self.assertEqual(set(got), set(truth))
        for key, value in truth.items():
            self.assertAlmostEqual(got[key] / value, 1.0, delta=delta, msg=key)


class RealSweep(unittest.TestCase):
    def test_the_tables_prediction_is_the_programs(self):
        def edit(cfg):
            cfg["scene"]["stiffness"] = "auto"
            cfg["grid"]["pressure"] = [1]

        with tempfile.TemporaryDirectory() as d:
            _, out = tiny_sweep.run(d, "auto", edit)
            import vibroshear
            res = vibroshear.load(out)
            jobs = res.jobs
            pred = overlaps.predicted(jobs["p"], jobs["f"], jobs["A"], jobs["k_n"],
                                      overlaps.heaviest_mass(res.config))
            np.testing.assert_allclose(pred, jobs["predicted_overlap"], rtol=1e-12)
            run = subprocess.run([sys.executable, "-m", "vibroshear.overlaps", out, "--markdown"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            self.assertIn("| all | %d |" % jobs.n, run.stdout)
            run = subprocess.run([sys.executable, "-m", "vibroshear.overlaps", out, "--markdown", "--bands",
                                  "--model", "calibrated"], capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            self.assertIn("calibrated prediction, a = 173", run.stdout)
            self.assertIn("jobs at Gamma < 0.2 (calibrated):", run.stdout)
            self.assertIn("jobs at Gamma >= 2.5 (calibrated):", run.stdout)
            try:
                import scipy  # noqa: F401
            except ImportError:
                scipy = None
            if scipy is not None:
                run = subprocess.run([sys.executable, "-m", "vibroshear.overlaps", out, "--fit", "--vs", out],
                                     capture_output=True, text=True)
                self.assertEqual(run.returncode, 0, run.stderr)
                self.assertIn("calibrated_flow refitted to these %d jobs" % jobs.n, run.stdout)
                self.assertIn("the %d jobs of %s judged by that fit:" % (jobs.n, out), run.stdout)
            run = subprocess.run([sys.executable, "-m", "vibroshear.overlaps", d + "/none.h5"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 1)
            self.assertIn("vibroshear-overlaps:", run.stderr)


if __name__ == "__main__":
    unittest.main()
