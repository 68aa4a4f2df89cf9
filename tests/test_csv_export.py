"""The CSV tables of `vibroshear export` read back by the usual readers and compared with
the results file they came from, value by value:

- a tiny sweep (configs/tiny.json, run here) exported per job and per point, read with
  numpy.genfromtxt(names=True, delimiter=",", dtype=None, encoding=None) and with
  pandas.read_csv: every number equal to the file's (no digits lost: the 64-bit ids and
  seeds too), every name and text equal;
- tests/make_sample_results's file, whose failed job has the reason
  'sphere through a plane, "bottom"' (a comma and quotes), read with pandas and the csv
  module: the reason survives whole;
- the sidecar FILE.csv.json: one entry per column, in order, with the file's units;
- the enum columns (phase, phase_predicted, status) spelled as the package's loader
  (vibroshear.load) spells them.

Needs VIBROSHEAR_BIN and VIBROSHEAR_SAMPLE_RESULTS (ctest sets both: tests/tools_tests.cmake).
"""

import csv
import json
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

import tiny_sweep

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def h5_column(group, name):
    """A /jobs or /points dataset as the CSV writes it: ("float" | "int" | "uint" | "text", values)."""
    ds = group[name]
    enum = h5py.check_enum_dtype(ds.dtype)
    if enum is not None:
        names = {v: k for k, v in enum.items()}
        return "text", [names[int(v)] for v in ds[()]]
    if ds.dtype.kind == "f":
        return "float", ds[()].astype(np.float64)
    if ds.dtype.kind == "u":
        return "uint", [int(v) for v in ds[()]]
    if ds.dtype.kind == "i":
        return "int", ds[()].astype(np.int64)
    return "text", [v.decode() if isinstance(v, bytes) else str(v) for v in ds[()]]


class CsvChecks:
    def export(self, h5, csv_path, points=False):
        args = [self.bin, "export", h5, "--csv", csv_path] + (["--points"] if points else [])
        proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        with open(csv_path, newline="") as fh:
            header = next(csv.reader(fh))
        return header

    def check_sidecar(self, h5, csv_path, header, group):
        with open(csv_path + ".json") as fh:
            side = json.load(fh)
        self.assertEqual(side["table"], group)
        self.assertEqual([c["name"] for c in side["columns"]], header)
        with h5py.File(h5, "r") as f:
            for c in side["columns"]:
                units = f[group][c["name"]].attrs["units"]
                self.assertEqual(c["units"], units.decode() if isinstance(units, bytes) else units, c["name"])

    def check_pandas(self, h5, csv_path, group):
        import pandas as pd
        table = pd.read_csv(csv_path, keep_default_na=False, na_values=["nan"], float_precision="round_trip")
        with h5py.File(h5, "r") as f:
            g = f[group]
            self.assertEqual(len(table), g["p"].shape[0])
            for name in table.columns:
                kind, expected = h5_column(g, name)
                got = table[name]
                with self.subTest(reader="pandas", column=name):
                    if kind == "float":
                        np.testing.assert_array_equal(got.to_numpy(dtype=np.float64), expected)
                    elif kind == "int":
                        self.assertEqual(got.dtype.kind, "i")
                        np.testing.assert_array_equal(got.to_numpy(), expected)
                    elif kind == "uint":
                        self.assertEqual([int(v, 16) for v in got], expected)
                    else:
                        self.assertEqual([str(v) for v in got], expected)
        return table

    def check_genfromtxt(self, h5, csv_path, group):
        table = np.genfromtxt(csv_path, names=True, delimiter=",", dtype=None, encoding=None)
        with h5py.File(h5, "r") as f:
            g = f[group]
            self.assertEqual(table.shape[0], g["p"].shape[0])
            for name in table.dtype.names:
                kind, expected = h5_column(g, name)
                got = table[name]
                with self.subTest(reader="genfromtxt", column=name):
                    if kind == "float":
                        self.assertEqual(got.dtype, np.float64)
                        np.testing.assert_array_equal(got, expected)
                    elif kind == "int":
                        self.assertEqual(got.dtype.kind, "i")
                        np.testing.assert_array_equal(got, expected)
                    elif kind == "uint":
                        # 0x + 16 digits: a long double, exact with 64 significant bits
                        if np.finfo(np.longdouble).nmant < 63:
                            self.skipTest("long double of this machine has fewer than 64 bits")
                        self.assertEqual([int(v) for v in got], expected)
                    elif all(v == "" for v in expected):
                        # an all-empty text column is "missing" to genfromtxt (read as False)
                        self.assertFalse(np.any(got.astype(bool)))
                    else:
                        self.assertEqual([str(v) for v in got], expected)
        return table


