"""Tests of vibroshear.render_snapshot: a synthetic snapshot (two walls and grains) drawn
as a user would draw it, the image checked; and its errors.

    PYTHONPATH=tools /usr/bin/python3 tests/test_render_snapshot.py [-v] [TestCase[.test]]
"""

import os
import tempfile
import unittest

import numpy as np

from synthetic_results import write_snapshot
from tool_checks import RENDER, ImageChecks, run


class RenderSnapshotTest(unittest.TestCase, ImageChecks):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.tmp.cleanup()

    def test_renders_three_species(self):
        snap = os.path.join(self.tmp.name, "snap.xyz")
        n = write_snapshot(snap)
        png = os.path.join(self.tmp.name, "snap.png")
        proc = run(RENDER, snap, "--out", png, "--dpi", "150")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("%d spheres" % n, proc.stdout)
        self.assert_real_png(png)
        import matplotlib.image as mpimg

        rgb = mpimg.imread(png)[..., :3].reshape(-1, 3)
        # Each of the three species colours shows (shaded by depth: compare hues loosely).
        red = np.mean((rgb[:, 0] > 0.45) & (rgb[:, 1] < 0.35) & (rgb[:, 2] < 0.3))
        blue = np.mean((rgb[:, 2] > 0.4) & (rgb[:, 0] < 0.3) & (rgb[:, 2] > rgb[:, 1] + 0.1))
        sand = np.mean((rgb[:, 0] > 0.5) & (rgb[:, 1] > 0.35) & (rgb[:, 2] < 0.3)
                       & (rgb[:, 0] > rgb[:, 1] + 0.08))
        for name, share in (("shearing plane", red), ("vibrating plane", blue), ("grains", sand)):
            self.assertGreater(share, 0.005, "%s colour barely present (%.4f)" % (name, share))

    def test_count_mismatch_is_an_error(self):
        snap = os.path.join(self.tmp.name, "bad.xyz")
        write_snapshot(snap, count=100000)
        proc = run(RENDER, snap, "--out", os.path.join(self.tmp.name, "bad.png"))
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn(snap, proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)

    def test_unknown_species_is_an_error(self):
        snap = os.path.join(self.tmp.name, "bad.xyz")
        write_snapshot(snap, species_override="wall")
        proc = run(RENDER, snap, "--out", os.path.join(self.tmp.name, "bad.png"))
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn("wall", proc.stderr)

    def test_missing_file(self):
        snap = os.path.join(self.tmp.name, "none.xyz")
        proc = run(RENDER, snap, "--out", os.path.join(self.tmp.name, "none.png"))
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn(snap, proc.stderr)


if __name__ == "__main__":
    unittest.main()
