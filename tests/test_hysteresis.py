"""vibroshear.hysteresis: a run's branches, the pooled per-branch statistics, where both
branches live and their residence times, on constructed series; and the command on two
tiny sweeps with time series, one started dense, one dilated and one kicked.

    PYTHONPATH=tools /usr/bin/python3 tests/test_hysteresis.py [-v]
"""
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from vibroshear import hysteresis as hy
from vibroshear.branches import DENSE, DILATED

import tiny_sweep


def series(switch_at=None, back_at=None, T=200.0, dense=15.0, dilated=60.0, step=0.05):
    """H(t) dense until switch_at, dilated until back_at, dense after; mu 0.1 dense, 0.02
    dilated; a small alternating wiggle so that each branch has a known spread."""
    t = np.arange(0, T, step)
    on = np.zeros(len(t), dtype=bool)
    if switch_at is not None:
        on = t >= switch_at
        if back_at is not None:
            on &= t < back_at
    wiggle = np.where(np.arange(len(t)) % 2 == 0, 1.0, -1.0)
    H = np.where(on, dilated + 3 * wiggle, dense + 0.3 * wiggle)
    mu = np.where(on, 0.02, 0.1)
    return {"t": t, "H": H, "mu": mu}


class ByHand(unittest.TestCase):
    def test_a_run_that_switches_once(self):
        r = hy.run_record(series(switch_at=80.0), f=0.0, H_star=24.0, smooth=1.0)
        self.assertEqual(r["end"], DILATED)
        self.assertEqual(r["switches"], 1)
        self.assertAlmostEqual(r["first_switch"], 80.0, delta=1.0)
        self.assertAlmostEqual(r["dilated_share"], 0.6, delta=0.01)
        mu, H, sH = hy.pooled([r], "dense")
        self.assertAlmostEqual(mu, 0.1, places=9)
        self.assertAlmostEqual(H, 15.0, delta=0.05)
        self.assertAlmostEqual(sH, 0.3 / 15.0, delta=0.003)
        mu, H, sH = hy.pooled([r], "dilated")
        # the samples near the switch, which the smoothing may put on either side, are left out
        self.assertAlmostEqual(mu, 0.02, places=9)
        self.assertAlmostEqual(sH, 3.0 / 60.0, delta=0.003)

    def test_a_run_that_stays(self):
        r = hy.run_record(series(), f=0.2, H_star=24.0)
        self.assertEqual(r["end"], DENSE)
        self.assertEqual(r["switches"], 0)
        self.assertTrue(math.isnan(r["first_switch"]))
        self.assertTrue(all(math.isnan(x) for x in hy.pooled([r], "dilated")))

    def test_residence_counts_exits_not_cuts(self):
        a = hy.run_record(series(switch_at=50.0, back_at=120.0), f=0.0, H_star=24.0, smooth=1.0)
        b = hy.run_record(series(), f=0.0, H_star=24.0, smooth=1.0)
        time, exits = hy.residence([a, b], DENSE)
        self.assertAlmostEqual(time, 50 + 80 + 200, delta=1.0)
        self.assertEqual(exits, 1)     # a left the dense branch once; its last stay and b are cut
        time, exits = hy.residence([a, b], DILATED)
        self.assertAlmostEqual(time, 70, delta=1.0)
        self.assertEqual(exits, 1)

    def test_both_branches_live_where_each_is_held_long_enough(self):
        star = 24.0
        rows = []
        for u, dense_start, dilated_start in ((3.0, series(), series(switch_at=10.0)),        # dilated one gas
                                              (10.0, series(), series(switch_at=0.0)),        # both hold
                                              (30.0, series(switch_at=20.0), series(switch_at=0.0))):
            for start, s in (("dense", dense_start), ("dilated", dilated_start)):
                rec = hy.run_record(s, f=0.0, H_star=star, smooth=1.0)
                rows.append(hy.point_row(10.0, 1.0, u / (2 * math.pi), u, start, [rec], star))
        summary = hy.pressure_summary(rows, min_stay=50.0)
        self.assertEqual(len(summary), 1)
        # u = 3: the dilated-started run is dense for only 10 d/V, then gas for 190: both live.
        # u = 10: each start stays on its own branch. u = 30: dense for only 20 d/V.
        self.assertEqual(summary[0]["both"], [3.0, 10.0])
        lines = hy.summary_lines(summary, 50.0)
        self.assertIn("p = 10: both branches live", lines[0])
        self.assertIn("at u = 3, 10 (of 3, 10, 30)", lines[0])
        # a pressure with one branch only says so
        none = hy.pressure_summary([r for r in rows if r["start"] == "dense" and r["u"] < 20], 50.0)
        self.assertIn("no u with a stay", hy.summary_lines(none, 50.0)[0])

    def test_a_landing_that_settles_in_the_band_does_not_make_a_branch_live(self):
        # A dilute start bursts at 60 d for 30 d/V, then settles at 25 d for 170 d/V, inside
        # H* = 24 +- 10 %: its one stay keeps the dilated label for the whole window and its
        # mean H (31.4 d) is above H*, but its smoothed H is beyond the band for only about
        # 30 d/V: the dilated branch does not live 50 d/V, and beside a dense run the point
        # has one branch.
        star = 24.0
        landing = series(switch_at=0.0, back_at=30.0, dense=25.0)
        rec = hy.run_record(landing, f=0.0, H_star=star, smooth=1.0)
        self.assertEqual([st["branch"] for st in rec["stays"]], [DILATED])
        self.assertTrue(rec["stays"][0]["holds"])
        self.assertAlmostEqual(rec["stays"][0]["length"], 200.0, delta=0.1)
        self.assertAlmostEqual(rec["stays"][0]["clear"], 30.0, delta=1.0)
        calm = hy.run_record(series(), f=0.0, H_star=star, smooth=1.0)
        rows = [hy.point_row(100.0, 1.0, 0.5, 30.0, "dense", [calm], star),
                hy.point_row(100.0, 1.0, 0.5, 30.0, "dilated", [rec], star)]
        self.assertEqual(hy.pressure_summary(rows, min_stay=50.0)[0]["both"], [])
        self.assertEqual(hy.pressure_summary(rows, min_stay=25.0)[0]["both"], [30.0])

    def test_a_layer_settled_inside_the_band_is_not_a_branch(self):
        # Started above the band (H 60 for 5 d/V), it settles at 22 d, inside H* = 24 +- 10 %:
        # the classification keeps "dilated", but its stay's mean H is below H*, so it is no
        # second branch beside a run that stays dense at 22 d too.
        star = 24.0
        settled = series(switch_at=0.0, back_at=5.0, dense=22.0)
        rec = hy.run_record(settled, f=0.0, H_star=star, smooth=1.0)
        self.assertEqual(rec["end"], DILATED)
        self.assertFalse(rec["stays"][-1]["holds"])
        self.assertEqual(len(rec["stays"]), 1)
        self.assertAlmostEqual(rec["stays"][0]["H_mean"], (5 * 60 + 195 * 22) / 200, delta=0.05)
        calm = hy.run_record(series(dense=22.0), f=0.0, H_star=star, smooth=1.0)
        rows = [hy.point_row(1.0, 1.0, 0.5, 3.0, "dense", [calm], star),
                hy.point_row(1.0, 1.0, 0.5, 3.0, "dilated", [rec], star)]
        self.assertEqual(hy.pressure_summary(rows, min_stay=50.0)[0]["both"], [])


