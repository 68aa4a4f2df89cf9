"""vibroshear.compare_windows on synthetic /jobs tables of known pairs (a long window and
`vibroshear rewindow`'s shorter one of the same runs)."""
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
TOOL = "vibroshear.compare_windows"
STATUS = {"ok": 0, "drifting": 1, "failed": 2}
COLUMNS = ("p", "f", "A", "mu", "mu_run_err", "H_mean", "H_err", "sigma_H_over_H", "sigma_H_over_H_err",
           "window", "transient")


def write_h5(path, rows, derived_from=None):
    with h5py.File(path, "w") as h:
        h.attrs["program"] = "vibroshear"  # as every results file (the loader checks it)
        h.attrs["config"] = json.dumps({"run": {}})
        if derived_from is not None:
            h.attrs["derived_from"] = derived_from
        g = h.create_group("jobs")
        for k in COLUMNS:
            g[k] = np.array([r[k] for r in rows], dtype=float)
        g["seed"] = np.array([r["seed"] for r in rows], dtype=np.uint64)
        g["steps"] = np.array([r["steps"] for r in rows], dtype=np.int64)
        g["reference"] = np.array([r["f"] == 0 for r in rows], dtype=np.int8)
        g["replica"] = np.zeros(len(rows), dtype=np.int64)
        if "particles" in rows[0]:
            g["particles"] = np.array([r["particles"] for r in rows], dtype=np.int64)
        g.create_dataset("status", data=np.array([STATUS[r["status"]] for r in rows], dtype="i1"),
                         dtype=h5py.enum_dtype(STATUS, basetype="i1"))


def row(seed, mu, err=0.01, f=0.5, window=300.0, transient=100.0, steps=4000, status="ok", p=1.0):
    return {"seed": seed, "p": p, "f": f, "A": 1.0, "mu": mu, "mu_run_err": err, "H_mean": 20.0, "H_err": 0.1,
            "sigma_H_over_H": 0.05, "sigma_H_over_H_err": 0.005, "window": window, "transient": transient,
            "steps": steps, "status": status}


class CompareWindowsTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def run_tool(self, *args):
        return subprocess.run([sys.executable, "-m", TOOL, *args], capture_output=True, text=True)

    def files(self, long_rows, short_rows, derived="/x/long.h5 (skip 0 d/V, window 100 d/V)"):
        lo, so = os.path.join(self.dir, "long.h5"), os.path.join(self.dir, "short.h5")
        write_h5(lo, long_rows)
        write_h5(so, short_rows, derived)
        return lo, so

    def test_pairs_fractions_and_cost(self):
        # Four vibrated runs: the short window's mu at z = 0.5, 1.5, -2.5 and 0 of its error;
        # a fifth short row of a seed the long file lacks, a sixth failed in the short file.
        long_rows = [row(s, 0.1) for s in range(1, 5)] + [row(6, 0.1)]
        short_rows = [row(1, 0.105, window=100, steps=2000), row(2, 0.115, window=100, steps=2000),
                      row(3, 0.075, window=100, steps=2000), row(4, 0.1, window=100, steps=2000),
                      row(5, 0.1, window=100, steps=2000), row(6, 0.1, window=100, steps=2000, status="failed")]
        lo, so = self.files(long_rows, short_rows)
        out_csv = os.path.join(self.dir, "w.csv")
        r = self.run_tool(lo, "--vs", so, "--csv", out_csv, "--tolerance", "0.1")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("4 runs paired (1 without a partner, 1 failed on a side left out); T = 0.1.", r.stdout)
        with open(out_csv) as f:
            rows = [x for x in csv.DictReader(f) if x["p"] == "1.0" and x["observable"] == "mu"]
        self.assertEqual(len(rows), 1)
        m = rows[0]
        self.assertEqual(int(m["jobs"]), 4)
        self.assertAlmostEqual(float(m["z1"]), 0.5)     # z = 0.5 and 0
        self.assertAlmostEqual(float(m["z2"]), 0.75)    # and 1.5
        self.assertAlmostEqual(float(m["within_T"]), 0.5)  # |d| / 0.1 = 0.05, 0.15, 0.25, 0: two within 0.1
        self.assertAlmostEqual(float(m["cost"]), 0.5)
        # A window of the first third of the long one: d has the variance err^2 (1 - 1/3).
        sd = math.sqrt(2.0 / 3.0)
        self.assertAlmostEqual(float(m["z1_expected"]), math.erf(1.0 / (sd * math.sqrt(2.0))), places=6)
        self.assertAlmostEqual(float(m["z2_expected"]), math.erf(2.0 / (sd * math.sqrt(2.0))), places=6)
        # The farthest run is listed first.
        self.assertLess(r.stdout.index("| 0.0750 +- 0.0100 | -2.5 |"), r.stdout.index("| 0.1150 +- 0.0100 | +1.5 |"))

    def test_the_whole_window_expects_no_difference(self):
        # A short window that is the whole long one: var(d) = 1/w + 1/W - 2 overlap/(w W) = 0,
        # so every pair is expected within any number of errors.
        lo, so = self.files([row(1, 0.1)], [row(1, 0.1, window=300)])
        out_csv = os.path.join(self.dir, "w.csv")
        r = self.run_tool(lo, "--vs", so, "--csv", out_csv)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out_csv) as f:
            m = [x for x in csv.DictReader(f) if x["observable"] == "mu"][0]
        self.assertAlmostEqual(float(m["z1_expected"]), 1.0)
        self.assertAlmostEqual(float(m["z1"]), 1.0)

    def test_references_apart(self):
        lo, so = self.files([row(1, 0.2, f=0.0), row(2, 0.1)], [row(1, 0.21, f=0.0, window=100), row(2, 0.1, window=100)])
        r = self.run_tool(lo, "--vs", so)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("| 1, references (f = 0) | 1 |", r.stdout)
        self.assertIn("| 1, vibrated | 1 |", r.stdout)

    def test_a_setting_axis_groups_its_settings_apart(self):
        # An N ladder: each N its own row (the 800-sphere runs move, the 3150 ones do not),
        # and all together; the CSV names the setting. Without the axis, no such column.
        long_rows = [dict(row(s, 0.1), particles=n) for s, n in ((1, 800), (2, 800), (3, 3150), (4, 3150))]
        short_rows = [dict(row(1, 0.12, window=100), particles=800), dict(row(2, 0.12, window=100), particles=800),
                      dict(row(3, 0.1, window=100), particles=3150), dict(row(4, 0.1, window=100), particles=3150)]
        lo, so = self.files(long_rows, short_rows)
        out_csv = os.path.join(self.dir, "w.csv")
        r = self.run_tool(lo, "--vs", so, "--csv", out_csv)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("| p, N | jobs |", r.stdout)
        self.assertIn("| 1, N = 800, vibrated | 2 | 1.00 | 20 %, 20 %; 0 %;", r.stdout)
        self.assertIn("| 1, N = 3150, vibrated | 2 | 1.00 | 0 %, 0 %; 100 %;", r.stdout)
        self.assertIn("| all vibrated | 4 |", r.stdout)
        self.assertIn("| p | f | A | N | mu (long) |", r.stdout)
        self.assertIn("| 1 | 0.5 | 1 | 800 | 0.1000 | 0.1200 +- 0.0100 | +2.0 |", r.stdout)
        with open(out_csv) as f:
            mu = [x for x in csv.DictReader(f) if x["observable"] == "mu"]
        self.assertEqual([(x["p"], x["particles"], x["jobs"]) for x in mu],
                         [("1.0", "800.0", "2"), ("1.0", "3150.0", "2"), ("all", "", "4")])
        lo, so = self.files([row(1, 0.1)], [row(1, 0.1, window=100)])
        out_csv = os.path.join(self.dir, "plain.csv")
        self.assertEqual(self.run_tool(lo, "--vs", so, "--csv", out_csv).returncode, 0)
        with open(out_csv) as f:
            self.assertNotIn("particles", next(csv.reader(f)))

    def test_a_run_two_files_hold_counts_once(self):
        # A pressure split in two parts: both hold its f = 0 reference (the same run).
        a_long, b_long = os.path.join(self.dir, "a.h5"), os.path.join(self.dir, "b.h5")
        a_short, b_short = os.path.join(self.dir, "a_w.h5"), os.path.join(self.dir, "b_w.h5")
        write_h5(a_long, [row(1, 0.2, f=0.0), row(2, 0.1)])
        write_h5(b_long, [row(1, 0.2, f=0.0), row(3, 0.1)])
        write_h5(a_short, [row(1, 0.21, f=0.0, window=100), row(2, 0.1, window=100)], "a")
        write_h5(b_short, [row(1, 0.21, f=0.0, window=100), row(3, 0.1, window=100)], "b")
        r = self.run_tool(a_long, b_long, "--vs", a_short, b_short)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("3 runs paired (0 without a partner, 0 failed on a side left out, "
                      "1 held by a second file counted once)", r.stdout)
        self.assertIn("| 1, references (f = 0) | 1 |", r.stdout)
        self.assertIn("| 1, vibrated | 2 |", r.stdout)

    def test_refuses_a_file_that_is_not_a_rewindow(self):
        lo, so = self.files([row(1, 0.1)], [row(1, 0.1)], derived=None)
        r = self.run_tool(lo, "--vs", so)
        self.assertEqual(r.returncode, 1)
        self.assertIn("has no root attribute derived_from", r.stderr)

    def test_no_pairs_is_an_error(self):
        lo, so = self.files([row(1, 0.1)], [row(2, 0.1)])
        r = self.run_tool(lo, "--vs", so)
        self.assertEqual(r.returncode, 1)
        self.assertIn("no pairs", r.stderr)

    def test_files_that_are_not_results_are_named(self):
        # Read through the package's loader: refused with the file's name, no traceback.
        lo, so = self.files([row(1, 0.1)], [row(1, 0.1)])
        absent = os.path.join(self.dir, "absent.h5")
        r = self.run_tool(lo, "--vs", absent)
        self.assertEqual(r.returncode, 2)
        self.assertIn("absent.h5: no such file", r.stderr)
        self.assertNotIn("Traceback", r.stderr)
        with h5py.File(so, "a") as h:
            del h["jobs/status"]
            del h["jobs/seed"]
        r = self.run_tool(lo, "--vs", so)
        self.assertEqual(r.returncode, 2)
        self.assertIn("short.h5: /jobs/seed, /jobs/status are missing", r.stderr)


if __name__ == "__main__":
    unittest.main()
