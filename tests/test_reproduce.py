"""Tests of vibroshear.reproduce as a whole: the study's grid run as several sweeps and
joined, the command line as a user runs it (the report, the figures, the rules, the
errors), and a real tiny sweep (tests/tiny_sweep.py) through the whole tool. The helpers
and the claims one by one: tests/test_reproduce_helpers.py, tests/test_reproduce_claims.py.

    PYTHONPATH=tools /usr/bin/python3 tests/test_reproduce.py [-v] [TestCase[.test]]
"""

import json
import os
import unittest

import numpy as np

import tiny_sweep
import vibroshear
import vibroshear.plot
import vibroshear.reproduce as rp
from study_picture import BINS, FREQS, STUDY_P, Picture, TempDir, points, run, verdicts, write_file


class StagesTest(TempDir, unittest.TestCase):
    """The study's grid run as several sweeps (one per pressure, as results/paper/ does):
    the joined files give the verdicts of one file of the whole grid, and files that
    cannot be one grid are refused with the reason."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.whole = cls.file("whole")
        cls.stages = [cls.file("stage_p%g" % p, pressures=[p]) for p in STUDY_P]

    def test_joined_stages_judge_as_the_whole_grid(self):
        whole = verdicts(self.whole)
        joined = verdicts(self.stages)
        for number in whole:
            self.assertEqual(joined[number].verdict.word, whole[number].verdict.word, "claim %d" % number)
            if number != 2:  # claim 2 reads the histograms, drawn from each file's own random numbers
                self.assertEqual(joined[number].markdown(), whole[number].markdown(), "claim %d" % number)

    def test_joined_tables_keep_replicas_with_their_points(self):
        vr = vibroshear

        res = vr.load_many(self.stages)
        self.assertEqual(res.points.n, vr.load(self.whole).points.n)
        self.assertEqual(res.sources, self.stages)
        for row in range(res.points.n):
            jobs = res.replicas_of(row)
            self.assertEqual(len(jobs), 1)
            for k in ("p", "f", "A"):
                self.assertEqual(res.jobs[k][jobs[0]], res.points[k][row])
        self.assertEqual(res.hist.shape, (res.jobs.n, BINS))
        self.assertEqual(res.summary, {})

    def test_the_fit_line_is_the_claims_fit(self):
        pts = rp.load_points(self.stages)
        sel = rp.fit_selection(pts, rp.Rules())
        fit = rp.fit_c_over_u(pts["u"][sel], pts["mu"][sel], pts["mu_err"][sel])
        self.assertEqual((pts.fit_c, pts.fit_c_err), (fit["c"], fit["err"]))

    def test_the_same_point_with_other_numbers_refused(self):
        other = self.file("other_p1", pressures=[1.0], picture=Picture(mu0=0.25))
        proc = run(self.stages[0], other, "--no-figures")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("both hold the state point p = 1, f = 0, A = 0, with different mu", proc.stderr)
        self.assertIn(self.stages[0], proc.stderr)
        self.assertIn(other, proc.stderr)

    def test_the_same_point_with_the_same_numbers_kept_once(self):
        """A pressure's reference run in two parts: identical rows, kept once."""
        vr = vibroshear

        joined = vr.load_many([self.stages[0], self.whole])  # p = 1 rows identical (same picture, same draws)
        whole = vr.load(self.whole)
        self.assertEqual(joined.points.n, whole.points.n)
        self.assertEqual(joined.jobs.n, whole.jobs.n)
        self.assertEqual(sorted(zip(joined.points["p"], joined.points["f"], joined.points["A"])),
                         sorted(zip(whole.points["p"], whole.points["f"], whole.points["A"])))
        for row in range(joined.points.n):
            (job,) = joined.replicas_of(row)
            self.assertEqual(joined.jobs["mu"][job], joined.points["mu"][row])
            self.assertEqual(joined.points["first_job"][row], job)

    def test_different_settings_refused_naming_the_key(self):
        import h5py

        path = self.file("other_scene", pressures=[5.0])
        with h5py.File(path, "a") as h5:
            config = json.loads(h5.attrs["config"])
            config["scene"] = {"particles": 800}
            h5.attrs["config"] = json.dumps(config)
        proc = run(self.stages[0], path, "--no-figures")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("sweeps of different settings cannot be joined: scene (null vs {\"particles\": 800}) differs",
                      proc.stderr)

    def test_points_at_other_settings_are_other_points(self):
        """Two rows of one (p, f, A) at different settings (a setting axis) are two points."""
        import h5py
        vr = vibroshear

        path = self.file("two_settings", pressures=[5.0])
        with h5py.File(path, "a") as h5:
            n = len(h5["points"]["p"])
            for group in ("points", "jobs"):
                h5[group].create_dataset("dt_fraction", data=np.full(n, 0.05))
        other = os.path.join(self.tmp.name, "two_settings_b.h5")
        write_file(other, pressures=[5.0])
        with h5py.File(other, "a") as h5:
            n = len(h5["points"]["p"])
            for group in ("points", "jobs"):
                h5[group].create_dataset("dt_fraction", data=np.full(n, 0.02))
        joined = vr.load_many([path, other])
        self.assertEqual(joined.points.n, 2 * n)

    def test_replicas_may_differ(self):
        import h5py
        vr = vibroshear

        path = self.file("more_replicas", pressures=[5.0])
        with h5py.File(path, "a") as h5:
            config = json.loads(h5.attrs["config"])
            config["run"]["replicas"] = 3
            h5.attrs["config"] = json.dumps(config)
        self.assertEqual(vr.load_many([self.stages[0], path]).points.n, 2 * (1 + 2 * len(FREQS)))

    def test_command_line_names_every_file(self):
        proc = run(*self.stages, "--no-figures")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for path in self.stages:
            self.assertIn("- File: `%s`" % path, proc.stdout)
        self.assertIn("The files' configs plan p = 1, 5, 10, 50, 100", proc.stdout)
        self.assertNotIn("Partial grid", proc.stdout)


