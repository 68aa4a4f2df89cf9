"""Tests of vibroshear.snapshot_structure on synthetic snapshots whose answers are known.

An fcc crystal gives the averaged bond order of fcc (0.575) inside it, an hcp one hcp's
(0.485), a dense disordered packing a low one; a linear velocity profile spreads the shear over the layer and a step
concentrates it; the slip at a plane is the grains' own speed there; bad input is named.

    /usr/bin/python3 tests/test_snapshot_structure.py [-v]
"""

import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = "vibroshear.snapshot_structure"
import vibroshear.snapshot_structure as ss  # noqa: E402


def write_snapshot(path, grains, velocities, box, H, frames=1, velo=True):
    """A trajectory of `frames` identical frames: the grains, a square lattice of wall
    spheres at z = 0 (at rest) and at z = H (moving at V = 1 along x)."""
    Lx, Ly = box
    walls = [(x + 0.5, y + 0.5) for x in range(int(Lx)) for y in range(int(Ly))]
    with open(path, "w") as fh:
        for f in range(frames):
            n = len(grains) + 2 * len(walls)
            props = "species:S:1:pos:R:3:radius:R:1" + (":velo:R:3" if velo else "")
            fh.write("%d\n" % n)
            fh.write('Lattice="%g 0 0 0 %g 0 0 0 %g" Origin="0 0 -0.5" Properties=%s Time=%g pbc="T T F"\n'
                     % (Lx, Ly, H + 1.0, props, 300.0 + f))

            def line(s, p, v):
                text = "%s %.10f %.10f %.10f 0.5" % (s, p[0], p[1], p[2])
                return text + (" %.10f %.10f %.10f\n" % tuple(v) if velo else "\n")
            for p, v in zip(grains, velocities):
                fh.write(line("Si", p, v))
            for x, y in walls:
                fh.write(line("B", (x, y, 0.0), (0.0, 0.0, 0.0)))
            for x, y in walls:
                fh.write(line("Ti", (x, y, H), (1.0, 0.0, 0.0)))


def fcc(cells, a):
    """An fcc block of cells^3 cubic cells of side a (nearest neighbours a / sqrt 2)."""
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    pts = [(np.array([i, j, k]) + b) * a for i in range(cells) for j in range(cells) for k in range(cells) for b in basis]
    return np.array(pts)


def hcp(nx, ny, layers):
    """An hcp block (nearest neighbours 1 d): close-packed layers ABAB... along z."""
    c = math.sqrt(8.0 / 3.0)
    pts = []
    for k in range(layers):
        for j in range(2 * ny):
            for i in range(nx):
                x = i + 0.5 * (j % 2) + 0.5 * (k % 2)
                y = j * math.sqrt(3.0) / 2.0 + (math.sqrt(3.0) / 6.0 if k % 2 else 0.0)
                pts.append((x, y, 1.0 + k * c / 2.0))
    return np.array(pts), (float(nx), ny * math.sqrt(3.0))


def dense_packing(box, height, phi=0.62, seed=2, sweeps=300):
    """A dense disordered packing: random points at packing fraction phi, their overlaps
    relaxed by moving each pair apart (a quench, too fast for order to form), between
    z = 1 and 1 + height."""
    rng = np.random.default_rng(seed)
    Lx, Ly = box
    n = int(phi * Lx * Ly * height / (math.pi / 6.0))
    p = np.column_stack([rng.uniform(0, Lx, n), rng.uniform(0, Ly, n), rng.uniform(1.5, 0.5 + height, n)])
    for _ in range(sweeps):
        pairs, d = ss.bond_pairs(p, box, 1.0)
        r = np.linalg.norm(d, axis=1)
        push = ((1.0 - r) / np.maximum(r, 1e-12))[:, None] * d * 0.5
        move = np.zeros_like(p)
        np.add.at(move, pairs[:, 0], -push)
        np.add.at(move, pairs[:, 1], push)
        p += move
        p[:, 2] = np.clip(p[:, 2], 1.5, 0.5 + height)
    return p


class StructureTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.dir, name)

    def test_fcc_crystal_has_the_bond_order_of_fcc(self):
        a = math.sqrt(2.0)
        cells = 6
        pts = fcc(cells, a) + np.array([0.0, 0.0, 1.0])
        box = (cells * a, cells * a)
        H = pts[:, 2].max() + 1.0
        # The bond order of the grains with a whole shell of neighbours (away from the
        # top and bottom faces; periodic in x and y).
        q6bar, count = ss.averaged_q6(pts, box, 1.3)
        inner = (pts[:, 2] > 1.0 + 1.5 * a) & (pts[:, 2] < H - 1.0 - 1.5 * a)
        self.assertTrue(np.all(count[inner] == 12))
        self.assertAlmostEqual(float(np.mean(q6bar[inner])), 0.5745, delta=0.002)
        self.assertLess(float(np.std(q6bar[inner])), 1e-9)
        # Through the file, as a user runs it: almost every grain crystal-like.
        snap = self.path("fcc.xyz")
        write_snapshot(snap, pts, np.zeros_like(pts), box, H)
        summary, _ = ss.analyse(snap, cutoff=1.3, solid=0.4)
        self.assertEqual(summary["N"], len(pts))
        self.assertGreater(summary["solid_fraction"], 0.9)

    def test_hcp_crystal_has_the_bond_order_of_hcp(self):
        pts, box = hcp(8, 5, 14)
        q6bar, count = ss.averaged_q6(pts, box, 1.3)
        c = math.sqrt(8.0 / 3.0)
        inner = (pts[:, 2] > 1.0 + 1.5 * c) & (pts[:, 2] < pts[:, 2].max() - 1.5 * c)
        self.assertGreater(int(inner.sum()), 100)
        self.assertTrue(np.all(count[inner] == 12))
        self.assertAlmostEqual(float(np.mean(q6bar[inner])), 0.4848, delta=0.002)

    def test_dense_disordered_packing_is_not_crystal_like(self):
        box = (8.0, 8.0)
        pts = dense_packing(box, 8.0)
        q6bar, count = ss.averaged_q6(pts, box, 1.3)
        inner = (pts[:, 2] > 2.5) & (pts[:, 2] < 7.5)
        self.assertGreater(float(np.mean(count[inner])), 10.0)  # as dense as a packing at rest
        self.assertLess(float(np.mean(q6bar[inner])), 0.25)
        self.assertLess(float(np.mean(q6bar[inner] > 0.4)), 0.02)

    def test_bond_order_does_not_depend_on_the_periodic_image(self):
        a = math.sqrt(2.0)
        pts = fcc(5, a) + np.array([0.0, 0.0, 1.0])
        box = (5 * a, 5 * a)
        q1, _ = ss.averaged_q6(pts, box, 1.3)
        shifted = pts + np.array([3.3 * box[0], -2.0 * box[1], 0.0])
        q2, _ = ss.averaged_q6(shifted, box, 1.3)
        np.testing.assert_allclose(q1, q2, atol=1e-12)

    def velocity_case(self, profile):
        box = (10.0, 10.0)
        pts = dense_packing(box, 9.0, seed=3)
        lo, hi = pts[:, 2].min(), pts[:, 2].max()
        s = (pts[:, 2] - lo) / (hi - lo)
        vel = np.zeros_like(pts)
        vel[:, 0] = profile(s)
        snap = self.path("v.xyz")
        write_snapshot(snap, pts, vel, box, 11.0, frames=2)
        return ss.analyse(snap, frames="all", bin_width=0.1)

    def test_uniform_shear_spreads_over_the_layer(self):
        summary, prof = self.velocity_case(lambda s: s)
        self.assertEqual(summary["frames"], 2)
        h = summary["grain_height"]
        self.assertAlmostEqual(summary["shear_extent"], 0.8 * (1.0 - 1.0 / h), delta=0.03)
        self.assertLess(summary["slip_bottom"], 0.12)
        # The slab profile is the linear one.
        have = prof["grains"] > 0.5
        self.assertTrue(np.all(np.diff(prof["vx"][have][::10]) > 0))

    def test_a_band_concentrates_the_shear_and_slip_is_measured(self):
        summary, _ = self.velocity_case(lambda s: np.where(s < 0.5, 0.3, 1.0))
        self.assertLess(summary["shear_extent"], 0.15)
        self.assertAlmostEqual(summary["slip_bottom"], 0.3, places=9)
        self.assertAlmostEqual(summary["slip_top"], 0.0, places=9)
        self.assertTrue(math.isfinite(summary["z10"]))
        self.assertLess(summary["z10"], summary["z90"])

    def test_command_line_tables_csv_figure_and_errors(self):
        box = (8.0, 8.0)
        pts = dense_packing(box, 6.0, seed=5)
        vel = np.zeros_like(pts)
        vel[:, 0] = (pts[:, 2] - 1.0) / 6.0
        snap = self.path("a.xyz")
        write_snapshot(snap, pts, vel, box, 8.0, frames=3)
        csv_path, png = self.path("a.csv"), self.path("a.png")
        out = subprocess.run([sys.executable, "-m", TOOL, snap, snap, "--frames", "0,-1", "--csv", csv_path, "--out", png,
                              "--labels", "one,two"], capture_output=True, text=True)
        self.assertEqual(out.returncode, 0, out.stderr)
        rows = [ln for ln in out.stdout.splitlines() if ln.startswith("| one") or ln.startswith("| two")]
        self.assertEqual(len(rows), 2)
        self.assertIn("| 2 | %d |" % len(pts), rows[0])
        with open(csv_path) as fh:
            header = fh.readline().strip()
        self.assertEqual(header, "file,z,n,vx_over_V,q6bar,grains,vx_over_V_1d,q6bar_1d")
        with open(png, "rb") as fh:
            self.assertEqual(fh.read(8), b"\x89PNG\r\n\x1a\n")
        # Errors name what is wrong.
        bad = subprocess.run([sys.executable, "-m", TOOL, snap, "--frames", "7"], capture_output=True, text=True)
        self.assertEqual(bad.returncode, 2)
        self.assertIn("no frame 7 (the file has 3)", bad.stderr)
        novel = self.path("novel.xyz")
        write_snapshot(novel, pts, vel, box, 8.0, velo=False)
        bad = subprocess.run([sys.executable, "-m", TOOL, novel], capture_output=True, text=True)
        self.assertEqual(bad.returncode, 2)
        self.assertIn("no velocities", bad.stderr)
        bad = subprocess.run([sys.executable, "-m", TOOL, snap, "--cutoff", "5"], capture_output=True, text=True)
        self.assertEqual(bad.returncode, 2)
        self.assertIn("--cutoff 5 d is not below half the box", bad.stderr)
        bad = subprocess.run([sys.executable, "-m", TOOL, snap, "--labels", "x,y"], capture_output=True, text=True)
        self.assertEqual(bad.returncode, 2)
        self.assertIn("--labels has 2 labels for 1 files", bad.stderr)


if __name__ == "__main__":
    unittest.main()
