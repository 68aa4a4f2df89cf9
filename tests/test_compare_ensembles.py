"""vibroshear.compare_ensembles on synthetic /jobs tables and LAMMPS lines of known ensembles."""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = "vibroshear.compare_ensembles"
STATUS = {"ok": 0, "drifting": 1, "failed": 2}


def write_h5(path, rows, settings=("dt_fraction", "production"), points=None):
    """rows: dicts with id, p, f, A, mu, mu_err, H_mean, status and the settings columns."""
    with h5py.File(path, "w") as h:
        h.attrs["program"] = "vibroshear"  # as every results file (the loader checks it)
        g = h.create_group("jobs")
        for k in ("p", "f", "A", "mu", "mu_err", "H_mean", "wall_time", "transient", "window"):
            g[k] = np.array([r[k] for r in rows], dtype=float)
        g["id"] = np.array([r["id"] for r in rows], dtype=np.uint64)
        g.create_dataset("status", data=np.array([STATUS[r["status"]] for r in rows], dtype="i1"),
                         dtype=h5py.enum_dtype(STATUS, basetype="i1"))
        for k in settings:
            g[k] = np.array([r[k] for r in rows], dtype=float)
        if points is not None:
            pg = h.create_group("points")
            for k in points[0]:
                pg[k] = np.array([q[k] for q in points], dtype=float)
            # As in a results file with /points: each job's point row and replica number,
            # each point's count of replicas.
            keys = [k for k in points[0] if k in rows[0] and k not in ("mu", "mu_err")]
            point = [next(i for i, q in enumerate(points) if all(q[k] == r[k] for k in keys)) for r in rows]
            g["point"] = np.array(point, dtype=np.int64)
            g["replica"] = np.array([point[:i].count(point[i]) for i in range(len(rows))], dtype=np.int64)
            pg["n_replicas"] = np.array([point.count(i) for i in range(len(points))], dtype=np.int64)


def job(i, mu, f=0.0, A=0.0, dt=0.02, status="ok", H=12.0, p=100.0, production=50.0):
    # The averaged window differs from the configured production by a little from run to
    # run (whole periods, the detected transient): not a setting.
    return {"id": i, "p": p, "f": f, "A": A, "mu": mu, "mu_err": 0.003, "H_mean": H, "status": status,
            "wall_time": 200.0, "transient": 50.0, "window": production - 0.01 * (i % 3), "dt_fraction": dt,
            "production": production}


def write_jsonl(path, runs, dtfrac=None, mode="w"):
    with open(path, mode) as fh:
        for seed, (mu, H) in enumerate(runs, 1):
            line = {"program": "lammps", "p": 100.0, "f": 0.0, "A": 1.0, "seed": seed, "transient": 50.0,
                    "window": 50.0, "mu": mu, "mu_err": 0.002, "H": H, "wall_seconds": 700.0}
            if dtfrac is not None:  # lines written before DTFRAC existed have no key: 50
                line["dtfrac"] = dtfrac
            fh.write(json.dumps(line) + "\n")


def sd_se(x):
    x = np.array(x)
    sd = float(x.std(ddof=1))
    return sd, sd / math.sqrt(len(x))


class CompareEnsemblesTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.d, name)

    def run_tool(self, *args):
        return subprocess.run([sys.executable, "-m", TOOL, *args], capture_output=True, text=True)

    def table(self, *args):
        out = self.path("t.csv")
        r = self.run_tool(*args, "--csv", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out) as fh:
            return list(csv.DictReader(fh)), r.stdout

    def test_ensembles_across_files_and_the_f0_point(self):
        # vibroshear: 0.10, 0.12 in one file, 0.11 and a failed run in another, job 1 given twice.
        write_h5(self.path("a.h5"), [job(1, 0.10), job(2, 0.12)])
        write_h5(self.path("b.h5"), [job(3, 0.11), job(4, 9.0, status="failed"), job(1, 0.5)])
        # LAMMPS at f = 0 with A = 1: the same state point as vibroshear's A = 0 reference.
        write_jsonl(self.path("l.jsonl"), [(0.105, 12.1), (0.115, 12.3), (0.11, 12.2)])
        rows, md = self.table(self.path("a.h5"), self.path("b.h5"), self.path("l.jsonl"))
        self.assertEqual(len(rows), 1)
        t = rows[0]
        self.assertEqual((float(t["p"]), float(t["f"]), float(t["A"])), (100.0, 0.0, 0.0))
        self.assertEqual(int(t["vs_n"]), 3)  # the failed run and the repeated id left out
        self.assertAlmostEqual(float(t["vs_mu"]), 0.11, places=5)
        sd, se = sd_se([0.10, 0.12, 0.11])
        self.assertAlmostEqual(float(t["vs_mu_sd"]), sd, places=5)
        self.assertAlmostEqual(float(t["vs_mu_se"]), se, places=5)
        self.assertEqual(int(t["lmp_n"]), 3)
        self.assertAlmostEqual(float(t["lmp_mu"]), 0.11, places=5)
        self.assertEqual(t["mu_verdict"], "agree")
        self.assertIn("1 failed job(s) left out", md)
        self.assertIn("counted once", md)

    def test_a_shifted_ensemble_differs(self):
        write_h5(self.path("a.h5"), [job(1, 0.10), job(2, 0.102), job(3, 0.098)])
        write_jsonl(self.path("l.jsonl"), [(0.20, 12.0), (0.202, 12.0), (0.198, 12.0)])
        rows, _ = self.table(self.path("a.h5"), self.path("l.jsonl"))
        self.assertEqual(rows[0]["mu_verdict"], "DIFFER")
        self.assertGreater(float(rows[0]["mu_diff_sigmas"]), 2.0)
        r = self.run_tool(self.path("a.h5"), self.path("l.jsonl"), "--fail-on-differ")
        self.assertEqual(r.returncode, 1)

    def test_mixed_settings_are_refused_and_select_keeps_one(self):
        # An accuracy ladder: the same state point at two time steps, far apart in mu.
        rows = [job(1, 0.10, dt=0.02), job(2, 0.11, dt=0.02), job(3, 0.12, dt=0.02),
                job(4, 0.30, dt=0.1), job(5, 0.31, dt=0.1)]
        points = [{"p": 100.0, "f": 0.0, "A": 0.0, "mu": 0.11, "mu_err": 0.006, "dt_fraction": 0.02},
                  {"p": 100.0, "f": 0.0, "A": 0.0, "mu": 0.305, "mu_err": 0.005, "dt_fraction": 0.1}]
        write_h5(self.path("ladder.h5"), rows, points=points)
        write_jsonl(self.path("l.jsonl"), [(0.105, 12.1), (0.115, 12.3)])
        r = self.run_tool(self.path("ladder.h5"), self.path("l.jsonl"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("differ in dt_fraction: 0.02, 0.1", r.stderr)
        self.assertIn("--select dt_fraction=VALUE", r.stderr)

        t, md = self.table(self.path("ladder.h5"), self.path("l.jsonl"), "--select", "dt_fraction=0.02")
        self.assertEqual(int(t[0]["vs_n"]), 3)
        self.assertAlmostEqual(float(t[0]["vs_mu"]), 0.11, places=5)
        self.assertEqual(t[0]["vs_points_mu_err"], "0.006")  # that setting's /points row only
        self.assertIn("selected by dt_fraction = 0.02", md)
        t, _ = self.table(self.path("ladder.h5"), self.path("l.jsonl"), "--select", "dt_fraction=0.1")
        self.assertEqual(int(t[0]["vs_n"]), 2)
        self.assertAlmostEqual(float(t[0]["vs_mu"]), 0.305, places=5)
        self.assertEqual(t[0]["mu_verdict"], "DIFFER")

    def test_lammps_time_steps_kept_apart(self):
        # LAMMPS at t_c/50 (no key, as before DTFRAC) and at t_c/100, the same seeds: two
        # ensembles, refused together, kept apart by --lammps-dtfrac.
        write_h5(self.path("a.h5"), [job(1, 0.10, dt=0.01), job(2, 0.12, dt=0.01), job(3, 0.11, dt=0.01)])
        write_jsonl(self.path("l.jsonl"), [(0.30, 12.1), (0.31, 12.3)])
        write_jsonl(self.path("l.jsonl"), [(0.105, 12.1), (0.115, 12.3), (0.11, 12.2)], dtfrac=100, mode="a")
        r = self.run_tool(self.path("a.h5"), self.path("l.jsonl"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("differ in dtfrac: 50, 100", r.stderr)
        self.assertIn("--lammps-dtfrac N", r.stderr)
        t, md = self.table(self.path("a.h5"), self.path("l.jsonl"), "--lammps-dtfrac", "100")
        self.assertEqual((int(t[0]["lmp_n"]), int(t[0]["lmp_dtfrac"])), (3, 100))
        self.assertEqual(t[0]["mu_verdict"], "agree")
        self.assertNotIn("time steps differ", md)
        t, md = self.table(self.path("a.h5"), self.path("l.jsonl"), "--lammps-dtfrac", "50")
        self.assertEqual((int(t[0]["lmp_n"]), t[0]["mu_verdict"]), (2, "DIFFER"))
        self.assertIn("the time steps differ: vibroshear dt = t_c * 0.01, LAMMPS dt = t_c / 50", md)
        r = self.run_tool(self.path("a.h5"), self.path("l.jsonl"), "--lammps-dtfrac", "200")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--lammps-dtfrac 200: no LAMMPS run has dtfrac 200", r.stderr)

    def test_intermittent_height_noted(self):
        # LAMMPS's H 38 to 69 d between runs (sd/mean 31 %): flagged; vibroshear's steady 12 d not.
        write_h5(self.path("a.h5"), [job(1, 0.10), job(2, 0.12), job(3, 0.11)])
        write_jsonl(self.path("l.jsonl"), [(0.105, 38.0), (0.115, 69.0), (0.11, 47.0)])
        _, md = self.table(self.path("a.h5"), self.path("l.jsonl"))
        self.assertIn("H varies between runs by LAMMPS 31% of its mean", md)
        self.assertIn("vibroshear-height-distribution", md)
        self.assertNotIn("vibroshear 0%", md)
        write_jsonl(self.path("l.jsonl"), [(0.105, 12.1), (0.115, 12.3), (0.11, 12.2)])
        _, md = self.table(self.path("a.h5"), self.path("l.jsonl"))
        self.assertNotIn("intermittent", md)

    def test_windows_differ_by_a_little_but_not_in_production(self):
        write_h5(self.path("a.h5"), [job(1, 0.10), job(2, 0.12), job(3, 0.11)])
        write_jsonl(self.path("l.jsonl"), [(0.105, 12.1), (0.115, 12.3)])
        t, _ = self.table(self.path("a.h5"), self.path("l.jsonl"))
        self.assertEqual(int(t[0]["vs_n"]), 3)
        write_h5(self.path("b.h5"), [job(4, 0.10, production=100.0)])
        r = self.run_tool(self.path("a.h5"), self.path("b.h5"), self.path("l.jsonl"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("(a.h5, b.h5) differ in production: 50, 100", r.stderr)

    def test_bad_selections_name_the_key_and_value(self):
        write_h5(self.path("a.h5"), [job(1, 0.10), job(2, 0.12)])
        write_jsonl(self.path("l.jsonl"), [(0.105, 12.1), (0.115, 12.3)])
        cases = {
            "dt_frac=0.02": "/jobs has no column 'dt_frac'",
            "dt_fraction=0.05": "no vibroshear run has dt_fraction = 0.05",
            "dt_fraction": "expected KEY=VALUE",
            "dt_fraction=fine": "the value 'fine' is not a number",
        }
        for arg, message in cases.items():
            with self.subTest(arg=arg):
                r = self.run_tool(self.path("a.h5"), self.path("l.jsonl"), "--select", arg)
                self.assertEqual(r.returncode, 2)
                self.assertIn(message, r.stderr)

    def test_files_without_settings_columns_still_compare(self):
        write_h5(self.path("old.h5"), [job(1, 0.10), job(2, 0.12)], settings=())
        write_jsonl(self.path("l.jsonl"), [(0.105, 12.1), (0.115, 12.3)])
        t, _ = self.table(self.path("old.h5"), self.path("l.jsonl"))
        self.assertEqual(int(t[0]["vs_n"]), 2)


if __name__ == "__main__":
    unittest.main()
