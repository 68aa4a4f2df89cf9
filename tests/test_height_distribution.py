"""vibroshear.height_distribution: LAMMPS series of known shape (their statistics by hand,
the time step from the name), a real tiny sweep's series against its own /jobs H_mean,
and bad inputs refused by name."""
import csv
import gzip
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import tiny_sweep
import vibroshear
import vibroshear.height_distribution as hd

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = "vibroshear.height_distribution"


def write_series(path, H):
    text = "# Time-averaged data for fix avg\n# TimeStep v_H v_mu\n" + "".join(
        f"{50 * (i + 1)} {h:.6f} 0.01\n" for i, h in enumerate(H))
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "wt") as fh:
        fh.write(text)


def run_tool(*args):
    return subprocess.run([sys.executable, "-m", TOOL, *args], capture_output=True, text=True)


class LammpsSeries(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_statistics_by_hand(self):
        # 1000 samples: collapsed (H = 14) for the first 200 and samples 500-599, else 60:
        # two excursions, collapsed fraction 0.3, mean 0.3 * 14 + 0.7 * 60.
        H = np.full(1000, 60.0)
        H[:200] = 14.0
        H[500:600] = 14.0
        a = os.path.join(self.d, "lammps_spec_mup0.5_p10_f1_A1_seed1.txt")
        b = os.path.join(self.d, "lammps_spec_mup0.5_p10_f1_A1_dt100_seed2.txt.gz")
        write_series(a, H)
        write_series(b, np.full(2000, 30.0))  # never collapsed, twice the samples at half the step
        out = os.path.join(self.d, "runs.csv")
        r = run_tool(a, b, "--csv", out, "--png", os.path.join(self.d, "h.png"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("## H at p = 10, f = 1, A = 1", r.stdout)
        with open(out) as fh:
            rows = {row["run"]: row for row in csv.DictReader(fh)}
        one, two = rows["spec seed 1"], rows["spec seed 2"]
        self.assertEqual((one["ensemble"], two["ensemble"]), ("LAMMPS t_c/50", "LAMMPS t_c/100"))
        self.assertAlmostEqual(float(one["collapsed"]), 0.3, places=6)
        self.assertAlmostEqual(float(one["H_mean"]), 0.3 * 14 + 0.7 * 60, places=4)
        self.assertAlmostEqual(float(one["H_excursion"]), 60.0, places=4)
        self.assertAlmostEqual(float(two["collapsed"]), 0.0)
        # The time step of shear_vib.in at p = 10: t_c = 5.086e-3 d/V; 50 steps a sample.
        dt = hd.lammps_dt(10.0, 50)
        self.assertAlmostEqual(dt * 50, 5.0858e-3, delta=2e-6)
        self.assertAlmostEqual(float(one["window"]), 1000 * 50 * dt, places=4)
        self.assertAlmostEqual(float(two["window"]), float(one["window"]), places=4)  # the same time
        self.assertAlmostEqual(float(one["excursions_per_10"]), 2 * 10 / float(one["window"]), places=3)
        self.assertTrue(os.path.getsize(os.path.join(self.d, "h.png")) > 0)

    def test_regenerative_cycles_by_hand(self):
        # Cycles of two kinds, A (10 samples at 60, then 5 collapsed at 14) and B (20 at
        # 100, then 5 at 14), as A B A B A B after a collapsed start, and a rise at the end
        # to close the last cycle: six complete cycles.
        A = [60.0] * 10 + [14.0] * 5
        B = [100.0] * 20 + [14.0] * 5
        H = [14.0] * 3 + (A + B) * 3 + [60.0]
        path = os.path.join(self.d, "lammps_spec_mup0.5_p10_f1_A1_seed3.txt")
        write_series(path, H)
        dt = 50 * hd.lammps_dt(10.0, 50)
        run = {"t": dt * np.arange(1, len(H) + 1), "H": np.array(H)}
        cs = hd.cycles(run, 20.0)
        self.assertEqual(len(cs), 6)
        c = hd.regenerative(cs)
        YA, TA, YB, TB = (600 + 70) * dt, 15 * dt, (2000 + 70) * dt, 25 * dt
        m = (YA + YB) / (TA + TB)
        self.assertAlmostEqual(c["H"], m, places=9)
        d = np.array([YA - m * TA, YB - m * TB] * 3)
        self.assertAlmostEqual(c["H_se"], math.sqrt(np.var(d, ddof=1) / 6) / (0.5 * (TA + TB)), places=9)
        self.assertAlmostEqual(c["peak"], 80.0)
        self.assertAlmostEqual(c["peak_se"], float(np.std([60, 100] * 3, ddof=1)) / math.sqrt(6), places=9)
        # The same series twice, as two ensembles at two time steps: identical, "agree".
        other = os.path.join(self.d, "lammps_spec_mup0.5_p10_f1_A1_dt100_seed3.txt")
        write_series(other, [h for h in H for _ in range(2)])
        r = run_tool(path, other)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("| LAMMPS t_c/100 | 6 |", r.stdout)
        self.assertIn("0.0, agree", r.stdout)
        self.assertEqual(hd.regenerative(cs[:1])["n"], 1)
        self.assertTrue(math.isnan(hd.regenerative(cs[:1])["H_se"]))  # one cycle: no error

    def test_the_band_ignores_the_vibration(self):
        # A collapsed layer whose H swings by +-2.5 d about the threshold with the vibrating
        # plane, then one real excursion to 80 d and back: one rise with the band, one per
        # swing without it.
        swing = 20.0 + 2.5 * np.sin(2 * np.pi * np.arange(400) / 40.0)
        H = np.concatenate([swing, np.full(50, 80.0), swing])
        self.assertEqual(len(hd.rises(H, 20.0, 5.0)), 1)
        self.assertEqual(hd.rises(H, 20.0, 5.0)[0], 400)
        self.assertGreater(len(hd.rises(H, 20.0, 0.0)), 15)
        r = run_tool(os.path.join(self.d, "lammps_spec_mup0.5_p10_f1_A1_seed1.txt"), "--band", "-1")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--band must be a height of at least 0, got -1", r.stderr)

    def assert_pair_refused(self, second, message):
        # A series at p = 10, f = 1, A = 1, mu_p = 0.5, and a second one that may not join it.
        paths = [os.path.join(self.d, name) for name in ("lammps_spec_mup0.5_p10_f1_A1_seed1.txt", second)]
        for path in paths:
            write_series(path, np.full(10, 20.0))
        r = run_tool(*paths)
        self.assertEqual(r.returncode, 2)
        self.assertIn(message, r.stderr)

    def test_another_state_point_refused(self):
        self.assert_pair_refused("lammps_spec_mup0.5_p1_f1_A1_seed1.txt",
                                 "is at p=1 f=1 A=1, not at the state point p=10 f=1 A=1")

    def test_another_law_refused(self):
        self.assert_pair_refused("lammps_spec_mup0_p10_f1_A1_seed2.txt", "differ in the LAMMPS mu_p: 0.0 against 0.5")

    def test_another_start_refused(self):
        # A dilated start (START=dilated, H0=160) is an ensemble of its own.
        self.assert_pair_refused("lammps_spec_mup0.5_p10_f1_A1_dilated_H0160_seed2.txt",
                                 "differ in the LAMMPS H0: 160.0 against 26.0")

    def test_bad_inputs_named(self):
        bad = os.path.join(self.d, "series.txt")
        write_series(bad, np.full(10, 20.0))
        r = run_tool(bad)
        self.assertEqual(r.returncode, 2)
        self.assertIn("not a reference.sh series name", r.stderr)
        r = run_tool(os.path.join(self.d, "lammps_spec_mup0.5_p10_f1_A1_seed9.txt"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("does not exist", r.stderr)
        r = run_tool(bad, "--collapsed", "-1")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--collapsed must be a positive height, got -1", r.stderr)
        r = run_tool(bad, "--select", "dt_fraction=fine")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--select 'dt_fraction=fine': the value 'fine' is not a number", r.stderr)
        r = run_tool(bad, "--point", "10,1")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--point must be p,f,A (three numbers), got '10,1'", r.stderr)


class RealSweep(tiny_sweep.SweptOnce):
    def test_several_points_need_one_chosen(self):
        r = run_tool(self.h5)
        self.assertEqual(r.returncode, 2)
        self.assertIn("vibrated state points: choose one with --point p,f,A", r.stderr)

    def test_another_scene_refused_another_step_kept_apart(self):
        _, stiff = tiny_sweep.run(self.tmp.name, "stiff", lambda c: c["scene"].update(stiffness=2e3))
        r = run_tool(self.h5, stiff, "--point", "4,0.5,1")
        self.assertEqual(r.returncode, 2)
        self.assertIn("differ in scene. stiffness: 2000.0 against 1000.0", r.stderr)
        _, fine = tiny_sweep.run(self.tmp.name, "fine", lambda c: c["scene"].update(dt_fraction=0.01))
        r = run_tool(self.h5, fine, "--point", "4,0.5,1")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("| vibroshear t_c/50 | 2 |", r.stdout)
        self.assertIn("| vibroshear t_c/100 | 1 |", r.stdout)
        # and against LAMMPS series of another mu_p: a warning, not a refusal
        lmp = os.path.join(self.tmp.name, "lammps_spec_mup0.5_p4_f0.5_A1_seed1.txt")
        write_series(lmp, np.full(100, 20.0))
        r = run_tool(self.h5, lmp, "--point", "4,0.5,1")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("vibroshear's scene.friction is 0, LAMMPS's mu_p 0.5", r.stderr)

    def test_series_mean_is_the_jobs_H(self):
        vr = vibroshear
        out = os.path.join(self.tmp.name, "runs.csv")
        r = run_tool(self.h5, "--point", "4,0.5,1", "--csv", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        res = vr.load(self.h5)
        jobs = res.jobs
        rows = [i for i in range(jobs.n) if (jobs["p"][i], jobs["f"][i], jobs["A"][i]) == (4.0, 0.5, 1.0)]
        with open(out) as fh:
            got = {row["run"]: float(row["H_mean"]) for row in csv.DictReader(fh)}
        self.assertEqual(len(got), 2)  # the two replicas
        for i in rows:
            key = f"tiny.h5 r{int(jobs['replica'][i])}"
            self.assertTrue(math.isclose(got[key], float(np.mean(res.series(i)["H"])), rel_tol=1e-5), key)
            # the window's H_mean is over the whole window's samples
            self.assertTrue(math.isclose(got[key], float(jobs["H_mean"][i]), rel_tol=1e-3), key)


if __name__ == "__main__":
    unittest.main()
