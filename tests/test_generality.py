"""vibroshear.generality: the verdicts on values and on onset intervals, and the command on
two tiny sweeps (the second with another seed, as a variant of the first), and on a variant
run in two parts (joined).

    PYTHONPATH=tools /usr/bin/python3 tests/test_generality.py [-v]
"""
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from vibroshear import generality as ge

import tiny_sweep


class Verdicts(unittest.TestCase):
    def test_values(self):
        self.assertEqual(ge.value_verdict((0.20, 0.01), (0.21, 0.01), 2.0)[0], ge.HOLDS)
        verdict, z = ge.value_verdict((0.20, 0.003), (0.15, 0.004), 2.0)
        self.assertEqual(verdict, ge.MOVES)
        self.assertAlmostEqual(z, -0.05 / 0.005, places=9)
        self.assertEqual(ge.value_verdict(None, (0.1, 0.01), 2.0)[0], ge.CANNOT)
        self.assertEqual(ge.value_verdict((0.1, 0.0), (0.1, 0.0), 2.0)[0], ge.CANNOT)  # no error: no test

    def test_intervals(self):
        self.assertEqual(ge.interval_verdict((0.05, 0.2), (0.1, 0.3)), ge.HOLDS)
        self.assertEqual(ge.interval_verdict((0.05, 0.1), (0.2, 0.3)), ge.MOVES)
        self.assertEqual(ge.interval_verdict((10.0, math.inf), (3.0, 6.0)), ge.MOVES)  # beyond the range vs inside
        self.assertEqual(ge.interval_verdict((10.0, math.inf), (20.0, 30.0)), ge.HOLDS)
        self.assertEqual(ge.interval_verdict(None, (1.0, 2.0)), ge.CANNOT)


def edit(seed, pressures=(1,)):
    """A tiny sweep's edit: 2 replicas, the pressures given, f d/V = 0.25 and 0.5 at A/d = 1."""
    def change(cfg):
        cfg["run"]["replicas"] = 2
        cfg["grid"]["pressure"] = list(pressures)
        cfg["grid"]["frequency"] = [0.25, 0.5]
        cfg["grid"]["amplitude"] = [1]
        cfg["seed"] = seed
    return change


class Command(unittest.TestCase):
    def test_two_tiny_sweeps(self):
        with tempfile.TemporaryDirectory() as d:
            _, base = tiny_sweep.run(d, "base", edit(1))
            _, variant = tiny_sweep.run(d, "variant", edit(2))
            run = subprocess.run([sys.executable, "-m", "vibroshear.generality", base, "--vs", variant, "--markdown"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            lines = run.stdout.strip().splitlines()
            self.assertTrue(lines[0].startswith("| p | mu0 base | mu0 variant | mu0 |"))
            self.assertTrue(lines[2].startswith("| 1 | "))
            self.assertIn("- mu0: ", run.stdout)
            self.assertIn("over 1 pressure", run.stdout)
            # a file written without /boundaries: its onsets from its points' phases, marked
            import h5py
            import shutil
            old = os.path.join(d, "old.h5")
            shutil.copy(base, old)
            with h5py.File(old, "a") as h5:
                del h5["boundaries"]
                # its vibrated points at A/d = 1, by Gamma: no weakening at the first, weakened after
                pts = h5["points"]
                vib = np.flatnonzero((pts["f"][()] > 0) & (pts["A"][()] == 1.0))
                order = vib[np.argsort(pts["Gamma"][()][vib])]
                phase = pts["phase"][()]
                phase[order[0]], phase[order[1:]] = 0, 1
                pts["phase"][...] = phase
                gammas = pts["Gamma"][()][order]
            from vibroshear import results as vr
            rows = ge.compare(vr.load(old), vr.load(variant))
            self.assertEqual(rows[0]["weakening_from"], "points")
            self.assertEqual(rows[0]["weakening_vs_from"], "boundaries")
            self.assertEqual(rows[0]["weakening"], (gammas[0], gammas[1]))
            run = subprocess.run([sys.executable, "-m", "vibroshear.generality", old, "--vs", variant],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            self.assertIn("(points)", run.stdout)
            run = subprocess.run([sys.executable, "-m", "vibroshear.generality", base, "--vs", variant,
                                  "--amplitude", "0"], capture_output=True, text=True)
            self.assertEqual(run.returncode, 2)
            self.assertIn("--amplitude must be > 0", run.stderr)
            run = subprocess.run([sys.executable, "-m", "vibroshear.generality", base, "--vs", d + "/absent.h5"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 1)
            self.assertIn("absent.h5: no such file", run.stderr)

    def test_variant_in_parts(self):
        """A variant run as two sweeps (one pressure each) is joined: each pressure reads as
        against that sweep alone."""
        from vibroshear import results as vr
        with tempfile.TemporaryDirectory() as d:
            _, base = tiny_sweep.run(d, "base", edit(1, [1, 4]))
            _, part1 = tiny_sweep.run(d, "part1", edit(2, [1]))
            _, part4 = tiny_sweep.run(d, "part4", edit(2, [4]))
            joined = ge.compare(vr.load(base), vr.load_many([part1, part4]))
            alone = ge.compare(vr.load(base), vr.load(part1)) + ge.compare(vr.load(base), vr.load(part4))
            self.assertEqual([r["p"] for r in joined], [1.0, 4.0])
            for a, b in zip(joined, alone):
                self.assertEqual(a.keys(), b.keys())
                for key in a:
                    self.assertEqual(repr(a[key]), repr(b[key]), key)
            run = subprocess.run([sys.executable, "-m", "vibroshear.generality", base, "--vs", part1, part4],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            self.assertIn("over 2 pressures", run.stdout)


if __name__ == "__main__":
    unittest.main()
