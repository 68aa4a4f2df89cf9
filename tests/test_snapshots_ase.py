"""Snapshots of a real tiny sweep read with ASE (ase.io.read, extended XYZ): one trajectory
per job named by its point, a frame per snapshot time, the species Si (grains), B (the
vibrating plane) and Ti (the shearing plane), the box as Lattice with Origin, every sphere
inside it; ASE's get_masses() and get_velocities() are the spheres' (pi/6 d^3 each, also for
a sweep of dispersed sizes; the velocities the program writes); each frame has the time
asked for and the time of its step; vibroshear.snapshots reads the same; and
vibroshear.render_snapshot draws the last frame. Skips, saying so, when ASE is not
installed (Debian: python3-ase, tools/setup.sh). Needs VIBROSHEAR_BIN (ctest sets it)."""

import importlib.util
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import tiny_sweep
from vibroshear.snapshots import read_frames, read_snapshot

TIMES = [0, 1.5, 3]  # output.snapshots of the sweep


class SnapshotAseTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if importlib.util.find_spec("ase") is None:
            raise unittest.SkipTest("ASE is not installed (apt-get install python3-ase): snapshots not read with ASE")
        cls.bin = tiny_sweep.vibroshear_bin()
        cls.tmp = tempfile.TemporaryDirectory()

        def snapshots(config):
            config["grid"] = {"pressure": [1], "frequency": [0.5], "amplitude": [1]}
            config["output"] = {"snapshots": TIMES}

        def dispersed(config):
            config["grid"] = {"pressure": [1], "frequency": [0], "amplitude": [0]}
            config["scene"]["dispersity"] = {"distribution": "uniform", "width": 0.2}
            config["output"] = {"snapshots": [1]}

        _, cls.h5 = tiny_sweep.run(cls.tmp.name, "s", snapshots)
        cls.folder = cls.h5 + ".snapshots"
        _, cls.h5_dispersed = tiny_sweep.run(cls.tmp.name, "d", dispersed)
        cls.dispersed = os.path.join(cls.h5_dispersed + ".snapshots", "p1_f0_A0_r0.xyz")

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

    def check_masses_and_velocities(self, atoms, moving):
        """ASE's masses: pi/6 d^3 of each sphere's own diameter (rho_p = 1); its velocities:
        the velo columns the program writes (momenta / masses), finite, and moving ones
        nonzero; the shearing plane at V = 1 along x."""
        masses = atoms.get_masses()
        d = 2 * atoms.arrays["radius"]
        np.testing.assert_allclose(masses, math.pi / 6 * d ** 3, rtol=1e-8)
        v = atoms.get_velocities()
        self.assertTrue(np.all(np.isfinite(v)))
        np.testing.assert_allclose(v, atoms.arrays["velo"], rtol=1e-8, atol=1e-12)
        sym = np.array(atoms.get_chemical_symbols())
        np.testing.assert_allclose(v[sym == "Ti", 0], 1.0, rtol=1e-12)
        if moving:
            speed = np.linalg.norm(v[sym == "Si"], axis=1)
            self.assertGreater(float(np.mean(speed > 0)), 0.99)
        return masses

    def test_ase_masses_and_velocities(self):
        import ase.io
        for name in os.listdir(self.folder):
            frames = ase.io.read(os.path.join(self.folder, name), index=":", format="extxyz")
            for k, atoms in enumerate(frames):
                with self.subTest(file=name, frame=k):
                    masses = self.check_masses_and_velocities(atoms, moving=k > 0)
                    np.testing.assert_allclose(masses, math.pi / 6, rtol=1e-8)  # one size: d

    def test_ase_masses_of_dispersed_spheres(self):
        import ase.io
        atoms = ase.io.read(self.dispersed, index=-1, format="extxyz")
        masses = self.check_masses_and_velocities(atoms, moving=True)
        sym = np.array(atoms.get_chemical_symbols())
        d = 2 * atoms.arrays["radius"][sym == "Si"]
        self.assertGreater(d.max() - d.min(), 0.1)  # width 0.2: the sizes differ
        self.assertTrue(np.all((d >= 0.9 - 1e-9) & (d <= 1.1 + 1e-9)))
        self.assertGreater(masses[sym == "Si"].max() / masses[sym == "Si"].min(), 1.3)

    def test_requested_and_actual_times(self):
        import ase.io
        for name in os.listdir(self.folder):
            path = os.path.join(self.folder, name)
            frames = ase.io.read(path, index=":", format="extxyz")
            with self.subTest(file=name):
                self.assertEqual([a.info["Time_requested"] for a in frames], TIMES)
                actual = np.array([a.info["Time"] for a in frames])
                np.testing.assert_allclose(actual, TIMES, atol=0.01)  # the nearest step
                # vibroshear.snapshots reads the same times, masses and velocities
                for k, atoms in enumerate(frames):
                    snap = read_snapshot(path, k)
                    self.assertEqual(snap["time_requested"], TIMES[k])
                    self.assertEqual(snap["time"], actual[k])
                    np.testing.assert_array_equal(snap["masses"], atoms.get_masses())
                    np.testing.assert_array_equal(snap["velo"], atoms.arrays["velo"])
                self.assertEqual(len(read_frames(path)), len(TIMES))

    def test_structure_reads_the_frames(self):
        # vibroshear.snapshot_structure on the real trajectories (masses and momenta among
        # the columns): a row per file, every frame of it measured, its 150 grains.
        path = os.path.join(self.folder, "p1_f0.5_A1_r0.xyz")
        csv_path = os.path.join(self.tmp.name, "profiles.csv")
        proc = subprocess.run([sys.executable, "-m", "vibroshear.snapshot_structure", path, self.dispersed,
                               "--frames", "all", "--csv", csv_path], capture_output=True, text=True, timeout=300)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        self.assertTrue(os.path.getsize(csv_path) > 0)
        rows = [line.split("|") for line in proc.stdout.splitlines() if line.startswith("| p1_")]
        self.assertEqual([r[1].strip() for r in rows], ["p1_f0.5_A1_r0.xyz", "p1_f0_A0_r0.xyz"])
        self.assertEqual([r[2].strip() for r in rows], [str(len(TIMES)), "1"])  # frames
        self.assertEqual([r[3].strip() for r in rows], ["150", "150"])  # grains

    def test_render_draws_the_last_frame(self):
        out = os.path.join(self.tmp.name, "snap.png")
        proc = subprocess.run([sys.executable, "-m", "vibroshear.render_snapshot",
                               os.path.join(self.folder, "p1_f0.5_A1_r0.xyz"), "--out", out, "--dpi", "60"],
                              capture_output=True, text=True, timeout=300)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        self.assertTrue(os.path.getsize(out) > 0)


if __name__ == "__main__":
    unittest.main()
