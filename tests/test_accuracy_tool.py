"""Tests of vibroshear.accuracy on results files crafted with h5py: a stiffness ladder at
two state points (known mu, errors, wall_time), a second file (a dt ladder), and the
error paths (no /points, no setting that varies).

    PYTHONPATH=tools /usr/bin/python3 tests/test_accuracy_tool.py [-v]
"""

import csv
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = "vibroshear.accuracy"
PHASE_ENUM = {"none": -1, "no_weakening": 0, "weakening": 1, "superlubric": 2, "undetermined": 3}
STATUS_ENUM = {"ok": 0, "drifting": 1, "failed": 2}


import vibroshear.accuracy as acc  # noqa: E402

# One state point per key; per setting (stiffness, dt_fraction, particles, production):
# mu, mu_err, H, H_err, sigma, sigma_err, wall_time (s, replicas summed).
STIFFNESS_LADDER = {
    (1.0, 0.0, 0.0): [
        ((1e2, 0.02, 800, 100), 0.150, 0.004, 11.0, 0.02, 0.010, 0.001, 10.0),
        ((1e3, 0.02, 800, 100), 0.196, 0.004, 12.0, 0.02, 0.011, 0.001, 30.0),
        ((1e4, 0.02, 800, 100), 0.204, 0.004, 12.5, 0.02, 0.012, 0.001, 100.0),
        ((1e5, 0.02, 800, 100), 0.200, 0.003, 12.6, 0.02, 0.012, 0.001, 320.0),
    ],
    (1.0, 0.3, 1.0): [
        ((1e2, 0.02, 800, 100), float("nan"), float("nan"), float("nan"), float("nan"),
         float("nan"), float("nan"), 4.0),   # failed: no replica finished
        ((1e3, 0.02, 800, 100), 0.080, 0.002, 14.0, 0.05, 0.080, 0.004, 30.0),
        ((1e4, 0.02, 800, 100), 0.058, 0.002, 13.1, 0.05, 0.070, 0.004, 100.0),
        ((1e5, 0.02, 800, 100), 0.056, 0.002, 13.0, 0.05, 0.069, 0.004, 320.0),
    ],
}
DT_LADDER = {
    (1.0, 0.0, 0.0): [
        ((1e4, 0.05, 800, 100), 0.203, 0.004, 12.5, 0.02, 0.012, 0.001, 40.0),
        ((1e4, 0.02, 800, 100), 0.204, 0.004, 12.5, 0.02, 0.012, 0.001, 100.0),
        ((1e4, 0.01, 800, 100), 0.205, 0.004, 12.5, 0.02, 0.012, 0.001, 200.0),
    ],
}


def write_results(path, ladder, replicas=3, with_points=True, with_settings=True, walls=None):
    """A results file in the layout of results_schema/ (the columns the tool reads)."""
    prow = []
    for (p, f, A), settings in ladder.items():
        for s in settings:
            prow.append(((p, f, A), s))
    with h5py.File(path, "w") as h5:
        h5.attrs["program"] = "vibroshear"
        h5.attrs["version"] = "test"
        h5.attrs["layout_version"] = 1
        status_t = h5py.enum_dtype(STATUS_ENUM, basetype="i1")
        phase_t = h5py.enum_dtype(PHASE_ENUM, basetype="i1")
        n = len(prow)
        jobs = h5.create_group("jobs")
        cols = {k: [] for k in ("p", "f", "A", "mu", "mu_err", "point", "replica", "status",
                                "wall_time", "steps", "stiffness", "dt_fraction", "particles",
                                "production")}
        for i, ((p, f, A), (s, mu, mue, H, He, sg, sge, wt)) in enumerate(prow):
            for r in range(replicas):
                cols["p"].append(p); cols["f"].append(f); cols["A"].append(A)
                cols["mu"].append(mu); cols["mu_err"].append(mue)
                cols["point"].append(i); cols["replica"].append(r)
                cols["status"].append(2 if math.isnan(mu) else 0)
                cols["wall_time"].append(wt / replicas)
                cols["steps"].append(int(1000 * wt / replicas))
                for k, v in zip(("stiffness", "dt_fraction", "particles", "production"), s):
                    cols[k].append(v)
        for k, v in cols.items():
            if not with_settings and k in ("stiffness", "dt_fraction", "particles", "production"):
                continue
            if k == "status":
                jobs.create_dataset(k, data=np.array(v, dtype=np.int8), dtype=status_t)
            elif k in ("point", "replica", "steps", "particles"):
                jobs.create_dataset(k, data=np.array(v, dtype=np.int64))
            else:
                jobs.create_dataset(k, data=np.array(v, dtype=float))
        if not with_points:
            return path
        pts = h5.create_group("points")
        get = lambda j: [row[j] for row in prow]  # noqa: E731
        states = get(0)
        sets = get(1)
        pts["p"] = np.array([s[0] for s in states], dtype=float)
        pts["f"] = np.array([s[1] for s in states], dtype=float)
        pts["A"] = np.array([s[2] for s in states], dtype=float)
        fields = ["mu", "mu_err", "H_mean", "H_err", "sigma_H_over_H", "sigma_H_over_H_err",
                  "wall_time"]
        for j, name in enumerate(fields):
            pts[name] = np.array([s[1 + j] for s in sets], dtype=float)
        pts["n_replicas"] = np.full(n, replicas, dtype=np.int64)
        finished = np.array([0 if math.isnan(s[1]) else replicas for s in sets], dtype=np.int64)
        pts["n_finished"] = finished
        pts.create_dataset("status", data=np.where(finished > 0, 0, 2).astype(np.int8),
                           dtype=status_t)
        pts.create_dataset("phase", data=np.zeros(n, dtype=np.int8), dtype=phase_t)
        pts["steps"] = np.array([int(1000 * s[7]) for s in sets], dtype=np.int64)
        if with_settings:
            pts["stiffness"] = np.array([s[0][0] for s in sets], dtype=float)
            pts["dt_fraction"] = np.array([s[0][1] for s in sets], dtype=float)
            pts["particles"] = np.array([s[0][2] for s in sets], dtype=np.int64)
            pts["production"] = np.array([s[0][3] for s in sets], dtype=float)
            pts["auto_stiffness"] = np.zeros(n, dtype=np.int8)
            walls = walls or {}
            pts["wall_nx"] = np.array([walls.get(s[0][2], (12, 8))[0] for s in sets], dtype=np.int64)
            pts["wall_ny"] = np.array([walls.get(s[0][2], (12, 8))[1] for s in sets], dtype=np.int64)
    return path


