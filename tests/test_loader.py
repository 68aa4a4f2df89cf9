"""Tests of vibroshear.results (the loader): synthetic results files with replicas and as
written before /points existed, and files the C++ wrote (a tiny sweep, and
make_sample_results's file), read as a user would; the figures of the tiny sweep too.

    PYTHONPATH=tools /usr/bin/python3 tests/test_loader.py [-v] [TestCase[.test]]

(or with the package installed: docs/python.md).
"""

import math
import os
import subprocess
import tempfile
import unittest

import numpy as np
import h5py

import tiny_sweep
import vibroshear
import vibroshear.plot
import vibroshear.results
from synthetic_results import PHASE_ENUM_V1, write_results
from tool_checks import FIGURES, PLOT, PYTHON, ImageChecks, plotted_points, run


class LoaderTest(unittest.TestCase):
    """vibroshear.results: the one reader, on files with replicas (R = 2) and
    on files written before /points existed."""

    @classmethod
    def setUpClass(cls):
        cls.vr = vibroshear.results
        cls.tmp = tempfile.TemporaryDirectory()
        cls.h5 = os.path.join(cls.tmp.name, "replicas.h5")
        cls.meta = write_results(cls.h5, replicas=2)
        cls.res = cls.vr.load(cls.h5)
        cls.old_h5 = os.path.join(cls.tmp.name, "old.h5")
        cls.old_meta = write_results(cls.old_h5)
        cls.old = cls.vr.load(cls.old_h5)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_import_has_no_side_effects(self):
        for module in ("vibroshear", "vibroshear.results", "vibroshear.points", "vibroshear.snapshots"):
            with self.subTest(module=module):
                code = ("import sys; before = set(sys.modules); import %s; new = set(sys.modules) - before; "
                        "print(sorted(m for m in new if m.split('.')[0] in ('h5py', 'matplotlib', 'pandas', "
                        "'xarray', 'scipy')))" % module)
                proc = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60,
                                      cwd=self.tmp.name)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                self.assertEqual(proc.stdout.strip(), "[]")
                self.assertEqual(proc.stderr, "")
                self.assertEqual(sorted(os.listdir(self.tmp.name)), ["old.h5", "replicas.h5"])

    def test_package_exports_the_loader(self):
        self.assertIs(vibroshear.load, vibroshear.results.load)
        res = vibroshear.load(self.h5)
        self.assertIsInstance(res, vibroshear.Results)
        self.assertEqual(res.points.n, self.res.points.n)
        with self.assertRaises(vibroshear.ResultsError) as cm:
            vibroshear.load(os.path.join(self.tmp.name, "absent.h5"))
        self.assertIn("absent.h5: no such file", str(cm.exception))

    def test_phases_spelled_as_the_file_enum(self):
        # The loader's names are the HDF5 enum's member names (and the CSV's), one spelling.
        with h5py.File(self.h5, "r") as h5:
            members = h5py.check_enum_dtype(h5["points/phase"].dtype)
            raw = np.asarray(h5["points/phase"][()]).astype(np.int64)
        by_value = {int(v): k for k, v in members.items()}
        self.assertEqual(list(self.res.points["phase"]), [by_value[int(v)] for v in raw])
        self.assertEqual(set(vibroshear.PHASE_NAMES.values()),
                         {"none", "no_weakening", "weakening", "superlubric", "undetermined"})
        self.assertEqual(vibroshear.phase_label("no_weakening"), "no weakening")
        self.assertEqual(vibroshear.phase_label(0), "no weakening")
        self.assertEqual(vibroshear.phase_label(np.int8(2)), "superlubric")
        self.assertEqual(vibroshear.phase_label(-1), "none")
        for bad in ("no weakening", "superfluid", 7, 1.0, None):
            with self.subTest(bad=bad):
                with self.assertRaises(ValueError) as cm:
                    vibroshear.phase_label(bad)
                self.assertIn(repr(bad), str(cm.exception))

    def test_points_and_replicas(self):
        res, meta = self.res, self.meta
        self.assertFalse(res.legacy)
        self.assertEqual((res.points.n, res.jobs.n), (meta["points"], meta["n"]))
        self.assertEqual(res.jobs.n, 2 * res.points.n)
        for k in (0, 1, meta["failed"], meta["partial"], res.points.n - 1):
            np.testing.assert_array_equal(res.replicas_of(k), [2 * k, 2 * k + 1])
            self.assertEqual(list(res.jobs["replica"][res.replicas_of(k)]), [0, 1])
            self.assertEqual(res.points["first_job"][k], 2 * k)
        np.testing.assert_array_equal(res.finished_replicas_of(meta["partial"]), [2 * meta["partial"]])
        self.assertEqual(len(res.finished_replicas_of(meta["failed"])), 0)
        np.testing.assert_allclose(res.points["mu"], meta["mu"])
        with self.assertRaises(IndexError):
            res.replicas_of(res.points.n)

    def test_enums_decoded_to_names(self):
        res, meta = self.res, self.meta
        pts = res.points
        self.assertEqual(pts["phase"][meta["undetermined"]], "undetermined")
        self.assertEqual(pts["phase"][meta["failed"]], "none")
        self.assertEqual(pts["status"][meta["failed"]], "failed")
        self.assertEqual(pts["status"][meta["drifting"]], "drifting")
        self.assertEqual(pts["status"][meta["partial"]], "ok")
        self.assertEqual(pts.codes["phase"][meta["failed"]], -1)
        np.testing.assert_array_equal(pts.codes["phase"], meta["phase"])
        self.assertTrue(set(pts["phase"]) <= {"none", "no_weakening", "weakening", "superlubric",
                                               "undetermined"})
        self.assertTrue({"no_weakening", "weakening", "superlubric"} <= set(pts["phase"]))
        jobs = res.jobs
        failed_jobs = np.flatnonzero(jobs["status"] == "failed")
        self.assertEqual(list(failed_jobs), [2 * meta["failed"], 2 * meta["failed"] + 1,
                                             2 * meta["partial"] + 1])
        self.assertTrue(np.all(jobs["phase"][failed_jobs] == "none"))
        self.assertEqual(list(pts["n_finished"][[meta["failed"], meta["partial"], 0]]), [0, 1, 2])

    def test_config_attributes_summary(self):
        res = self.res
        self.assertEqual(res.config["run"]["replicas"], 2)
        self.assertEqual(res.attrs["program"], "vibroshear")
        self.assertEqual(res.version, "0.1.0")
        self.assertEqual(res.summary["points"], res.points.n)
        self.assertIn("fit_c", res.summary)

    def test_series_by_row_and_id(self):
        res = self.res
        by_row = res.series(10)
        by_id = res.series(res.jobs["id_hex"][10])
        self.assertEqual(sorted(by_row), ["H", "mu", "t"])
        for k in by_row:
            np.testing.assert_array_equal(by_row[k], by_id[k])
        self.assertEqual(len(by_row["t"]), 100)
        with self.assertRaises(self.vr.ResultsError) as cm:
            res.series(3)
        self.assertIn(self.h5, str(cm.exception))
        self.assertIn("/jobs/series/" + res.jobs["id_hex"][3], str(cm.exception))
        with self.assertRaises(self.vr.ResultsError):
            res.series("ffffffffffffffff")

    def test_missing_parts_are_named(self):
        path = os.path.join(self.tmp.name, "broken.h5")
        write_results(path, replicas=2)
        with h5py.File(path, "r+") as h5:
            del h5["points/mu"]
        with self.assertRaises(self.vr.ResultsError) as cm:
            self.vr.load(path)
        self.assertIn(path, str(cm.exception))
        self.assertIn("/points/mu", str(cm.exception))
        with h5py.File(path, "r+") as h5:
            del h5["points"]
            del h5["jobs"]
        with self.assertRaises(self.vr.ResultsError) as cm:
            self.vr.load(path)
        self.assertIn("/jobs", str(cm.exception))
        with self.assertRaises(self.vr.ResultsError) as cm:
            self.res.points["no_such_column"]
        self.assertIn("/points/no_such_column", str(cm.exception))
        self.assertIn(self.h5, str(cm.exception))

    def test_old_layout_points_are_jobs(self):
        old, meta = self.old, self.old_meta
        self.assertTrue(old.legacy)
        self.assertEqual(old.points.n, old.jobs.n)
        self.assertEqual(old.points.n, meta["n"])
        np.testing.assert_array_equal(old.points["n_replicas"], 1)
        np.testing.assert_array_equal(old.points["first_job"], np.arange(meta["n"]))
        np.testing.assert_array_equal(old.jobs["replica"], 0)
        np.testing.assert_array_equal(old.jobs["point"], np.arange(meta["n"]))
        for k in (0, meta["failed"]):
            np.testing.assert_array_equal(old.replicas_of(k), [k])
        np.testing.assert_array_equal(old.points["mu"], old.jobs["mu"])
        self.assertTrue(np.all(np.isnan(old.points["mu_spread"])))
        self.assertEqual(old.points["phase"][meta["failed"]], "none")
        self.assertEqual(old.points["n_finished"][meta["failed"]], 0)
        self.assertEqual(old.points["status"][meta["drifting"]], "drifting")
        self.assertEqual(old.config["seed"], 1)

    def test_to_pandas(self):
        try:
            import pandas  # noqa: F401
        except ImportError:
            self.skipTest("pandas is not installed")
        df = self.res.to_pandas("points")
        self.assertEqual(len(df), self.res.points.n)
        self.assertEqual(df["phase"][self.meta["undetermined"]], "undetermined")
        self.assertEqual(len(self.res.to_pandas("jobs")), self.res.jobs.n)


