"""vibroshear.compare_settings on synthetic /jobs tables with known ensembles."""
import csv
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = "vibroshear.compare_settings"


def write(path, rows, with_settings=True):
    """rows: dicts with id, p, f, A, mu, H_mean, sigma_H_over_H, wall_time, status, dt_fraction."""
    with h5py.File(path, "w") as h:
        h.attrs["program"] = "vibroshear"  # as every results file (the loader checks it)
        g = h.create_group("jobs")
        for k in ("p", "f", "A", "mu", "H_mean", "sigma_H_over_H", "wall_time"):
            g[k] = np.array([r[k] for r in rows], dtype=float)
        g["id"] = np.array([r["id"] for r in rows], dtype=np.uint64)
        # As in a results file: the status enum (ok 0, drifting 1, failed 2).
        status = {"ok": 0, "drifting": 1, "failed": 2}
        g.create_dataset("status", data=np.array([status[r["status"]] for r in rows], dtype="i1"),
                         dtype=h5py.enum_dtype(status, basetype="i1"))
        if with_settings:
            g["dt_fraction"] = np.array([r["dt_fraction"] for r in rows], dtype=float)
        if all("k_n" in r for r in rows):
            g["k_n"] = np.array([r["k_n"] for r in rows], dtype=float)


def row(i, mu, dt, status="ok", f=0.5, H=10.0, wall=100.0):
    return {"id": i, "p": 1.0, "f": f, "A": 1.0, "mu": mu, "H_mean": H, "sigma_H_over_H": 0.05, "wall_time": wall,
            "status": status, "dt_fraction": dt}