def run_tool(*args):
    return subprocess.run([sys.executable, "-m", TOOL, *args], capture_output=True, text=True,
                          env=dict(os.environ, MPLBACKEND="Agg"))


class AccuracyToolTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.k_file = write_results(os.path.join(cls.tmp.name, "stiffness.h5"), STIFFNESS_LADDER)
        cls.dt_file = write_results(os.path.join(cls.tmp.name, "dt.h5"), DT_LADDER)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def rows(self, *files, tolerance=0.05, rule="relative"):
        _, rows = acc.analyse(list(files), tolerance, rule)
        return rows

    def find(self, rows, state, stiffness=None, dt=None):
        out = [r for r in rows if r["state"] == state
               and (stiffness is None or r["stiffness"] == stiffness)
               and (dt is None or r["dt_fraction"] == dt)]
        self.assertEqual(len(out), 1)
        return out[0]

    def test_reference_is_the_stiffest(self):
        rows = self.rows(self.k_file)
        refs = [r for r in rows if r["reference"]]
        self.assertEqual(len(refs), 2)
        self.assertTrue(all(r["stiffness"] == 1e5 for r in refs))
        refs = [r for r in self.rows(self.dt_file) if r["reference"]]
        self.assertEqual([r["dt_fraction"] for r in refs], [0.01])   # smallest dt

    def test_distances_and_verdicts(self):
        rows = self.rows(self.k_file)
        r = self.find(rows, (1.0, 0.0, 0.0), stiffness=1e3)
        mu = r["mu"]
        self.assertAlmostEqual(mu["diff"], 0.004, places=12)
        self.assertAlmostEqual(mu["comb"], 0.005, places=12)        # hypot(0.004, 0.003)
        self.assertAlmostEqual(mu["sigmas"], 0.8, places=9)
        self.assertAlmostEqual(mu["rel"], 0.02, places=9)
        self.assertTrue(mu["rel_ok"] and mu["err_ok"] and mu["within"])
        soft = self.find(rows, (1.0, 0.0, 0.0), stiffness=1e2)["mu"]
        self.assertAlmostEqual(soft["diff"], 0.05, places=12)
        self.assertFalse(soft["rel_ok"] or soft["err_ok"])
        H = self.find(rows, (1.0, 0.0, 0.0), stiffness=1e2)["H_mean"]
        self.assertAlmostEqual(H["diff"], 1.6, places=9)
        # the vibrated point: k = 1e3 off by 0.024 = 43 % relative, 8.5 combined errors
        v = self.find(rows, (1.0, 0.3, 1.0), stiffness=1e3)["mu"]
        self.assertAlmostEqual(v["diff"], 0.024, places=12)
        self.assertAlmostEqual(v["sigmas"], 0.024 / math.hypot(0.002, 0.002), places=9)
        self.assertFalse(v["within"])
        failed = self.find(rows, (1.0, 0.3, 1.0), stiffness=1e2)
        self.assertFalse(failed["mu"]["finite"] or failed["mu"]["within"])
        self.assertAlmostEqual(self.find(rows, (1.0, 0.0, 0.0), stiffness=1e4)["cpu"], 100.0)

    def test_rules(self):
        # 1e4 at f = 0: 0.004 off = 2 %, 0.8 combined errors. With T = 0.01 the relative
        # rule refuses it, the errors rule accepts it, both refuses it.
        for rule, expect in (("relative", False), ("errors", True), ("both", False)):
            rows = self.rows(self.k_file, tolerance=0.01, rule=rule)
            mu = self.find(rows, (1.0, 0.0, 0.0), stiffness=1e4)["mu"]
            self.assertEqual(mu["within"], expect, rule)
            # outside T but within 2 combined errors: unresolved, not a departure
            self.assertEqual(mu["verdict"], "yes" if expect else "unresolved", rule)
        rows = self.rows(self.k_file)
        self.assertEqual(self.find(rows, (1.0, 0.0, 0.0), stiffness=1e2)["mu"]["verdict"], "no")
        self.assertEqual(self.find(rows, (1.0, 0.3, 1.0), stiffness=1e2)["mu"]["verdict"],
                         "failed")

    def test_cheapest_within_tolerance(self):
        rows = self.rows(self.k_file)
        best = acc.cheapest(rows, (1.0, 0.0, 0.0), ["mu"])
        self.assertEqual(best["stiffness"], 1e3)      # 2 % off, 30 s; 1e2 is 25 % off
        best = acc.cheapest(rows, (1.0, 0.0, 0.0), ["H_mean"])
        self.assertEqual(best["stiffness"], 1e3)      # 12.0 against 12.6: 4.8 %
        best = acc.cheapest(rows, (1.0, 0.3, 1.0), ["mu"])
        self.assertEqual(best["stiffness"], 1e4)      # 1e3 43 % off, 1e2 failed
        # sigma_H/H at 1e3 is 0.011 against 0.012, 8.3 % off: alone and with all three
        # observables the cheapest is 1e4
        best = acc.cheapest(rows, (1.0, 0.0, 0.0), ["sigma_H_over_H"])
        self.assertEqual(best["stiffness"], 1e4)
        best = acc.cheapest(rows, (1.0, 0.0, 0.0), ["mu", "H_mean", "sigma_H_over_H"])
        self.assertEqual(best["stiffness"], 1e4)
        # two files: for mu the stiffness ladder's 1e3 (30 s) is cheapest, for sigma_H/H
        # the dt ladder's t_c/20 (40 s, against its own reference t_c/100)
        rows = self.rows(self.k_file, self.dt_file)
        best = acc.cheapest(rows, (1.0, 0.0, 0.0), ["mu"])
        self.assertEqual((best["file"], best["stiffness"]), ("stiffness.h5", 1e3))
        best = acc.cheapest(rows, (1.0, 0.0, 0.0), ["sigma_H_over_H"])
        self.assertEqual((best["file"], best["dt_fraction"]), ("dt.h5", 0.05))

    def test_command_line_outputs(self):
        out = os.path.join(self.tmp.name, "out")
        table = os.path.join(self.tmp.name, "table.csv")
        res = run_tool(self.k_file, self.dt_file, "--out", out, "--csv", table, "--dpi", "60")
        self.assertEqual(res.returncode, 0, res.stderr)
        for name in ("accuracy_mu.png", "accuracy_H_mean.png", "accuracy_sigma_H.png",
                     "accuracy.md"):
            path = os.path.join(out, name)
            self.assertTrue(os.path.getsize(path) > 1000, name)
        with open(os.path.join(out, "accuracy_mu.png"), "rb") as fh:
            self.assertEqual(fh.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertIn("| k=1e3 |", res.stdout)
        self.assertIn("**failed**", res.stdout)
        self.assertIn("Cheapest setting within tolerance", res.stdout)
        self.assertIn("references differ", res.stdout)   # k ladder at dt 0.02, dt ladder at 1e4
        with open(table) as fh:
            lines = list(csv.reader(fh))
        head = lines[1]
        data = [dict(zip(head, line)) for line in lines[2:]]
        self.assertEqual(len(data), 11)
        row = [d for d in data if d["file"] == "stiffness.h5" and d["f"] == "0.0"
               and float(d["stiffness"]) == 1e3][0]
        self.assertAlmostEqual(float(row["mu_abs_diff"]), 0.004)
        self.assertEqual(row["mu_within"], "1")
        self.assertAlmostEqual(float(row["cpu_seconds"]), 30.0)
        self.assertEqual(float(row["particle_steps"]), 30000 * 800)

    def test_no_points(self):
        path = write_results(os.path.join(self.tmp.name, "nopoints.h5"), STIFFNESS_LADDER,
                             with_points=False)
        with self.assertRaises(acc.ResultsError) as cm:
            acc.analyse([path], 0.05, "relative")
        self.assertIn("nopoints.h5", str(cm.exception))
        self.assertIn("/points is missing", str(cm.exception))
        res = run_tool(path, "--out", os.path.join(self.tmp.name, "x"))
        self.assertEqual(res.returncode, 2)
        self.assertIn("nopoints.h5", res.stderr)

    def test_no_setting_columns(self):
        path = write_results(os.path.join(self.tmp.name, "old.h5"), STIFFNESS_LADDER,
                             with_settings=False)
        with self.assertRaises(acc.ResultsError) as cm:
            acc.analyse([path], 0.05, "relative")
        self.assertIn("old.h5", str(cm.exception))
        self.assertIn("no setting columns", str(cm.exception))

    def test_no_setting_varies(self):
        single = {(1.0, 0.0, 0.0): STIFFNESS_LADDER[(1.0, 0.0, 0.0)][2:3],
                  (10.0, 0.0, 0.0): STIFFNESS_LADDER[(1.0, 0.0, 0.0)][2:3]}
        path = write_results(os.path.join(self.tmp.name, "flat.h5"), single)
        with self.assertRaises(acc.ResultsError) as cm:
            acc.analyse([path], 0.05, "relative")
        self.assertIn("flat.h5", str(cm.exception))
        self.assertIn("no setting axis varies", str(cm.exception))
        res = run_tool(path)
        self.assertEqual(res.returncode, 2)
        self.assertIn("flat.h5: no setting axis varies", res.stderr)

    def test_particles_ladder_compares_H_per_wall_area(self):
        # N = 400 in 9 x 6 walls against N = 800 in 12 x 8: H scaled by (54/96) (800/400)
        ladder = {(1.0, 0.0, 0.0): [
            ((1e4, 0.02, 400, 100), 0.21, 0.005, 8.9, 0.05, 0.02, 0.002, 50.0),
            ((1e4, 0.02, 800, 100), 0.20, 0.005, 10.0, 0.05, 0.012, 0.001, 100.0)]}
        path = write_results(os.path.join(self.tmp.name, "n.h5"), ladder,
                             walls={400: (9, 6), 800: (12, 8)})
        rows = self.rows(path)
        small = [r for r in rows if r["particles"] == 400][0]
        self.assertAlmostEqual(small["H_scale"], 54 / 96 * 2)
        self.assertAlmostEqual(small["H_mean"]["x"], 8.9 * 1.125)
        self.assertAlmostEqual(small["H_mean"]["err"], 0.05 * 1.125)
        self.assertAlmostEqual(small["H_mean"]["diff"], 0.0125)
        self.assertTrue(small["H_mean"]["within"])
        self.assertEqual([r["particles"] for r in rows if r["reference"]], [800])

    def test_product_of_two_axes(self):
        # one sweep with stiffness x dt_fraction: the reference is (1e4, t_c/100)
        ladder = {(1.0, 0.0, 0.0): [
            ((k, dt, 800, 100), 0.2 + 0.01 * (k == 1e3), 0.004, 12.0, 0.02, 0.012, 0.001,
             10.0 * math.sqrt(k / 1e3) * 0.02 / dt)
            for k in (1e3, 1e4) for dt in (0.02, 0.01)]}
        path = write_results(os.path.join(self.tmp.name, "product.h5"), ladder)
        ladders, rows = acc.analyse([path], 0.02, "relative")
        self.assertEqual(ladders[0].varying, ["stiffness", "dt_fraction"])
        ref = [r for r in rows if r["reference"]]
        self.assertEqual([(r["stiffness"], r["dt_fraction"]) for r in ref], [(1e4, 0.01)])
        self.assertEqual(ref[0]["setting"], "k=1e4, dt=t_c/100")
        best = acc.cheapest(rows, (1.0, 0.0, 0.0), ["mu"])
        self.assertEqual((best["stiffness"], best["dt_fraction"]), (1e4, 0.02))

    def test_markdown_and_answers(self):
        ladders, rows = acc.analyse([self.k_file], 0.05, "relative")
        md = acc.markdown(ladders, rows, 0.05, "relative")
        self.assertIn("k=1e5 (ref)", md)
        self.assertIn("0.1960 ± 0.0040", md)
        text = acc.answers(rows, 0.05, "relative")
        self.assertIn("k=1e3 (stiffness ladder, stiffness.h5): 30 s of one core, 0.09 x", text)


if __name__ == "__main__":
    unittest.main()