class RealSweepTest(tiny_sweep.SweptOnce, ImageChecks):
    """The reader and the figures on files the C++ wrote: a tiny sweep with two replicas
    per point (configs/tiny.json, about a second) and tests/make_sample_results's file.
    Needs VIBROSHEAR_BIN (the vibroshear program) and VIBROSHEAR_SAMPLE_RESULTS; ctest
    sets both (tests/tools_tests.cmake), otherwise the tests are skipped."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.sample = os.environ.get("VIBROSHEAR_SAMPLE_RESULTS")
        cls.vr = vibroshear.results
        cls.mod = vibroshear.plot
        cls.res = cls.vr.load(cls.h5)

    def test_file_is_valid(self):
        proc = run("vibroshear.validate", self.h5)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)

    def test_points_combine_their_replicas(self):
        res = self.res
        pts, jobs = res.points, res.jobs
        self.assertFalse(res.legacy)
        self.assertEqual(res.config["run"]["replicas"], 2)
        self.assertEqual(jobs.n, 2 * pts.n)
        for k in range(pts.n):
            rows = res.replicas_of(k)
            self.assertEqual(list(jobs["replica"][rows]), [0, 1])
            self.assertEqual(pts["first_job"][k], rows[0])
            for name in ("p", "f", "A"):
                self.assertTrue(np.all(jobs[name][rows] == pts[name][k]))
            done = res.finished_replicas_of(k)
            self.assertEqual(pts["n_finished"][k], len(done))
            if len(done):
                self.assertAlmostEqual(pts["mu"][k], float(np.mean(jobs["mu"][done])), places=12)
            if len(done) >= 2:
                self.assertAlmostEqual(pts["mu_spread"][k], float(np.std(jobs["mu"][done], ddof=1)),
                                       places=12)
                self.assertGreaterEqual(pts["mu_err"][k], pts["mu_spread"][k] / math.sqrt(len(done)) - 1e-15)
        self.assertTrue(set(pts["phase"]) <= set(self.vr.PHASE_NAMES.values()))
        series = res.series(res.replicas_of(1)[1])
        self.assertEqual(len(series["t"]), len(series["mu"]))

    def test_boundaries_read_as_the_file_holds_them(self):
        b = self.res.boundaries
        self.assertIsNotNone(b)
        with h5py.File(self.h5, "r") as h5:
            g = h5["boundaries"]
            self.assertEqual(b.n, g["p"].shape[0])
            self.assertEqual(list(b["status"]), [x.decode() if isinstance(x, bytes) else x for x in g["status"][()]])
            np.testing.assert_array_equal(b["u_low"], g["u_low"][()])
        self.assertEqual(set(b["boundary"]), {"weakening", "superlubric"})
        self.assertNotIn("status", b.codes)   # text, not the jobs' status enum
        # Joined with itself: each (settings, p, A) and boundary once.
        joined = vibroshear.results.combine([self.res, self.vr.load(self.h5)])
        self.assertEqual(joined.boundaries.n, b.n)
        self.assertEqual(list(joined.boundaries["row"]), list(range(b.n)))

    def test_figures_draw_the_points(self):
        import matplotlib.pyplot as plt

        res = self.mod.read(self.h5)
        pts = res.results.points
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        got = sorted((x, y) for x, y, _ in plotted_points(fig))
        plt.close(fig)
        want = sorted((pts["u"][k], pts["mu"][k]) for k in range(pts.n)
                      if pts["n_finished"][k] > 0 and not pts["reference"][k] and pts["u"][k] > 0
                      and pts["mu"][k] > 0)
        self.assertEqual(got, want)
        self.assertGreater(len(want), 0)
        out = os.path.join(self.tmp.name, "figs")
        proc = run(PLOT, self.h5, "--out", out, "--dpi", "80")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("%d state point(s), %d job(s) (2 replica(s) each)" % (pts.n, 2 * pts.n), proc.stdout)
        for name in FIGURES:
            self.assertTrue(os.path.isfile(os.path.join(out, name + ".png")), name)

    def test_file_before_replicas_reads_as_one_replica_per_point(self):
        """The same file with /points and the replica columns taken out, as written
        before replicas existed (replica 1 of each point dropped)."""
        path = os.path.join(self.tmp.name, "old.h5")
        keep = np.flatnonzero(self.res.jobs["replica"] == 0)
        with h5py.File(self.h5, "r") as src, h5py.File(path, "w") as dst:
            for k, v in src.attrs.items():
                dst.attrs[k] = v
            g = dst.create_group("jobs")
            for name, ds in src["jobs"].items():
                if isinstance(ds, h5py.Dataset) and name not in ("replica", "point", "seed", "mu_run_err"):
                    data = ds[()][keep]
                    if name in ("phase", "phase_predicted"):
                        data = np.where((data < 0) | (data > 2), 0, data).astype(np.int8)
                        g.create_dataset(name, data=data,
                                         dtype=h5py.enum_dtype(PHASE_ENUM_V1, basetype="i1"))
                    else:
                        g.create_dataset(name, data=data, dtype=ds.dtype)
        old = self.vr.load(path)
        self.assertTrue(old.legacy)
        self.assertEqual(old.points.n, len(keep))
        np.testing.assert_array_equal(old.points["mu"], self.res.jobs["mu"][keep])
        np.testing.assert_array_equal(old.points["n_replicas"], 1)
        out = os.path.join(self.tmp.name, "figs_old")
        proc = run(PLOT, path, "--out", out, "--dpi", "80")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("(1 replica(s) each)", proc.stdout)

    def test_sample_file(self):
        if not self.sample or not os.path.isfile(self.sample):
            self.skipTest("VIBROSHEAR_SAMPLE_RESULTS is not set")
        res = self.vr.load(self.sample)
        pts = res.points
        failed = np.flatnonzero(pts["status"] == "failed")
        self.assertTrue(len(failed))
        self.assertTrue(np.all(pts["phase"][failed] == "none"))
        self.assertTrue(np.all(pts["n_finished"][failed] == 0))
        for k in range(pts.n):
            self.assertEqual(res.replicas_of(k)[0], pts["first_job"][k])
        self.assertEqual(res.points.n, res.summary.get("points", res.points.n))


if __name__ == "__main__":
    unittest.main()