class CommandLineTest(TempDir, unittest.TestCase):
    """The tool as a user runs it: the report, the figures, the rules, the errors."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.path = cls.file("cli", pressures=[1.0, 10.0, 100.0])
        cls.out = os.path.join(cls.tmp.name, "figs")
        cls.report = os.path.join(cls.tmp.name, "report.md")
        cls.proc = run(cls.path, "--out", cls.out, "--report", cls.report, "--pdf", "--dpi", "80")

    def test_report_holds_every_claim_and_the_rules(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        with open(self.report) as fh:
            text = fh.read()
        for k in range(1, 8):
            self.assertIn("\n## %d. " % k, text)
        self.assertIn("## Rules", text)
        for f in rp.dataclasses.fields(rp.Rules):
            self.assertIn("| `%s` |" % f.name, text)
        self.assertIn("the study's p = 5, 50 missing", text)
        self.assertIn("Fig. 3b", text)

    def test_figures_written(self):
        import matplotlib.image as mpimg

        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        for name in rp.FIGURES:
            if name in ("fig2a_H_series", "fig2b_snapshots"):  # no time series, no snapshots: not made
                self.assertFalse(os.path.exists(os.path.join(self.out, name + ".png")), name)
                continue
            png = os.path.join(self.out, name + ".png")
            self.assertTrue(os.path.isfile(png), png)
            self.assertGreater(os.path.getsize(png), 10000, png)
            img = mpimg.imread(png)
            self.assertGreater(float(img[..., :3].std()), 0.02, png)
            with open(os.path.join(self.out, name + ".pdf"), "rb") as fh:
                self.assertEqual(fh.read(4), b"%PDF")
            self.assertIn(png, self.proc.stderr)

    def test_a_rule_from_the_command_line(self):
        # mu0 = 0.19 at p = 100: a band of 0.001 around 0.25 makes its part disagree.
        proc = run(self.path, "--no-figures", "--mu0-claim", "0.25", "--mu0-band", "0.001")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("| 1. Friction at rest mu0: falls with p; 0.25 at p >> 5 | **disagrees** (falls with p: agrees; "
                      "0.25 at p >> 5: disagrees) |", proc.stdout)
        self.assertIn("| `mu0_claim` | 0.25 |", proc.stdout)
        proc = run(self.path, "--no-figures")
        self.assertIn("| 1. Friction at rest mu0: falls with p; 0.2 at p >> 5 | **agrees** (falls with p: agrees; "
                      "0.2 at p >> 5: agrees) |", proc.stdout)

    def test_against_another_file(self):
        # Against itself every claim is the same; against a grid without p = 100 the claims
        # that need p >> 5 are not decidable there.
        proc = run(self.path, "--no-figures", "--against", self.path)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("## Against `%s`" % self.path, proc.stdout)
        table = proc.stdout.split("## Against", 1)[1].split("\n## ", 1)[0]
        rows = [line for line in table.splitlines() if line.startswith("| ") and line[2].isdigit()]
        self.assertEqual(len(rows), 7)
        self.assertTrue(all(line.rstrip(" |").split("| ")[-1].startswith("the same") for line in rows), table)
        low = self.file("against_low", pressures=[1.0, 10.0])
        proc = run(self.path, "--no-figures", "--against", low)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        table = proc.stdout.split("## Against", 1)[1].split("\n## ", 1)[0]
        self.assertIn("decidable now", table)
        proc = run(self.path, "--no-figures", "--against", os.path.join(self.tmp.name, "nope.h5"))
        self.assertEqual(proc.returncode, 2)
        self.assertIn("nope.h5", proc.stderr)

    def test_missing_file_named(self):
        missing = os.path.join(self.tmp.name, "nope.h5")
        proc = run(missing, "--no-figures")
        self.assertEqual(proc.returncode, 2)
        self.assertIn(missing, proc.stderr)
        self.assertIn("no such file", proc.stderr)

    def test_setting_axes_refused_naming_them(self):
        import h5py

        path = self.file("settings")
        with h5py.File(path, "a") as h5:
            n = len(h5["points"]["p"])
            h5["points"].create_dataset("dt_fraction", data=np.where(np.arange(n) % 2 == 0, 0.02, 0.05))
            h5["points"].create_dataset("particles", data=np.full(n, 3150, dtype=np.int64))
        proc = run(path, "--no-figures")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("dt_fraction (0.02, 0.05)", proc.stderr)
        self.assertNotIn("particles", proc.stderr)  # one value: not an axis

    def test_fig5_is_the_unit_amplitude_only(self):
        pr = vibroshear.plot
        import matplotlib.pyplot as plt

        pts = points(self.path)
        fig = pr.fig_phase_diagram(pts, amplitudes=[1.0])
        titles = [ax.get_title() for ax in fig.axes if ax.get_visible() and ax.get_title()]
        plt.close(fig)
        self.assertEqual(titles, ["$A/d = 1$"])


class RealSweepTest(TempDir, unittest.TestCase):
    """A real tiny sweep (configs/tiny.json, two replicas) through the whole tool; needs
    VIBROSHEAR_BIN (ctest sets it), else skipped."""

    def test_tiny_sweep_goes_through(self):
        tiny_sweep.vibroshear_bin()
        _, h5 = tiny_sweep.run(self.tmp.name, "tiny", lambda c: c["run"].update(replicas=2))
        out = os.path.join(self.tmp.name, "figs")
        proc = run(h5, "--out", out, "--dpi", "60")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for k in range(1, 8):
            self.assertIn("\n## %d. " % k, proc.stdout)
        self.assertIn("the study's p = 5, 10, 50, 100 missing", proc.stdout)
        self.assertTrue(os.path.isfile(os.path.join(out, "fig3a_mu_vs_u.png")))
        self.assertNotIn("Traceback", proc.stderr)

    def test_stages_join_to_the_one_sweep_bit_for_bit(self):
        """configs/tiny.json's two pressures as one sweep and as two: the joined tables are
        the one sweep's, every number (job ids and seeds do not depend on the grid), and a
        job's series is read from its own file."""
        vr = vibroshear

        tiny_sweep.vibroshear_bin()
        _, whole = tiny_sweep.run(self.tmp.name, "tiny_whole", lambda c: None)
        parts = [tiny_sweep.run(self.tmp.name, "tiny_p%g" % p, lambda c, p=p: c["grid"].update(pressure=[p]))[1]
                 for p in (1, 4)]
        one, joined = vr.load(whole), vr.load_many(parts)
        for table in ("points", "jobs"):
            a, b = getattr(one, table), getattr(joined, table)
            self.assertEqual(a.n, b.n)
            for name in a:
                if name in ("wall_time",):
                    continue
                np.testing.assert_array_equal(np.asarray(a[name]), np.asarray(b[name]), "%s/%s" % (table, name))
        last = joined.jobs.n - 1
        np.testing.assert_array_equal(joined.series(last)["mu"], one.series(last)["mu"])
        self.assertTrue(joined.has_series())
        # A part run again (p = 1 twice): its points are the same bit for bit, kept once.
        again = vr.load_many([parts[0], whole])
        self.assertEqual((again.points.n, again.jobs.n), (one.points.n, one.jobs.n))
        np.testing.assert_array_equal(again.points["mu"], one.points["mu"])
        np.testing.assert_array_equal(again.series(last)["H"], one.series(last)["H"])


if __name__ == "__main__":
    unittest.main()
