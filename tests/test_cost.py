"""vibroshear.cost on a real tiny adaptive sweep (replicas {2, 4}, grid.refine): every job
falls in one part, the parts add up to the file's particle-steps and wall time, the first
round is the references and the grid's first two replicas; bad input is refused by name.

    PYTHONPATH=tools /usr/bin/python3 tests/test_cost.py [-v]
"""
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

from vibroshear import cost

import tiny_sweep


class TinyAdaptive(unittest.TestCase):
    def test_parts_add_up(self):
        with tempfile.TemporaryDirectory() as d:
            _, out = tiny_sweep.run(d, "adaptive", tiny_sweep.adaptive)
            with h5py.File(out) as h:
                jobs = h["jobs"]
                steps = jobs["steps"][()] * jobs["particles"][()]
                wall = jobs["wall_time"][()]
                f, replica, point = jobs["f"][()], jobs["replica"][()], jobs["point"][()]
                refined = h["points/refined"][()][point] == 1
            first = steps[(f == 0) | ((~refined) & (replica < 2))].sum()
            rows = cost.rows_of([out], ns=10.0)
            self.assertEqual([r["p"] for r in rows], ["1", "all"])
            whole = rows[-1]
            self.assertEqual(whole["jobs"], len(steps))
            self.assertEqual(sum(whole["jobs%d" % k] for k in range(len(cost.PARTS))), len(steps))
            self.assertAlmostEqual(whole["steps"], float(steps.sum()), delta=1e-6 * steps.sum())
            self.assertAlmostEqual(sum(whole["part%d" % k] for k in range(len(cost.PARTS))), whole["steps"],
                                   delta=1e-6 * whole["steps"])
            self.assertAlmostEqual(whole["hours"], float(wall.sum()) / 3600.0, places=9)
            self.assertAlmostEqual(whole["hours_ns"], float(steps.sum()) * 10e-9 / 3600.0, places=12)
            self.assertAlmostEqual(whole["first"], float(first), delta=1e-6 * first)
            self.assertEqual(whole["jobs0"], int(np.count_nonzero(f == 0)))   # the references
            self.assertGreaterEqual(whole["growth"], 1.0)
            per_job = np.sort(wall / steps * 1e9)
            lo, mid, hi = whole["ns_quantiles"]
            self.assertTrue(per_job[0] <= lo <= mid <= hi <= per_job[-1])
            # the same through the command, as Markdown
            run = subprocess.run([sys.executable, "-m", "vibroshear.cost", out, "--markdown"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            self.assertTrue(run.stdout.startswith("| p | jobs | particle-steps |"))
            self.assertEqual(len([l for l in run.stdout.splitlines() if l.startswith("| 1 |") or l.startswith("| all |")]), 2)
            # bad input, named
            run = subprocess.run([sys.executable, "-m", "vibroshear.cost", out, "--ns", "0"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 2)
            self.assertIn("argument --ns: must be > 0, got 0", run.stderr)
            run = subprocess.run([sys.executable, "-m", "vibroshear.cost", d + "/missing.h5"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 1)
            self.assertIn("missing.h5", run.stderr)

    def test_min_replicas_of_a_config(self):
        self.assertEqual(cost.min_replicas({"run": {"replicas": {"min": 3, "max": 5}}}), 3)
        self.assertEqual(cost.min_replicas({"run": {"replicas": 4}}), 4)
        self.assertEqual(cost.min_replicas({}), 1)


if __name__ == "__main__":
    unittest.main()