class FakePoints:
    """The columns reference_points reads, for a stand-in results file."""
    def __init__(self, **cols):
        self.cols = {k: np.asarray(v, dtype=float) for k, v in cols.items()}

    def __getitem__(self, key):
        return self.cols[key]


class FakeResults:
    def __init__(self, **cols):
        self.points = FakePoints(**cols)


class PooledReferences(unittest.TestCase):
    def test_a_drifting_reference_weighs_little(self):
        # A dense start's steady reference (12.28 +- 0.005 d) and a dilute gas start's, whose
        # window includes its fall from 160 d (13.36 +- 0.5 d): H* follows the steady one.
        dense = FakeResults(p=[100, 100], f=[0, 1], H_mean=[12.28, 15.0], H_err=[0.005, 0.1])
        gas = FakeResults(p=[100, 100], f=[0, 1], H_mean=[13.36, 16.0], H_err=[0.5, 0.1])
        pooled = hy.pooled_references([dense, gas])[100]
        self.assertAlmostEqual(pooled, (12.28 / 0.005**2 + 13.36 / 0.5**2) / (1 / 0.005**2 + 1 / 0.5**2), places=9)
        self.assertLess(abs(pooled - 12.28), 0.001)
        # equal errors: the plain mean; an error that is not finite: the plain mean too
        other = FakeResults(p=[100], f=[0], H_mean=[12.50], H_err=[0.005])
        self.assertAlmostEqual(hy.pooled_references([dense, other])[100], 12.39, places=9)
        blind = FakeResults(p=[100], f=[0], H_mean=[13.36], H_err=[float("nan")])
        self.assertAlmostEqual(hy.pooled_references([dense, blind])[100], (12.28 + 13.36) / 2, places=9)
        # a pressure only one file has keeps that file's reference
        lone = FakeResults(p=[10], f=[0], H_mean=[12.3], H_err=[0.01])
        self.assertEqual(hy.pooled_references([dense, lone]), {10: 12.3, 100: 12.28})


