#!/usr/bin/python3
"""Snapshots of a real tiny sweep read with ASE (ase.io.read, extended XYZ): one trajectory
per job named by its point, a frame per snapshot time, the species Si (grains), B (the
vibrating plane) and Ti (the shearing plane), the box as Lattice with Origin, every sphere
inside it; and tools/render_snapshot.py draws the last frame. Skips, saying so, when ASE
is not installed (Debian: python3-ase, tools/setup.sh). Needs VIBROSHEAR_BIN (ctest sets it)."""

import importlib.util
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import tiny_sweep

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


class SnapshotAseTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if importlib.util.find_spec("ase") is None:
            raise unittest.SkipTest("ASE is not installed (apt-get install python3-ase): snapshots not read with ASE")
        cls.bin = tiny_sweep.vibroshear_bin()
        cls.tmp = tempfile.TemporaryDirectory()

        def snapshots(config):
            config["grid"] = {"pressure": [1], "frequency": [0.5], "amplitude": [1]}
            config["output"] = {"snapshots": [0, 1.5, 3]}

        _, cls.h5 = tiny_sweep.run(cls.tmp.name, "s", snapshots)
        cls.folder = cls.h5 + ".snapshots"

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_one_trajectory_per_job_named_by_its_point(self):
        self.assertEqual(sorted(os.listdir(self.folder)), ["p1_f0.5_A1_r0.xyz", "p1_f0_A0_r0.xyz"])

    def test_ase_reads_every_frame(self):
        import ase.io
        for name in os.listdir(self.folder):
            with self.subTest(file=name):
                frames = ase.io.read(os.path.join(self.folder, name), index=":", format="extxyz")
                self.assertEqual(len(frames), 3)
                times = [a.info["Time"] for a in frames]
                self.assertEqual(times[0], 0)
                np.testing.assert_allclose(times[1:], [1.5, 3], atol=0.01)
                for atoms in frames:
                    symbols = atoms.get_chemical_symbols()
                    self.assertEqual(symbols.count("Si"), 150)
                    self.assertEqual(symbols.count("B"), 36)
                    self.assertEqual(symbols.count("Ti"), 36)
                    self.assertIn("Si grain", atoms.info["species_roles"])
                    self.assertEqual(list(atoms.pbc), [True, True, False])
                    self.assertEqual(atoms.info["p"], 1)
                    cell = atoms.cell.lengths()
                    np.testing.assert_allclose(cell[:2], [6.0, 6 * np.sqrt(3) / 2], rtol=1e-9)
                    origin = np.asarray(atoms.info["Origin"], dtype=float)
                    z = atoms.positions[:, 2]
                    sym = np.array(symbols)
                    # Origin at the bottom of the vibrating plane's spheres, the box to the top of the shearing plane's
                    np.testing.assert_allclose(origin[2], z[sym == "B"].min() - 0.5, atol=1e-8)
                    np.testing.assert_allclose(origin[2] + cell[2], z[sym == "Ti"].max() + 0.5, atol=1e-8)
                    self.assertTrue(np.all((z > origin[2]) & (z < origin[2] + cell[2])))
                    xy = atoms.positions[:, :2]
                    self.assertTrue(np.all((xy >= 0) & (xy <= cell[:2] + 1e-9)))
                    np.testing.assert_allclose(atoms.arrays["radius"], 0.5)

    def test_render_draws_the_last_frame(self):
        out = os.path.join(self.tmp.name, "snap.png")
        proc = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "render_snapshot.py"),
                               os.path.join(self.folder, "p1_f0.5_A1_r0.xyz"), "--out", out, "--dpi", "60"],
                              capture_output=True, text=True, timeout=300)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        self.assertTrue(os.path.getsize(out) > 0)


if __name__ == "__main__":
    unittest.main()
