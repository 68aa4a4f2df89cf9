"""Tests of vibroshear.plot: every figure of a synthetic results file (with replicas and
as written before /points existed), what goes into each (checked on the figure objects),
the images the command writes, and its errors.

    PYTHONPATH=tools /usr/bin/python3 tests/test_plot.py [-v] [TestCase[.test]]

(or with the package installed: docs/python.md). The tool runs as `python3 -m
vibroshear.plot`, as a user would.
"""

import math
import os
import tempfile
import unittest

import numpy as np
import h5py

import vibroshear.plot
from synthetic_results import predicted, write_results
from tool_checks import FIGURES, PLOT, ImageChecks, matplotlib_rgba, plotted_points, run


class PlotResultsTest(unittest.TestCase, ImageChecks):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.h5 = os.path.join(cls.tmp.name, "results.h5")
        cls.meta = write_results(cls.h5)
        cls.out = os.path.join(cls.tmp.name, "figs")
        cls.proc = run(PLOT, cls.h5, "--out", cls.out, "--pdf", "--dpi", "150")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_runs_and_writes_every_figure(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        for name in FIGURES:
            self.assert_real_png(os.path.join(self.out, name + ".png"))
            pdf = os.path.join(self.out, name + ".pdf")
            self.assertTrue(os.path.isfile(pdf), pdf)
            with open(pdf, "rb") as fh:
                self.assertEqual(fh.read(4), b"%PDF")

    def test_prints_files_and_failed_count(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        for name in FIGURES:
            self.assertIn(os.path.join(self.out, name + ".png"), self.proc.stdout)
        self.assertIn("1 failed", self.proc.stdout)
        self.assertIn("1 drifting", self.proc.stdout)

    def test_default_resolution_is_300_dpi(self):
        out = os.path.join(self.tmp.name, "figs300")
        proc = run(PLOT, self.h5, "--out", out)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        import matplotlib.image as mpimg

        img = mpimg.imread(os.path.join(out, "mu_vs_u.png"))
        self.assertGreater(img.shape[1], 1800)  # 6.4 in wide at 300 dpi, before trimming

    def test_plain_int8_enums_and_no_summary(self):
        h5 = os.path.join(self.tmp.name, "plain.h5")
        write_results(h5, plain_enums=True, with_summary=False)
        out = os.path.join(self.tmp.name, "plain")
        proc = run(PLOT, h5, "--out", out, "--dpi", "100")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for name in FIGURES:
            self.assert_real_png(os.path.join(out, name + ".png"), 300, 200)


class PlotLogicTest(unittest.TestCase):
    """What goes into the figures, checked on the figure objects themselves."""

    @classmethod
    def setUpClass(cls):
        cls.mod = vibroshear.plot
        cls.tmp = tempfile.TemporaryDirectory()
        cls.h5 = os.path.join(cls.tmp.name, "results.h5")
        cls.meta = write_results(cls.h5)
        cls.res = cls.mod.read(cls.h5)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_reads_enums_and_flags(self):
        res, meta = self.res, self.meta
        self.assertEqual(res.n, meta["n"])
        self.assertEqual(list(np.flatnonzero(~res.valid)), [meta["failed"]])
        self.assertEqual(list(np.flatnonzero(res.drifting)), [meta["drifting"]])
        # A failed job has no phase: its placeholder in the old layout reads as none.
        want = meta["phase"].astype(np.int64)
        want[meta["failed"]] = -1
        np.testing.assert_array_equal(res.phase, want)
        np.testing.assert_array_equal(res.phase_predicted, meta["phase_predicted"])
        self.assertEqual(int(res.reference.sum()), 3)

    def test_predicted_phase_rule(self):
        p = np.array([1.0, 1.0, 1.0, 0.01, 0.01])
        f = np.array([0.0, 0.04, 0.1, 5.0, 1.0])
        A = np.array([0.0, 1.0, 1.0, 1.0, 1.0])
        got = self.mod.predicted_phase(p, f, A)
        want = [predicted(*args) for args in zip(p, f, A)]
        np.testing.assert_array_equal(got, want)
        self.assertEqual(list(got), [0, 0, 1, 2, 1])

    def test_mu_vs_u_plots_every_valid_vibrated_job_once(self):
        import matplotlib.pyplot as plt

        res = self.res
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        got = sorted((x, y) for x, y, _ in plotted_points(fig))
        plt.close(fig)
        want = sorted((res["u"][i], res["mu"][i]) for i in range(res.n)
                      if res["u"][i] > 0 and i != self.meta["failed"])
        self.assertEqual(len(want), res.n - 3 - 1)  # minus the references and the failed job
        self.assertEqual(got, want)

    def test_failed_job_left_out_by_its_status(self):
        import matplotlib.pyplot as plt

        h5 = os.path.join(self.tmp.name, "failed_values.h5")
        write_results(h5, failed_keeps_values=True)
        res = self.mod.read(h5)
        i = self.meta["failed"]
        self.assertTrue(np.isfinite(res["mu"][i]) and res["u"][i] > 0)
        colours = self.mod.pressure_colours(res.pressures())
        for make in (lambda: self.mod.fig_mu_vs_u(res, colours),
                     lambda: self.mod.fig_vs_gamma(res, colours, "mu_over_mu0",
                                                   "mu_over_mu0_err", "ratio")):
            fig = make()
            points = [(x, y) for x, y, _ in plotted_points(fig)]
            plt.close(fig)
            self.assertEqual(len(points), res.n - 4)
            self.assertNotIn((res["u"][i], res["mu"][i]), points)
            self.assertNotIn((res["Gamma"][i], res["mu_over_mu0"][i]), points)

    def test_drifting_job_is_hollow_and_only_it(self):
        import matplotlib.pyplot as plt

        res = self.res
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        points = plotted_points(fig)
        plt.close(fig)
        i = self.meta["drifting"]
        hollow = [(x, y) for x, y, face in points
                  if np.allclose(matplotlib_rgba(face), (1, 1, 1, 1))]
        self.assertEqual(hollow, [(res["u"][i], res["mu"][i])])

    def test_histogram_selection(self):
        res = self.res
        jobs = res.jobs
        for p, ref, top in self.mod.histogram_selection(res):
            self.assertTrue(jobs["reference"][ref] and jobs["p"][ref] == p)
            rows = [i for i in range(res.n) if res["p"][i] == p and not res.reference[i]
                    and res.valid[i]]
            self.assertEqual(top, max(rows, key=lambda i: res["Gamma"][i]))  # old file: job = point

    def test_phase_diagram_rings_mismatches(self):
        import matplotlib.pyplot as plt

        mismatched = [(self.res["p"][i], 2 * math.pi * self.res["f"][i])
                      for i in range(self.res.n)
                      if self.res.valid[i] and not self.res.reference[i]
                      and self.res.phase[i] != self.res.phase_predicted[i]]
        self.assertTrue(mismatched, "the synthetic data should contain a mismatch")
        fig = self.mod.fig_phase_diagram(self.res)
        rings = []
        for ax in fig.axes:
            for line in ax.lines:
                if line.get_marker() == "o" and line.get_markerfacecolor() == "none" \
                        and line.get_markersize() >= 10:
                    rings.extend(zip(line.get_xdata(), line.get_ydata()))
        plt.close(fig)
        self.assertEqual(sorted(rings), sorted(mismatched))


class PlotPointsTest(unittest.TestCase, ImageChecks):
    """The figures of a file with replicas: points from /points, phases undetermined and
    none, histograms from single jobs."""

    @classmethod
    def setUpClass(cls):
        cls.mod = vibroshear.plot
        cls.tmp = tempfile.TemporaryDirectory()
        cls.h5 = os.path.join(cls.tmp.name, "replicas.h5")
        cls.meta = write_results(cls.h5, replicas=2)
        cls.res = cls.mod.read(cls.h5)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_mu_vs_u_draws_every_finished_point_once(self):
        import matplotlib.pyplot as plt

        res = self.res
        pts = res.results.points
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        got = sorted((x, y) for x, y, _ in plotted_points(fig))
        plt.close(fig)
        drawn = [k for k in range(pts.n) if pts["n_finished"][k] > 0 and not pts["reference"][k]
                 and pts["u"][k] > 0]
        self.assertEqual(len(got), len(drawn))
        self.assertEqual(len(got), pts.n - 3 - 1)  # the references and the failed point
        self.assertEqual(got, sorted((pts["u"][k], pts["mu"][k]) for k in drawn))
        k = self.meta["partial"]  # one replica failed: drawn by its point's mu
        self.assertIn((pts["u"][k], pts["mu"][k]), got)

    def test_error_bars_are_the_points_mu_err(self):
        import matplotlib.pyplot as plt
        from matplotlib.collections import LineCollection

        res = self.res
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        half = []
        for coll in fig.axes[0].collections:
            if isinstance(coll, LineCollection):
                for seg in coll.get_segments():
                    if len(seg) == 2 and seg[0][0] == seg[1][0]:
                        half.append((seg[0][0], round(abs(seg[1][1] - seg[0][1]) / 2, 12)))
        plt.close(fig)
        pts = res.results.points
        want = [(pts["u"][k], round(pts["mu_err"][k], 12)) for k in range(pts.n)
                if res.valid[k] and not res.reference[k] and pts["u"][k] > 0]
        self.assertEqual(sorted(half), sorted(want))

    def phase_lines(self, fig):
        out = {}
        for ax in fig.axes:
            for line in ax.lines:
                gid = line.get_gid()
                if gid:  # each panel is one amplitude: (its title, x, y)
                    out.setdefault(gid, []).extend((ax.get_title(), x, y) for x, y in
                                                   zip(line.get_xdata(), line.get_ydata()))
        return out

    def test_phase_diagram_undetermined_and_failed(self):
        import matplotlib.pyplot as plt

        res, meta = self.res, self.meta
        fig = self.mod.fig_phase_diagram(res)
        lines = self.phase_lines(fig)
        labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
        plt.close(fig)
        at = lambda k: (self.mod.a_label(res["A"][k]), res["p"][k], 2 * math.pi * res["f"][k])  # noqa: E731
        self.assertEqual(lines.get("phase:3"), [at(meta["undetermined"])])
        phased = [xy for gid, xys in lines.items() if gid.startswith("phase:") for xy in xys]
        self.assertNotIn(at(meta["failed"]), phased)
        self.assertEqual(lines.get("failed"), [at(meta["failed"])])
        self.assertNotIn(at(meta["undetermined"]), lines.get("mismatch", []))
        # Every vibrated finished point has exactly one phase marker.
        want = sorted(at(k) for k in range(res.n) if res.valid[k] and not res.reference[k])
        self.assertEqual(sorted(phased), want)
        self.assertTrue(any("undetermined" in t for t in labels), labels)
        self.assertTrue(any(t.startswith("failed") for t in labels), labels)

    def test_histograms_from_replica_zero(self):
        res = self.res
        jobs = res.jobs
        for p, ref, top in self.mod.histogram_selection(res):
            self.assertEqual(jobs["replica"][ref], 0)
            self.assertTrue(jobs["reference"][ref] and jobs["p"][ref] == p)
            k = jobs["point"][top]
            self.assertEqual(top, res.results.points["first_job"][k])
        # A point whose replica 0 failed stands by its first finished replica.
        self.assertIsNone(res.histogram_job(self.meta["failed"]))

    def test_command_line(self):
        out = os.path.join(self.tmp.name, "figs")
        proc = run(PLOT, self.h5, "--out", out, "--dpi", "100")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for name in FIGURES:
            self.assert_real_png(os.path.join(out, name + ".png"), 300, 200)
        self.assertIn("45 state point(s), 90 job(s) (2 replica(s) each)", proc.stdout)
        self.assertIn("3 job(s) failed", proc.stdout)
        self.assertIn("1 failed point(s)", proc.stdout)
        self.assertIn("1 point(s) of undetermined phase", proc.stdout)


class PlotErrorTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.tmp.cleanup()

    def assert_fails_naming(self, path):
        out = os.path.join(self.tmp.name, "figs")
        proc = run(PLOT, path, "--out", out)
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn(path, proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "mu_vs_u.png")))
        return proc

    def test_missing_file(self):
        self.assert_fails_naming(os.path.join(self.tmp.name, "nope.h5"))

    def test_other_program(self):
        path = os.path.join(self.tmp.name, "other.h5")
        write_results(path, program="somethingelse")
        proc = self.assert_fails_naming(path)
        self.assertIn("not a vibroshear results file", proc.stderr)

    def test_hdf5_without_program(self):
        path = os.path.join(self.tmp.name, "bare.h5")
        with h5py.File(path, "w") as h5:
            h5.create_dataset("x", data=[1, 2, 3])
        self.assert_fails_naming(path)

    def test_not_hdf5(self):
        path = os.path.join(self.tmp.name, "text.h5")
        with open(path, "w") as fh:
            fh.write("p,f,A,mu\n1,0,0,0.3\n")
        self.assert_fails_naming(path)


if __name__ == "__main__":
    unittest.main()