class RealSweeps(unittest.TestCase):
    def test_two_starts_and_the_figure(self):
        def edit(start):
            def change(cfg):
                cfg["run"]["replicas"] = 2
                cfg["run"]["start"] = start
                cfg["grid"]["pressure"] = [1]
                cfg["grid"]["amplitude"] = [1]
                cfg["output"] = {"time_series": True, "snapshots": [1.5]}
                if start == "kicked":
                    cfg["run"]["transient"] = 2.3   # not whole periods: the restart kicks the plane
            return change

        with tempfile.TemporaryDirectory() as d:
            _, dense = tiny_sweep.run(d, "dense", edit("dense"))
            _, dilated = tiny_sweep.run(d, "dilated", edit("dilated"))
            _, kicked = tiny_sweep.run(d, "kicked", edit("kicked"))
            png, series_png = os.path.join(d, "hysteresis.png"), os.path.join(d, "series.png")
            run = subprocess.run([sys.executable, "-m", "vibroshear.hysteresis", dense, dilated, kicked, "--markdown",
                                  "--figure", png, "--series-figure", series_png, "--p", "1", "--u", "3", "--tail", "1"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            lines = run.stdout.strip().splitlines()
            main = lines[:lines.index("Each run over the last 1 d/V of its window:")]
            table = [line for line in main if line.startswith("| 1 |")]
            self.assertEqual(len(table), 3)                  # the vibrated point, once per start
            self.assertEqual(sorted(line.split(" | ")[2] for line in table), ["dense", "dilated", "kicked"])
            self.assertTrue(any(line.startswith("- p = 1: ") for line in lines))
            # --tail: each point's runs over the window's last 1 d/V, once per start, one value a run
            self.assertIn("Each run over the last 1 d/V of its window:", lines)
            tail = lines[lines.index("Each run over the last 1 d/V of its window:"):]
            tail_rows = [line for line in tail if line.startswith("| 1 |")]
            self.assertEqual(len(tail_rows), 3)
            for line in tail_rows:
                cells = [c.strip() for c in line.strip("|").split("|")]
                self.assertEqual(cells[3], "2")
                self.assertEqual([len(c.split(", ")) for c in cells[4:7]], [2, 2, 2])
                self.assertTrue(all(float(x) > 0 for x in cells[4].split(", ")))
            self.assertGreater(os.path.getsize(png), 10000)
            self.assertGreater(os.path.getsize(series_png), 20000)
            self.assertIn("wrote %s (p = 1, u = 3.14)" % series_png, run.stderr)
            run = subprocess.run([sys.executable, "-m", "vibroshear.hysteresis", dense, "--series-figure", series_png],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 2)
            self.assertIn("--series-figure needs --p and --u", run.stderr)
            # bad options are refused by name
            run = subprocess.run([sys.executable, "-m", "vibroshear.hysteresis", dense, "--min-stay", "-1"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 2)
            self.assertIn("--min-stay must be >= 0", run.stderr)
            run = subprocess.run([sys.executable, "-m", "vibroshear.hysteresis", dense, "--tail", "0"],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 2)
            self.assertIn("--tail must be > 0 d/V, got 0.0", run.stderr)


if __name__ == "__main__":
    unittest.main()
