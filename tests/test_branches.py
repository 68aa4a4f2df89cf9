"""vibroshear.branches: smoothing over whole periods, the hysteresis band, stays and their
censoring, per-branch means, and the command on a real tiny sweep with time series."""
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from vibroshear import branches

import tiny_sweep


class ByHand(unittest.TestCase):
    def test_the_vibrations_swing_is_not_a_switch(self):
        # H swings by +-8 d around 14 d at f = 0.2 (period 5 d/V): over whole periods it is 14.
        t = np.arange(0, 200, 0.05)
        H = 14 + 8 * np.sin(2 * np.pi * 0.2 * t)
        out = branches.job_branches({"t": t, "H": H, "mu": np.full(len(t), 0.1)}, 0.2, H_star=18.0)
        self.assertEqual(len(out["stays"]), 1)
        self.assertEqual(out["dilated_share"], 0.0)
        # unsmoothed, the same series would switch at every swing
        raw = branches.classify(H, 18.0, 0.1)
        self.assertGreater(len(branches.stays(t, raw)), 50)

    def test_band_keeps_the_branch_inside_it(self):
        H = np.array([10, 10, 19, 21, 25, 21, 19, 15, 10.0])
        b = branches.classify(H, 20.0, 0.1)  # dilated above 22, dense below 18.18
        self.assertEqual(b.tolist(), [0, 0, 0, 0, 1, 1, 1, 0, 0])
        # the first samples inside the band take the side of H* they are on
        self.assertEqual(branches.classify(np.array([21.0, 25.0]), 20.0, 0.1).tolist(), [1, 1])

    def test_stays_and_censoring(self):
        t = np.arange(10.0)
        b = np.array([0, 0, 0, 1, 1, 1, 1, 0, 0, 0], dtype=np.int8)
        s = branches.stays(t, b)
        self.assertEqual([x["branch"] for x in s], [0, 1, 0])
        self.assertEqual([x["length"] for x in s], [3.0, 4.0, 3.0])
        self.assertEqual([x["censored"] for x in s], [True, False, True])

    def test_per_branch_means(self):
        t = np.arange(0, 100, 0.1)
        dilated = (t >= 40) & (t < 70)
        H = np.where(dilated, 40.0, 14.0)
        mu = np.where(dilated, 0.02, 0.12)
        out = branches.job_branches({"t": t, "H": H, "mu": mu}, 0.0, H_star=24.0, smooth=1.0)
        self.assertAlmostEqual(out["dilated_share"], 0.3, delta=0.01)
        self.assertAlmostEqual(out["mu_dense"], 0.12, delta=0.002)
        self.assertAlmostEqual(out["mu_dilated"], 0.02, delta=0.002)
        done = [x for x in out["stays"] if not x["censored"]]
        self.assertEqual(len(done), 1)
        self.assertAlmostEqual(done[0]["length"], 30.0, delta=1.0)


class RealSweep(unittest.TestCase):
    def test_a_tiny_sweep_with_series(self):
        def edit(cfg):
            cfg["run"]["replicas"] = 2
            cfg["grid"]["pressure"] = [1]
            cfg["grid"]["amplitude"] = [1]
            cfg["output"] = {"time_series": True}

        with tempfile.TemporaryDirectory() as d:
            _, out = tiny_sweep.run(d, "series", edit)
            run = subprocess.run([sys.executable, "-m", "vibroshear.branches", out, "--all", "--markdown"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            lines = run.stdout.strip().splitlines()
            self.assertEqual(len(lines), 3)  # header, rule, the one vibrated point
            self.assertIn("| 1 | 0.5 | 1 |", lines[2])
            # bad options and a file without series are refused, saying why
            run = subprocess.run([sys.executable, "-m", "vibroshear.branches", out, "--band", "-1"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 2)
            self.assertIn("--band must be >= 0", run.stderr)


if __name__ == "__main__":
    unittest.main()