class TinySweepCsvTest(tiny_sweep.SweptOnce, CsvChecks):
    def test_jobs_table_reads_back_exactly(self):
        path = os.path.join(self.tmp.name, "jobs.csv")
        header = self.export(self.h5, path)
        self.assertEqual(header[:9], ["p", "f", "A", "u", "Gamma", "mu", "mu_err", "mu0", "phase"])
        self.assertIn("id", header)
        self.check_sidecar(self.h5, path, header, "jobs")
        table = self.check_genfromtxt(self.h5, path, "jobs")
        self.assertEqual(len(table.dtype.names), len(header))
        self.check_pandas(self.h5, path, "jobs")
        # the ids are 64-bit: at least one beyond 2^53, where a double would lose digits
        with h5py.File(self.h5, "r") as f:
            self.assertTrue(any(int(v) > 2 ** 53 for v in f["jobs/id"][()]))

    def test_points_table_reads_back_exactly(self):
        path = os.path.join(self.tmp.name, "points.csv")
        header = self.export(self.h5, path, points=True)
        self.assertIn("mu_spread", header)
        self.check_sidecar(self.h5, path, header, "points")
        self.check_genfromtxt(self.h5, path, "points")
        self.check_pandas(self.h5, path, "points")

    def test_enum_names_are_the_loaders(self):
        # One spelling per phase: a filter written for the CSV matches the package's loader.
        import vibroshear
        res = vibroshear.load(self.h5)
        for points, table in ((False, res.jobs), (True, res.points)):
            path = os.path.join(self.tmp.name, "enums_%s.csv" % ("points" if points else "jobs"))
            self.export(self.h5, path, points=points)
            with open(path, newline="") as fh:
                rows = list(csv.DictReader(fh))
            for name in ("phase", "phase_predicted", "status"):
                with self.subTest(points=points, column=name):
                    self.assertEqual([r[name] for r in rows], list(table[name]))
            self.assertTrue({r["phase"] for r in rows} <= set(vibroshear.PHASE_CODES))


class SampleCsvTest(unittest.TestCase, CsvChecks):
    """The hand-made file: a failed job whose reason holds a comma and double quotes."""

    @classmethod
    def setUpClass(cls):
        cls.bin = os.environ.get("VIBROSHEAR_BIN")
        cls.sample = os.environ.get("VIBROSHEAR_SAMPLE_RESULTS")
        if not cls.bin or not os.path.isfile(cls.bin):
            raise unittest.SkipTest("VIBROSHEAR_BIN is not set to the vibroshear program")
        if not cls.sample or not os.path.isfile(cls.sample):
            raise unittest.SkipTest("VIBROSHEAR_SAMPLE_RESULTS is not set to make_sample_results's file")
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_reason_with_comma_and_quotes_survives(self):
        path = os.path.join(self.tmp.name, "sample.csv")
        header = self.export(self.sample, path)
        self.check_sidecar(self.sample, path, header, "jobs")
        table = self.check_pandas(self.sample, path, "jobs")
        self.assertIn('sphere through a plane, "bottom"', list(table["status_reason"]))
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual([r["status_reason"] for r in rows].count('sphere through a plane, "bottom"'), 1)
        self.assertTrue(all(len(r) == len(header) for r in rows))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1] + sys.argv[1:])
