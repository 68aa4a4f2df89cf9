"""Tests of the figures of vibroshear.reproduce, numbered as the study's: the list the
report and --help print, Fig. 2a from time series, Fig. 2b from a snapshot folder (given
or found next to a file), Fig. 3b's filled and open symbols, c(p) and mu0(p) with a file
of polydisperse runs, what every figure says its error bars are; on synthetic files
(tests/study_picture.py, tests/synthetic_results.py).

    PYTHONPATH=tools /usr/bin/python3 tests/test_reproduce_figures.py [-v] [TestCase[.test]]
"""

import os
import unittest

import numpy as np

import vibroshear
import vibroshear.plot as pr
import vibroshear.reproduce as rp
from study_picture import TempDir, points, run, write_file
from synthetic_results import write_snapshot
from tool_checks import legend_labels


class FiguresTest(TempDir, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.grid = cls.file("grid", pressures=[1.0, 10.0, 100.0])
        # The time series of Fig. 2a: p = 1, A/d = 1, f d/V = 0, 0.1, 0.2 and 1.
        cls.series = os.path.join(cls.tmp.name, "fig2.h5")
        write_file(cls.series, pressures=[1.0], amplitudes=(1.0,), freqs=[0.1, 0.2, 1.0], series=True)
        folder = cls.series + ".snapshots"
        os.makedirs(folder)
        for name in ("p1_f0_A0_r0.xyz", "p1_f0.2_A1_r0.xyz", "p1_f0.2_A1_r1.xyz", "p1_f1_A1_r0.xyz"):
            write_snapshot(os.path.join(folder, name), grains=200)
        cls.poly = cls.file("poly", pressures=[1.0, 10.0, 100.0], picture=None, freqs=[], amplitudes=())
        cls.out = os.path.join(cls.tmp.name, "figs")
        cls.report = os.path.join(cls.tmp.name, "report.md")
        cls.proc = run(cls.grid, "--series", cls.series, "--polydisperse", cls.poly, "--out", cls.out,
                       "--report", cls.report, "--dpi", "60")

    def close(self, fig):
        import matplotlib.pyplot as plt

        plt.close(fig)

    def test_every_figure_written_and_listed(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        with open(self.report) as fh:
            report = fh.read()
        help_text = run("--help").stdout
        for name in rp.FIGURES:
            self.assertTrue(os.path.isfile(os.path.join(self.out, name + ".png")), name)
            self.assertIn("- `%s.png`: " % name, report)
            self.assertIn(name + ".png", help_text)
            self.assertIn(name, rp.__doc__)
        self.assertNotIn("(not made)", report)
        self.assertIn("Regenerate this report and its figures", report)
        # The study's figures first, numbered as the study's; the extras after them.
        names = list(rp.FIGURES)
        self.assertEqual(names[:7], ["fig2a_H_series", "fig2b_snapshots", "fig2c_sigma_H", "fig3a_mu_vs_u",
                                     "fig3b_mu_vs_omega", "fig4_mu_over_mu0", "fig5_phase_diagram"])
        self.assertTrue(all(n.startswith("extra_") for n in names[8:]))

    def test_fig2a_from_time_series(self):
        res = vibroshear.load(self.series)
        fig, notes = rp.fig_h_series([res])
        self.assertEqual(notes, ["fig2a_H_series: drawn from `%s` (f d/V = 0, 0.1, 0.2, 1)" % self.series])
        axes = [ax for ax in fig.axes if ax.lines]
        self.assertEqual(len(axes), 4)  # f d/V = 0, 0.1, 0.2, 1
        self.assertEqual([len(ax.lines) for ax in axes], [1, 1, 1, 1])  # one replica each
        line = axes[2].lines[0]
        row = rp.find_series([res])[0.2][1][0]
        np.testing.assert_array_equal(line.get_ydata(), res.series(row)["H"])
        self.close(fig)
        # Without time series: not drawn, and the note says why.
        fig, notes = rp.fig_h_series([vibroshear.load(self.grid)])
        self.assertIsNone(fig)
        self.assertIn("no file given holds the time series of p = 1, A/d = 1 at f d/V = 0, 0.1, 0.2, 1", notes[0])

    def test_fig2a_not_made_said_in_the_report(self):
        proc = run(self.grid, "--out", os.path.join(self.tmp.name, "no_series"), "--dpi", "50")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("- `fig2a_H_series.png` (not made)", proc.stdout)
        self.assertIn("fig2a_H_series: no file given holds the time series", proc.stdout)
        self.assertIn("fig2b_snapshots: no snapshot of p = 1, A/d = 1 at f d/V = 0, 0.2", proc.stdout)

    def test_fig2b_from_the_snapshot_folder(self):
        folders = rp.snapshot_folders([self.grid, self.series])
        self.assertEqual(folders, [self.series + ".snapshots"])
        found = rp.find_snapshots(folders, 1.0, 0.2, 1.0)
        self.assertEqual([r for r, _ in found], [0, 1])
        fig, notes = rp.fig_snapshots(folders)
        self.assertEqual(notes, ["fig2b_snapshots: drawn from `%s` (each file's last frame)" % folders[0]])
        panels = [ax for ax in fig.axes if ax.get_visible() and ax.collections]
        self.assertEqual(len(panels), 3)  # f = 0: replica 0; f = 0.2: replicas 0 and 1
        self.assertEqual(len(panels[0].collections[0].get_offsets()), 480 + 200)  # both planes and the grains
        self.assertIn("$f d/V = 0.2$, replica 1", panels[2].get_title())
        self.close(fig)
        # A folder given on the command line is searched first.
        other = os.path.join(self.tmp.name, "other_snaps")
        os.makedirs(other)
        write_snapshot(os.path.join(other, "p1_f0_A0_r3.xyz"), grains=100)
        self.assertEqual([r for r, _ in rp.find_snapshots(rp.snapshot_folders([self.series], [other]), 1.0, 0, 1.0)],
                         [3])

    def test_fig3b_filled_weakening_open_superlubric(self):
        pts = points(self.grid)
        fig = rp.fig_mu_vs_omega(pts, pr.pressure_colours(pts.pressures()))
        faces = {}
        for line in fig.axes[0].lines:
            gid = line.get_gid() or ""
            if gid.startswith("phase:") and line.get_marker() != "_":
                faces.setdefault(int(gid.split(":")[1]), set()).add(line.get_markerfacecolor() == "white")
        self.assertEqual(faces[rp.PHASE["weakening"]], {False})
        self.assertEqual(faces[rp.PHASE["superlubric"]], {True})
        xs = sorted(float(x) for line in fig.axes[0].lines if (line.get_gid() or "").startswith("phase:")
                    and line.get_marker() != "_" for x in line.get_xdata())
        at1 = pts.valid & (pts.reference | np.isclose(pts["A"], 1.0))
        np.testing.assert_allclose(xs, sorted(2 * np.pi * pts["f"][at1]))
        self.assertEqual(fig.axes[0].get_xscale(), "linear")
        self.assertEqual(fig.axes[0].get_yscale(), "linear")
        self.assertIn("bars: " + pr.ONE_RUN_ERROR, [t.replace("\n", " ") for t in legend_labels(fig)])
        self.close(fig)

    def test_c_and_mu0_with_polydisperse_runs(self):
        pts, poly = points(self.grid), points(self.poly)
        fig = rp.fig_c_and_mu0(pts, rp.Rules(), [("poly.h5", poly)])
        drawn = {line.get_gid(): list(line.get_ydata()) for ax in fig.axes for line in ax.lines
                 if line.get_gid() and line.get_marker() in ("o", "s")}  # the markers, not the error bars' caps
        self.assertEqual(drawn["mu0:monodisperse"], [r[1] for r in rp.mu0_per_pressure(pts)])
        self.assertEqual(drawn["mu0:polydisperse"], [r[1] for r in rp.mu0_per_pressure(poly)])
        self.assertEqual(drawn["c:monodisperse"], [f["c"] for _, f in rp.c_per_pressure(pts, rp.Rules())])
        self.assertNotIn("c:polydisperse", drawn)  # its file has no vibrated point
        labels = [t.replace("\n", " ") for t in legend_labels(fig)]
        self.assertIn("monodisperse bars: " + pr.ONE_RUN_ERROR, labels)
        self.assertTrue(any(t.startswith("bars: the fit's error of c, scaled by sqrt(chi^2/dof)") for t in labels))
        self.close(fig)

    def test_c_and_mu0_with_two_polydisperse_files(self):
        # A file at rest and one with vibrated points (here the grid's own picture): each its
        # own symbols and name; c drawn for the one that has weakened points, the other named
        # as too few for a fit.
        pts, poly = points(self.grid), points(self.poly)
        fig = rp.fig_c_and_mu0(pts, rp.Rules(), [("rest.h5", poly), ("vibrated.h5", pts)])
        drawn = {line.get_gid(): list(line.get_ydata()) for ax in fig.axes for line in ax.lines
                 if line.get_gid() and line.get_marker() in ("o", "s", "D")}
        self.assertEqual(drawn["mu0:polydisperse, rest.h5"], [r[1] for r in rp.mu0_per_pressure(poly)])
        self.assertEqual(drawn["c:polydisperse, vibrated.h5"], [f["c"] for _, f in rp.c_per_pressure(pts, rp.Rules())])
        self.assertNotIn("c:polydisperse, rest.h5", drawn)
        texts = [t.get_text() for t in fig.axes[0].texts]
        self.assertTrue(any(t.startswith("polydisperse, rest.h5: too few weakened points") for t in texts), texts)
        labels = [t.replace("\n", " ") for t in legend_labels(fig)]
        self.assertTrue(any(t.startswith("polydisperse, vibrated.h5 (3 pressures)") for t in labels), labels)
        self.close(fig)

    def test_every_figure_of_points_states_its_error_bars(self):
        pts = points(self.grid)
        makers = rp.figure_makers(pts, rp.Rules(), rp.Context())
        for name in ("fig2c_sigma_H", "fig3a_mu_vs_u", "fig3b_mu_vs_omega", "fig4_mu_over_mu0", "fig5_phase_diagram",
                     "extra_sigma_H_every_amplitude", "extra_mu_over_mu0_every_amplitude", "extra_energy_penalty"):
            fig = makers[name]()
            labels = [t.replace("\n", " ") for t in legend_labels(fig)]
            self.assertTrue([t for t in labels if t.endswith(pr.ONE_RUN_ERROR)], (name, labels))
            self.close(fig)

    def test_study_amplitude_figures_hold_one_amplitude(self):
        pts = points(self.grid)
        makers = rp.figure_makers(pts, rp.Rules(), rp.Context())
        at1 = pts.valid & ~pts.reference & np.isclose(pts["A"], 1.0) & (pts["sigma_H_over_H"] > 0)
        for name, n in (("fig2c_sigma_H", at1.sum()), ("extra_sigma_H_every_amplitude",
                                                       (pts.valid & ~pts.reference & (pts["sigma_H_over_H"] > 0)).sum())):
            fig = makers[name]()
            xs = [x for line in fig.axes[0].lines if line.get_linestyle() in ("None", "none")
                  and not line.get_gid() for x in line.get_xdata()]
            self.assertEqual(len(xs), n, name)
            self.close(fig)

    def test_bistable_points_in_the_study_figures(self):
        from synthetic_results import write_results

        path = os.path.join(self.tmp.name, "flags.h5")
        meta = write_results(path, replicas=2, flags=True)
        pts = rp.load_points(path)
        fig = rp.fig_mu_vs_omega(pts, pr.pressure_colours(pts.pressures()), amplitude=float(pts["A"][meta["bistable"]]))
        rings = [(x, y) for line in fig.axes[0].lines if line.get_gid() == "bistable"
                 for x, y in zip(line.get_xdata(), line.get_ydata())]
        self.assertEqual(rings, [(2 * np.pi * pts["f"][meta["bistable"]], pts["mu"][meta["bistable"]])])
        self.close(fig)


if __name__ == "__main__":
    unittest.main()
