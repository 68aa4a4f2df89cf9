#!/usr/bin/python3
"""Tests of tools/plot_results.py and tools/render_snapshot.py.

Builds a small synthetic results file (the layout of results_schema/) and a
synthetic snapshot in a temporary directory, runs both tools on them as a user
would, and checks the images they write; checks the error paths too.

    /usr/bin/python3 tests/test_tools.py [-v] [TestCase[.test]]
"""

import hashlib
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.join(os.path.dirname(HERE), "tools")
PLOT = os.path.join(TOOLS, "plot_results.py")
RENDER = os.path.join(TOOLS, "render_snapshot.py")
PYTHON = sys.executable

FIGURES = ["mu_vs_u", "mu_ratio_vs_gamma", "sigmaH_vs_gamma", "phase_diagram", "H_histograms"]
PHASE_ENUM = {"no_weakening": 0, "weakening": 1, "superlubric": 2}
STATUS_ENUM = {"ok": 0, "drifting": 1, "failed": 2}
BINS = 40


def load_module(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ----------------------------------------------------------------------------------
# Synthetic data
# ----------------------------------------------------------------------------------

def synthetic_jobs(seed=7):
    """Rows of a small sweep whose mu follows the study's picture: mu0 below Gamma = 0.1,
    min(mu0, 0.1/u) above Gamma = 0.2, in between a log-linear blend."""
    rng = np.random.default_rng(seed)
    pressures = [0.01, 0.1, 1.0]
    amplitudes = [0.1, 1.0]
    freqs = [0.005, 0.02, 0.06, 0.2, 0.6, 2.0, 5.0]
    rows = []
    for p in pressures:
        mu0 = 0.30 + 0.03 * math.log10(p / 0.01)
        rows.append(dict(p=p, f=0.0, A=0.0, reference=1, mu_true=mu0))
        for A in amplitudes:
            for f in freqs:
                rows.append(dict(p=p, f=f, A=A, reference=0, mu_true=None))
    out = []
    for r in rows:
        p, f, A = r["p"], r["f"], r["A"]
        mu0 = 0.30 + 0.03 * math.log10(p / 0.01)
        u = 2 * math.pi * f * A
        gamma = A * (2 * math.pi * f) ** 2 / p
        if r["reference"] or gamma < 0.1:
            mu = mu0
        else:
            high = min(mu0, 0.1 / u)
            if gamma >= 0.2:
                mu = high
            else:
                w = math.log(gamma / 0.1) / math.log(2.0)
                mu = math.exp((1 - w) * math.log(mu0) + w * math.log(high))
        mu *= 1 + 0.04 * rng.standard_normal()
        mu_err = 0.03 * mu
        H = 14.0 / (1 + 0.15 * math.log10(p / 0.01)) + 0.8 * math.log1p(gamma)
        sig = (0.002 + 0.7 * A / H + 0.02 * math.log1p(gamma)) if not r["reference"] else 0.002
        out.append(dict(p=p, f=f, A=A, reference=r["reference"], u=u, Gamma=gamma, mu=mu,
                        mu_err=mu_err, mu0_true=mu0, H=H, sig=sig))
    return out


def classify(mu, mu_err, mu0, mu0_err):
    if mu < 0.01:
        return 2
    if mu / mu0 < 0.9 and (mu0 - mu) > math.hypot(mu_err, mu0_err):
        return 1
    return 0


def predicted(p, f, A):
    if f == 0:
        return 0
    gamma = A * (2 * math.pi * f) ** 2 / p
    u = 2 * math.pi * f * A
    if gamma < 0.1:
        return 0
    if u > max(10.0, math.sqrt(0.2 * A * p)):
        return 2
    return 1


def write_results(path, plain_enums=False, with_summary=True, failed_index=5,
                  drifting_index=9, program="vibroshear", failed_keeps_values=False):
    """A results file with the layout of results_schema/, from synthetic_jobs().

    plain_enums: the small deviations a reader must survive (phase and status as plain
    int8, id_hex as fixed-length strings, no /summary when with_summary is False).
    failed_keeps_values: the failed job keeps finite statistics, so that only its
    status can keep it out of the figures."""
    jobs = synthetic_jobs()
    n = len(jobs)
    rng = np.random.default_rng(3)
    ids = np.array([int(hashlib.sha256(("%r %r %r" % (j["p"], j["f"], j["A"])).encode())
                        .hexdigest()[:16], 16) for j in jobs], dtype=np.uint64)
    id_hex = ["%016x" % int(i) for i in ids]
    col = {k: np.full(n, np.nan) for k in (
        "p", "f", "A", "u", "Gamma", "mu", "mu_err", "mu_ci_low", "mu_ci_high", "mu0",
        "mu0_err", "mu_over_mu0", "mu_over_mu0_err", "H_mean", "H_err", "sigma_H_over_H",
        "sigma_H_over_H_err", "energy_penalty", "vibration_power", "vibration_power_estimate",
        "shear_power", "max_overlap", "wall_time", "H_hist_lo", "H_hist_hi")}
    reference = np.zeros(n, dtype=np.int8)
    phase = np.zeros(n, dtype=np.int8)
    phase_pred = np.zeros(n, dtype=np.int8)
    status = np.zeros(n, dtype=np.int8)
    reason = [""] * n
    steps = np.zeros(n, dtype=np.int64)
    hist = np.zeros((n, BINS), dtype=np.int64)
    area = 20 * 12 * math.sqrt(3) / 2
    mu0_of = {j["p"]: (j["mu"], j["mu_err"]) for j in jobs if j["reference"]}
    for i, j in enumerate(jobs):
        p, f, A = j["p"], j["f"], j["A"]
        col["p"][i], col["f"][i], col["A"][i] = p, f, A
        col["u"][i], col["Gamma"][i] = j["u"], j["Gamma"]
        reference[i] = j["reference"]
        phase_pred[i] = predicted(p, f, A)
        steps[i] = int(4e5 * math.sqrt(p)) + 1000
        col["wall_time"][i] = steps[i] * 3150 * 5e-8
        if i == failed_index:
            status[i] = STATUS_ENUM["failed"]
            reason[i] = "overlap 0.31 d exceeds the bound 0.2 d at t = 12.5 d/V"
            if not failed_keeps_values:
                continue
        if i == drifting_index:
            status[i] = STATUS_ENUM["drifting"]
            reason[i] = "H drifts: slope 3.1 sigma over the window"
        mu, mu_err = j["mu"], j["mu_err"]
        mu0, mu0_err = mu0_of[p]
        col["mu"][i], col["mu_err"][i] = mu, mu_err
        col["mu_ci_low"][i], col["mu_ci_high"][i] = mu - 1.96 * mu_err, mu + 1.96 * mu_err
        col["mu0"][i], col["mu0_err"][i] = mu0, mu0_err
        col["mu_over_mu0"][i] = mu / mu0
        col["mu_over_mu0_err"][i] = (mu / mu0) * math.hypot(mu_err / mu, mu0_err / mu0)
        col["H_mean"][i] = j["H"]
        col["H_err"][i] = 0.01 * j["H"]
        col["sigma_H_over_H"][i] = j["sig"]
        col["sigma_H_over_H_err"][i] = 0.05 * j["sig"]
        w = 2 * math.pi * f
        col["energy_penalty"][i] = (mu / mu0 + (1 / mu0) * (1 / (24 * math.sqrt(3))) * w ** 3
                                    / p * A ** 2 + (2 / (mu0 * math.pi)) * w * A - 1)
        col["vibration_power_estimate"][i] = p * (2 / math.pi) * w * A * area
        col["vibration_power"][i] = 0.9 * col["vibration_power_estimate"][i]
        col["shear_power"][i] = mu * p * area
        col["max_overlap"][i] = 0.01
        phase[i] = classify(mu, mu_err, mu0, mu0_err)
        # H samples: one mode at small Gamma, two (the bifurcation) at large Gamma.
        sd = j["sig"] * j["H"]
        if j["Gamma"] > 5:
            h = np.concatenate([rng.normal(j["H"] - 1.2 * sd, 0.5 * sd, 3000),
                                rng.normal(j["H"] + 1.2 * sd, 0.5 * sd, 3000)])
        else:
            h = rng.normal(j["H"], sd, 6000)
        lo, hi = h.min(), h.max()
        col["H_hist_lo"][i], col["H_hist_hi"][i] = lo, hi
        hist[i], _ = np.histogram(h, bins=BINS, range=(lo, hi))

    config = {"scene": {"particles": 3150, "restitution": 0.9, "friction": 0.0},
              "run": {"transient": 100, "production": 300, "sample_interval": 0.05},
              "grid": {"pressure": [0.01, 0.1, 1.0], "frequency": [0.005, 5.0],
                       "amplitude": [0.1, 1.0]}, "seed": 1}
    sdt = h5py.string_dtype()
    with h5py.File(path, "w") as h5:
        h5.attrs["program"] = program
        h5.attrs["version"] = "0.1.0"
        h5.attrs["git_commit"] = "0000000"
        h5.attrs["config"] = json.dumps(config)
        h5.attrs["units"] = "d = rho_p = V = 1; time d/V; pressure rho_p V^2"
        g = h5.create_group("jobs")
        g.create_dataset("id", data=ids)
        if plain_enums:
            g.create_dataset("id_hex", data=np.array(id_hex, dtype="S16"))
        else:
            g.create_dataset("id_hex", data=id_hex, dtype=sdt)
        for k, v in col.items():
            g.create_dataset(k, data=v)
        g.create_dataset("reference", data=reference)
        if plain_enums:
            g.create_dataset("phase", data=phase)
            g.create_dataset("phase_predicted", data=phase_pred)
            g.create_dataset("status", data=status)
        else:
            pe = h5py.enum_dtype(PHASE_ENUM, basetype="i1")
            se = h5py.enum_dtype(STATUS_ENUM, basetype="i1")
            g.create_dataset("phase", data=phase, dtype=pe)
            g.create_dataset("phase_predicted", data=phase_pred, dtype=pe)
            g.create_dataset("status", data=status, dtype=se)
        g.create_dataset("status_reason", data=reason, dtype=sdt)
        g.create_dataset("steps", data=steps)
        g.create_dataset("H_histogram", data=hist)
        for i in (0, 10):
            s = g.create_group("series/" + id_hex[i])
            t = np.arange(1, 101) * 0.05
            s.create_dataset("t", data=t)
            s.create_dataset("H", data=col["H_mean"][i] + 0.01 * rng.standard_normal(100))
            s.create_dataset("mu", data=col["mu"][i] + 0.02 * rng.standard_normal(100))
        if with_summary:
            # The fit mu = c/u over the weakened jobs with Gamma > 0.2.
            sel = (col["Gamma"] > 0.2) & (col["mu_over_mu0"] < 0.9)
            u, mu, err = col["u"][sel], col["mu"][sel], col["mu_err"][sel]
            wgt = 1 / err ** 2
            c = np.sum(wgt * mu / u) / np.sum(wgt / u ** 2)
            c_err = 1 / math.sqrt(np.sum(wgt / u ** 2))
            sm = h5.create_group("summary")
            sm.attrs["fit_c"] = c
            sm.attrs["fit_c_err"] = c_err
    return dict(n=n, failed=failed_index, drifting=drifting_index, u=col["u"],
                Gamma=col["Gamma"], phase=phase, phase_predicted=phase_pred)


def write_snapshot(path, grains=600, seed=11, count=None, species_override=None):
    """Two hexagonal wall layers of 20 x 12 spheres and grains between them."""
    rng = np.random.default_rng(seed)
    nx, ny = 20, 12
    Lx, Ly = nx * 1.0, ny * math.sqrt(3) / 2
    H = 9.0
    rows = []
    for zc, name in ((0.0, "bottom"), (H, "top")):
        for j in range(ny):
            for i in range(nx):
                x = i + (j % 2) / 2
                y = (j + 0.5) * math.sqrt(3) / 2
                vx = 1.0 if name == "top" else 0.0
                rows.append((name, x, y, zc, 0.5, vx, 0.0, 0.0))
    # Grains on a jittered simple-cubic lattice inside the gap (no overlaps).
    cells = [(i, j, k) for i in range(20) for j in range(10) for k in range(8)]
    pick = rng.choice(len(cells), size=grains, replace=False)
    for c in pick:
        i, j, k = cells[c]
        x = (i + 0.5 + 0.05 * rng.standard_normal()) % Lx
        y = (j * 1.03 + 0.5 + 0.05 * rng.standard_normal()) % Ly
        z = 1.0 + k * 1.0 + 0.02 * rng.standard_normal()
        rows.append(("grain", x, y, z, 0.5, *(0.1 * rng.standard_normal(3))))
    if species_override:
        rows[-1] = (species_override,) + rows[-1][1:]
    with open(path, "w") as fh:
        fh.write("%d\n" % (len(rows) if count is None else count))
        fh.write('Lattice="%.6f 0 0 0 %.6f 0 0 0 %.6f" '
                 'Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3 Time=412.5 pbc="T T F" '
                 'p=0.1 f=0.2 A=1\n' % (Lx, Ly, H + 1))
        for r in rows:
            fh.write("%s %.6f %.6f %.6f %.3f %.6f %.6f %.6f\n" % r)
    return len(rows)


# ----------------------------------------------------------------------------------
# Checks
# ----------------------------------------------------------------------------------

def run(script, *args):
    return subprocess.run([PYTHON, script, *args], capture_output=True, text=True, timeout=300)


class ImageChecks:
    def assert_real_png(self, path, min_w=600, min_h=400):
        import matplotlib.image as mpimg

        self.assertTrue(os.path.isfile(path), "%s was not written" % path)
        self.assertGreater(os.path.getsize(path), 20000, "%s is suspiciously small" % path)
        with open(path, "rb") as fh:
            self.assertEqual(fh.read(8), b"\x89PNG\r\n\x1a\n", "%s is not a PNG" % path)
        img = mpimg.imread(path)
        self.assertGreaterEqual(img.shape[1], min_w, "%s: too narrow" % path)
        self.assertGreaterEqual(img.shape[0], min_h, "%s: too low" % path)
        rgb = img[..., :3].reshape(-1, 3)
        self.assertGreater(float(rgb.std()), 0.02, "%s is (nearly) one flat colour" % path)
        colours = np.unique((rgb[::7] * 255).astype(np.uint8), axis=0)
        self.assertGreater(len(colours), 30, "%s has only %d colours" % (path, len(colours)))
        # Not blank: a good share of the pixels is not background white.
        ink = np.mean(rgb.min(axis=1) < 0.9)
        self.assertGreater(ink, 0.01, "%s is almost empty" % path)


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
        cls.mod = load_module(PLOT, "plot_results")
        cls.tmp = tempfile.TemporaryDirectory()
        cls.h5 = os.path.join(cls.tmp.name, "results.h5")
        cls.meta = write_results(cls.h5)
        cls.res = cls.mod.Results(cls.h5)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_reads_enums_and_flags(self):
        res, meta = self.res, self.meta
        self.assertEqual(res.n, meta["n"])
        self.assertEqual(list(np.flatnonzero(~res.valid)), [meta["failed"]])
        self.assertEqual(list(np.flatnonzero(res.drifting)), [meta["drifting"]])
        np.testing.assert_array_equal(res.phase, meta["phase"])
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

    def plotted_points(self, fig):
        """(x, y, marker face colour) of every data marker of the first axes."""
        out = []
        for line in fig.axes[0].lines:
            if line.get_linestyle() not in ("None", "none", " ", ""):
                continue
            if line.get_marker() in (None, "None", "none", ""):
                continue
            for x, y in zip(np.asarray(line.get_xdata(), float),
                            np.asarray(line.get_ydata(), float)):
                out.append((x, y, line.get_markerfacecolor()))
        return out

    def test_mu_vs_u_plots_every_valid_vibrated_job_once(self):
        import matplotlib.pyplot as plt

        res = self.res
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        got = sorted((x, y) for x, y, _ in self.plotted_points(fig))
        plt.close(fig)
        want = sorted((res["u"][i], res["mu"][i]) for i in range(res.n)
                      if res["u"][i] > 0 and i != self.meta["failed"])
        self.assertEqual(len(want), res.n - 3 - 1)  # minus the references and the failed job
        self.assertEqual(got, want)

    def test_failed_job_left_out_by_its_status(self):
        import matplotlib.pyplot as plt

        h5 = os.path.join(self.tmp.name, "failed_values.h5")
        write_results(h5, failed_keeps_values=True)
        res = self.mod.Results(h5)
        i = self.meta["failed"]
        self.assertTrue(np.isfinite(res["mu"][i]) and res["u"][i] > 0)
        colours = self.mod.pressure_colours(res.pressures())
        for make in (lambda: self.mod.fig_mu_vs_u(res, colours),
                     lambda: self.mod.fig_vs_gamma(res, colours, "mu_over_mu0",
                                                   "mu_over_mu0_err", "ratio")):
            fig = make()
            points = [(x, y) for x, y, _ in self.plotted_points(fig)]
            plt.close(fig)
            self.assertEqual(len(points), res.n - 4)
            self.assertNotIn((res["u"][i], res["mu"][i]), points)
            self.assertNotIn((res["Gamma"][i], res["mu_over_mu0"][i]), points)

    def test_drifting_job_is_hollow_and_only_it(self):
        import matplotlib.pyplot as plt

        res = self.res
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        points = self.plotted_points(fig)
        plt.close(fig)
        i = self.meta["drifting"]
        hollow = [(x, y) for x, y, face in points
                  if np.allclose(matplotlib_rgba(face), (1, 1, 1, 1))]
        self.assertEqual(hollow, [(res["u"][i], res["mu"][i])])

    def test_histogram_selection(self):
        res = self.res
        for p, ref, top in self.mod.histogram_selection(res):
            self.assertTrue(res.reference[ref] and res["p"][ref] == p)
            rows = [i for i in range(res.n) if res["p"][i] == p and not res.reference[i]
                    and res.valid[i]]
            self.assertEqual(top, max(rows, key=lambda i: res["Gamma"][i]))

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


def matplotlib_rgba(c):
    import matplotlib.colors as mcolors

    return mcolors.to_rgba(c)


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


class RenderSnapshotTest(unittest.TestCase, ImageChecks):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.tmp.cleanup()

    def test_renders_three_species(self):
        snap = os.path.join(self.tmp.name, "snap.xyz")
        n = write_snapshot(snap)
        png = os.path.join(self.tmp.name, "snap.png")
        proc = run(RENDER, snap, "--out", png, "--dpi", "150")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("%d spheres" % n, proc.stdout)
        self.assert_real_png(png)
        import matplotlib.image as mpimg

        rgb = mpimg.imread(png)[..., :3].reshape(-1, 3)
        # Each of the three species colours shows (shaded by depth: compare hues loosely).
        red = np.mean((rgb[:, 0] > 0.45) & (rgb[:, 1] < 0.35) & (rgb[:, 2] < 0.3))
        blue = np.mean((rgb[:, 2] > 0.4) & (rgb[:, 0] < 0.3) & (rgb[:, 2] > rgb[:, 1] + 0.1))
        sand = np.mean((rgb[:, 0] > 0.5) & (rgb[:, 1] > 0.35) & (rgb[:, 2] < 0.3)
                       & (rgb[:, 0] > rgb[:, 1] + 0.08))
        for name, share in (("shearing plane", red), ("vibrating plane", blue), ("grains", sand)):
            self.assertGreater(share, 0.005, "%s colour barely present (%.4f)" % (name, share))

    def test_count_mismatch_is_an_error(self):
        snap = os.path.join(self.tmp.name, "bad.xyz")
        write_snapshot(snap, count=100000)
        proc = run(RENDER, snap, "--out", os.path.join(self.tmp.name, "bad.png"))
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn(snap, proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)

    def test_unknown_species_is_an_error(self):
        snap = os.path.join(self.tmp.name, "bad.xyz")
        write_snapshot(snap, species_override="wall")
        proc = run(RENDER, snap, "--out", os.path.join(self.tmp.name, "bad.png"))
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn("wall", proc.stderr)

    def test_missing_file(self):
        snap = os.path.join(self.tmp.name, "none.xyz")
        proc = run(RENDER, snap, "--out", os.path.join(self.tmp.name, "none.png"))
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn(snap, proc.stderr)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--write-sample":
        os.makedirs(sys.argv[2], exist_ok=True)
        write_results(os.path.join(sys.argv[2], "results.h5"))
        write_snapshot(os.path.join(sys.argv[2], "snap.xyz"), grains=1400)
        sys.exit(0)
    unittest.main()
