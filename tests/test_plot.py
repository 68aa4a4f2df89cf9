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
from tool_checks import (FIGURES, PLOT, ImageChecks, legend_labels, matplotlib_rgba, overlay_points,
                         plotted_points, run)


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


class PlotFlagsTest(unittest.TestCase):
    """Bistable points (ringed, both branches drawn), points whose peak overlap passed the
    bound (a cross), and the statement of what the error bars are, on the figure objects:
    a file with two replicas and the flags' datasets, one of lone runs in the layout
    before /points, one with replicas but without the flags' datasets."""

    @classmethod
    def setUpClass(cls):
        cls.mod = vibroshear.plot
        cls.tmp = tempfile.TemporaryDirectory()
        cls.h5 = os.path.join(cls.tmp.name, "flags.h5")
        cls.meta = write_results(cls.h5, replicas=2, flags=True)
        cls.res = cls.mod.read(cls.h5)
        cls.lone = os.path.join(cls.tmp.name, "lone.h5")
        write_results(cls.lone)
        cls.noflags = os.path.join(cls.tmp.name, "noflags.h5")
        cls.noflags_meta = write_results(cls.noflags, replicas=2)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def figures(self, res):
        colours = self.mod.pressure_colours(res.pressures())
        return {
            "mu_vs_u": (self.mod.fig_mu_vs_u(res, colours), "u", "mu"),
            "mu_ratio": (self.mod.fig_vs_gamma(res, colours, "mu_over_mu0", "mu_over_mu0_err", "r",
                                               branches=(self.mod.branch_ratio(res, "mu_dense"),
                                                         self.mod.branch_ratio(res, "mu_dilated"))),
                         "Gamma", "mu_over_mu0"),
            "H": (self.mod.fig_vs_gamma(res, colours, "H_mean", "H_err", "H",
                                        branches=(res["H_dense"], res["H_dilated"])), "Gamma", "H_mean"),
            "sigma": (self.mod.fig_vs_gamma(res, colours, "sigma_H_over_H", "sigma_H_over_H_err", "s"),
                      "Gamma", "sigma_H_over_H"),
            "eps": (self.mod.fig_energy_penalty(res, colours), "u", "energy_penalty"),
        }

    def labels(self, fig):
        return [t.replace("\n", " ") for t in legend_labels(fig)]

    def test_reads_the_flags(self):
        res, meta = self.res, self.meta
        self.assertEqual(list(np.flatnonzero(res.bistable)), [meta["bistable"]])
        # The replica that overlapped 0.08 d, and the point whose other replica failed at 0.31 d.
        self.assertEqual(list(np.flatnonzero(res.overlap_exceeded)), sorted([meta["overlap"], meta["partial"]]))
        self.assertEqual(res.max_overlap_bound, 0.05)

    def test_bistable_ringed_with_both_branches(self):
        import matplotlib.pyplot as plt

        res, k = self.res, self.meta["bistable"]
        pts = res.results.points
        for name, (fig, xname, yname) in self.figures(res).items():
            labels = self.labels(fig)
            self.assertEqual(overlay_points(fig, "bistable"), [(res[xname][k], res[yname][k])], name)
            self.assertIn(self.mod.bistable_label().replace("\n", " "), labels, name)
            dense, dilated = overlay_points(fig, "branch:dense"), overlay_points(fig, "branch:dilated")
            if name == "mu_vs_u":
                self.assertEqual(dense, [(res["u"][k], pts["mu_dense"][k])])
                self.assertEqual(dilated, [(res["u"][k], pts["mu_dilated"][k])])
            elif name == "H":
                self.assertEqual(dense, [(res["Gamma"][k], pts["H_dense"][k])])
                self.assertEqual(dilated, [(res["Gamma"][k], pts["H_dilated"][k])])
                self.assertLess(pts["H_dense"][k], pts["H_dilated"][k])
            elif name == "mu_ratio":
                self.assertAlmostEqual(dense[0][1], pts["mu_dense"][k] / pts["mu0"][k])
            else:  # no branch values of sigma_H/H_bar or eps
                self.assertEqual(dense + dilated, [])
            if dense:
                self.assertIn("dense branch's mean", labels)
                self.assertIn("dilated branch's mean", labels)
            plt.close(fig)

    def test_overlap_exceeded_crossed(self):
        import matplotlib.pyplot as plt

        res = self.res
        flagged = np.flatnonzero(res.overlap_exceeded)
        for name, (fig, xname, yname) in self.figures(res).items():
            self.assertEqual(overlay_points(fig, "overlap_exceeded"),
                             sorted((res[xname][k], res[yname][k]) for k in flagged), name)
            self.assertIn("×: peak overlap > scene.max_overlap (0.05 d)", self.labels(fig), name)
            plt.close(fig)
        fig = self.mod.fig_phase_diagram(res)
        want = sorted((res["p"][k], 2 * math.pi * res["f"][k]) for k in flagged)
        self.assertEqual(overlay_points(fig, "overlap_exceeded"), want)
        self.assertEqual(overlay_points(fig, "bistable"),
                         [(res["p"][self.meta["bistable"]], 2 * math.pi * res["f"][self.meta["bistable"]])])
        labels = self.labels(fig)
        self.assertIn(self.mod.bistable_label().replace("\n", " "), labels)
        self.assertIn("×: peak overlap > scene.max_overlap (0.05 d)", labels)
        plt.close(fig)

    def test_error_bars_stated_mixed(self):
        import matplotlib.pyplot as plt

        # Two replicas everywhere but at the point whose second replica failed: a mix.
        vibrated = self.res.valid & ~self.res.reference
        n_lone = int(np.sum(vibrated & (self.res.n_finished == 1)))
        self.assertEqual(n_lone, 1)
        for name, (fig, _, _) in self.figures(self.res).items():
            labels = self.labels(fig)
            self.assertIn("bars: combined error of 2 replicas (docs/model.md §4), %d point(s)"
                          % (vibrated.sum() - n_lone), labels, name)
            self.assertIn("bars: one run's error (a lower bound: runs differing only in seed scatter 2 to 13 "
                          "times more at rest), 1 point(s)", labels, name)
            plt.close(fig)

    def test_error_bars_stated_lone_runs_and_no_flags(self):
        import matplotlib.pyplot as plt

        res = self.mod.read(self.lone)  # before /points: no flags' datasets, one run per point
        self.assertFalse(res.bistable.any())
        self.assertFalse(res.overlap_exceeded.any())  # the one job past the bound failed
        for name, (fig, _, _) in self.figures(res).items():
            labels = self.labels(fig)
            self.assertIn("bars: " + self.mod.ONE_RUN_ERROR, labels, name)
            self.assertFalse([t for t in labels if "combined error" in t], name)
            self.assertEqual(overlay_points(fig, "bistable"), [])
            plt.close(fig)
        fig = self.mod.fig_phase_diagram(res)
        self.assertIn("phase intervals: " + self.mod.ONE_RUN_ERROR, self.labels(fig))
        plt.close(fig)

    def test_without_flag_datasets_overlap_from_max_overlap(self):
        import matplotlib.pyplot as plt

        res = self.mod.read(self.noflags)
        self.assertNotIn("overlap_exceeded", res.results.points)
        self.assertFalse(res.bistable.any())
        # The partial point's failed replica reached 0.31 d: its max_overlap passes 0.05.
        self.assertEqual(list(np.flatnonzero(res.overlap_exceeded)), [self.noflags_meta["partial"]])
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        self.assertEqual(len(overlay_points(fig, "overlap_exceeded")), 1)
        plt.close(fig)

    def test_error_statement(self):
        st = self.mod.error_statement
        self.assertEqual(st([4, 4, 4]), ["bars: combined error of 4 replicas (docs/model.md §4)"])
        self.assertEqual(st([2, 4, 3]), ["bars: combined error of 2 to 4 replicas (docs/model.md §4)"])
        self.assertEqual(st([1, 1]), ["bars: " + self.mod.ONE_RUN_ERROR])
        self.assertEqual(st([1, 4, 4, 0]), ["bars: combined error of 4 replicas (docs/model.md §4), 2 point(s)",
                                            "bars: %s, 1 point(s)" % self.mod.ONE_RUN_ERROR])
        self.assertEqual(st([]), [])

    def test_command_line_draws_the_flags(self):
        out = os.path.join(self.tmp.name, "figs")
        proc = run(PLOT, self.h5, "--out", out, "--dpi", "60")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for name in FIGURES:
            self.assertTrue(os.path.isfile(os.path.join(out, name + ".png")), name)
        self.assertIn("1 bistable point(s) (replicas on two branches) ringed", proc.stdout)
        self.assertIn("2 point(s) whose peak overlap passed scene.max_overlap (0.05 d) marked with a cross", proc.stdout)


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