class CompareSettingsTest(unittest.TestCase):
    def run_tool(self, *args):
        return subprocess.run([sys.executable, "-m", TOOL, *args], capture_output=True, text=True)

    def test_ensembles_differences_and_verdicts(self):
        with tempfile.TemporaryDirectory() as d:
            ref, vs = os.path.join(d, "ref.h5"), os.path.join(d, "vs.h5")
            # Reference mu 0.10 +- se 0.01/sqrt(3)... (values 0.09, 0.10, 0.11: sd 0.01, se 0.00577).
            write(ref, [row(1, 0.09, 0.02), row(2, 0.10, 0.02), row(3, 0.11, 0.02), row(4, 9.0, 0.02, "failed")],
                  with_settings=False)
            # dt 0.05: the same ensemble shifted by 0.001 (ok); dt 0.1: shifted by 0.05 (DIFFERS).
            rows = [row(10 + k, m + 0.001, 0.05, wall=40.0) for k, m in enumerate((0.09, 0.10, 0.11))]
            rows += [row(20 + k, m + 0.05, 0.1, wall=20.0) for k, m in enumerate((0.09, 0.10, 0.11))]
            rows += [row(10, 0.5, 0.05)]  # the same job id again: counted once
            write(vs, rows)
            out_csv = os.path.join(d, "t.csv")
            r = self.run_tool(ref, "--vs", vs, "--csv", out_csv)
            self.assertEqual(r.returncode, 0, r.stderr)
            table = list(csv.DictReader(open(out_csv)))
            self.assertEqual([t["setting"] for t in table], ["dt_fraction=0.05", "dt_fraction=0.1"])
            fine, coarse = table
            self.assertEqual(int(fine["R"]), 3)
            self.assertEqual(int(fine["R_ref"]), 3)  # the failed run left out
            self.assertAlmostEqual(float(fine["mu_ref"]), 0.10, places=12)
            self.assertAlmostEqual(float(fine["mu"]), 0.101, places=12)
            se = 0.01 / np.sqrt(3)
            self.assertAlmostEqual(float(fine["mu_sigmas"]), 0.001 / np.hypot(se, se), places=9)
            self.assertEqual(fine["mu_verdict"], "ok")
            self.assertEqual(coarse["mu_verdict"], "DIFFERS")
            self.assertAlmostEqual(float(coarse["speedup"]), 5.0, places=12)
            self.assertIn("DIFFERS", r.stdout)

    def test_a_file_with_a_setting_axis_against_its_own_reference_setting(self):
        # One sweep with dt axis [0.05, 0.02] run at two k_n (auto stiffness, two overlap
        # margins): the reference is dt 0.05 at the smaller k_n; the other three are compared.
        with tempfile.TemporaryDirectory() as d:
            k1, k4 = os.path.join(d, "k1.h5"), os.path.join(d, "k4.h5")
            rows1, rows4 = [], []
            for k, m in enumerate((0.09, 0.10, 0.11)):
                rows1 += [dict(row(10 + k, m, 0.05), k_n=1e5), dict(row(20 + k, m + 0.002, 0.02), k_n=1e5)]
                rows4 += [dict(row(30 + k, m + 0.03, 0.05), k_n=4e5), dict(row(40 + k, m + 0.03, 0.02), k_n=4e5)]
            write(k1, rows1)
            write(k4, rows4)
            out_csv = os.path.join(d, "t.csv")
            r = self.run_tool(k1, "--ref-setting", "dt_fraction=0.05", "--vs", k1, k4, "--csv", out_csv)
            self.assertEqual(r.returncode, 0, r.stderr)
            table = list(csv.DictReader(open(out_csv)))
            self.assertEqual([t["setting"] for t in table],
                             ["dt_fraction=0.02 k_n=100000", "dt_fraction=0.02 k_n=400000",
                              "dt_fraction=0.05 k_n=400000"])
            self.assertTrue(all(int(t["R_ref"]) == 3 for t in table))
            self.assertAlmostEqual(float(table[0]["mu_ref"]), 0.10, places=12)
            self.assertEqual([t["mu_verdict"] for t in table], ["ok", "DIFFERS", "DIFFERS"])
            # a setting that is not one, or that no run has, is refused by name
            r = self.run_tool(k1, "--ref-setting", "overlap_margin=3", "--vs", k4)
            self.assertEqual(r.returncode, 2)
            self.assertIn("--ref-setting 'overlap_margin=3': give KEY=VALUE with KEY one of", r.stderr)
            r = self.run_tool(k1, "--ref-setting", "dt_fraction=0.1", "--vs", k4)
            self.assertEqual(r.returncode, 2)
            self.assertIn("no reference run has dt_fraction = 0.1", r.stderr)

    def test_no_common_point(self):
        with tempfile.TemporaryDirectory() as d:
            ref, vs = os.path.join(d, "ref.h5"), os.path.join(d, "vs.h5")
            write(ref, [row(1, 0.1, 0.02, f=0.5), row(2, 0.1, 0.02, f=0.5)])
            write(vs, [row(3, 0.1, 0.05, f=1.0), row(4, 0.1, 0.05, f=1.0)])
            r = self.run_tool(ref, "--vs", vs)
            self.assertEqual(r.returncode, 2)
            self.assertIn("no state point", r.stderr)

    def test_files_that_are_not_results_are_named(self):
        # Read through the package's loader: a missing file, a file that is not HDF5 and one
        # without the status of its jobs are refused with their names, not a traceback.
        with tempfile.TemporaryDirectory() as d:
            ref, text, absent = os.path.join(d, "ref.h5"), os.path.join(d, "notes.h5"), os.path.join(d, "absent.h5")
            write(ref, [row(1, 0.1, 0.02), row(2, 0.1, 0.02)])
            with open(text, "w") as fh:
                fh.write("not hdf5\n")
            for bad, says in ((absent, "absent.h5: no such file"), (text, "notes.h5: not an HDF5 file")):
                r = self.run_tool(ref, "--vs", bad)
                self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
                self.assertIn(says, r.stderr)
                self.assertNotIn("Traceback", r.stderr)
            with h5py.File(ref, "a") as h:
                del h["jobs/status"]
            r = self.run_tool(ref, "--vs", ref)
            self.assertEqual(r.returncode, 2)
            self.assertIn("ref.h5: /jobs/status is missing", r.stderr)


if __name__ == "__main__":
    unittest.main()
