"""vibroshear.coverage: the honesty figures of replicated points, by hand and on a real tiny sweep."""
import math
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from vibroshear import coverage

import tiny_sweep

class ByHand(unittest.TestCase):
    def test_combined_interval_is_the_sweeps_rule(self):
        # spread^2 = 1 > mean err^2 = 0.25: sqrt(1 / 2) * t(1) = 12.706 / sqrt 2
        lo, hi = coverage.combined_interval([1.0, 1.0 + math.sqrt(2.0)], [0.5, 0.5])
        mid = 1.0 + math.sqrt(2.0) / 2
        self.assertAlmostEqual(hi - mid, 12.706 * math.sqrt(1.0 / 2.0), places=2)
        self.assertAlmostEqual(mid - lo, hi - mid, places=12)
        # errors larger than the spread take over
        lo, hi = coverage.combined_interval([1.0, 1.0], [2.0, 2.0])
        self.assertAlmostEqual(hi - 1.0, 12.706 * math.sqrt(4.0 / 2.0), places=2)

    def test_errors_too_small_are_seen(self):
        values = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
        tiny = np.full(6, 1e-3)
        c = coverage.point_coverage(values, tiny)
        self.assertEqual(c["n"], 6)
        self.assertAlmostEqual(c["spread"], np.std(values, ddof=1))
        self.assertGreater(c["ratio"], 1000)
        self.assertEqual(c["single"], 0.0)  # no run's own interval holds the others' mean
        held, total = c["R2"]
        self.assertEqual(total, 15)  # C(6, 2)
        self.assertGreater(held, 0)  # the combined interval uses the spread
        # honest errors: every one-run interval holds the others' mean
        c = coverage.point_coverage(values, np.full(6, 10.0))
        self.assertEqual(c["single"], 1.0)
        self.assertEqual(c["R4"], (15, 15))


class RealSweep(unittest.TestCase):
    def test_a_tiny_sweep_with_four_replicas(self):
        def edit(cfg):
            cfg["run"]["replicas"] = 4
            cfg["grid"]["pressure"] = [1]
            cfg["grid"]["amplitude"] = [1]

        with tempfile.TemporaryDirectory() as d:
            _, out = tiny_sweep.run(d, "four", edit)
            run = subprocess.run([sys.executable, "-m", "vibroshear.coverage", out], capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            lines = run.stdout.strip().splitlines()
            self.assertEqual(len(lines), 2 + 2 * 3)  # header, rule, 2 points x 3 quantities
            self.assertIn("| 1 | 0.5 | 1 |", run.stdout)
            self.assertIn("/6 (", run.stdout)  # C(4, 2) choices of R = 2
            # pooled: one row per quantity over the 2 points (8 runs, 12 choices of R = 2)
            run = subprocess.run([sys.executable, "-m", "vibroshear.coverage", out, "--pooled"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            lines = run.stdout.strip().splitlines()
            self.assertEqual(len(lines), 2 + 3)
            self.assertTrue(lines[2].startswith("| mu | 2 | 8 | "), lines[2])
            self.assertIn("/12 (", lines[2])
            # a file without enough replicas is refused with the reason
            run = subprocess.run([sys.executable, "-m", "vibroshear.coverage", out, "--min-replicas", "5"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 2)
            self.assertIn("no point has 5 finished replicas", run.stderr)


if __name__ == "__main__":
    unittest.main()
