"""Tests of the package vibroshear: vibroshear.results (the loader), vibroshear.plot and
vibroshear.render_snapshot.

Builds small synthetic results files (the layout of results_schema/, with replicas and
as written before /points existed) and a
synthetic snapshot in a temporary directory, runs both tools on them as a user
would, and checks the images they write; checks the error paths too.

    PYTHONPATH=tools /usr/bin/python3 tests/test_tools.py [-v] [TestCase[.test]]

(or with the package installed: docs/python.md). The tools run as `python3 -m
vibroshear.<module>`, as a user would.
"""

import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import h5py

import tiny_sweep
import vibroshear
import vibroshear.plot
import vibroshear.results

HERE = os.path.dirname(os.path.abspath(__file__))
PLOT = "vibroshear.plot"
RENDER = "vibroshear.render_snapshot"
PYTHON = sys.executable

FIGURES = ["mu_vs_u", "mu_ratio_vs_gamma", "sigmaH_vs_gamma", "phase_diagram", "H_histograms",
           "energy_penalty_vs_u"]
PHASE_ENUM = {"none": -1, "no_weakening": 0, "weakening": 1, "superlubric": 2, "undetermined": 3}
PHASE_ENUM_V1 = {"no_weakening": 0, "weakening": 1, "superlubric": 2}  # before /points
STATUS_ENUM = {"ok": 0, "drifting": 1, "failed": 2}
BINS = 40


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
                  drifting_index=9, program="vibroshear", failed_keeps_values=False,
                  replicas=None, partial_index=12, undetermined_index=16):
    """A results file with the layout of results_schema/, from synthetic_jobs() (the
    state points).

    replicas None: the layout before /points existed (one job per state point, the
    three-member phase enum, a placeholder phase for the failed job). replicas R: the
    layout with /points and R jobs per point; every replica of point failed_index
    fails, the last replica of point partial_index fails (R > 1: that point keeps the
    others), replica 0 of point drifting_index drifts, point undetermined_index has the
    phase undetermined.
    plain_enums: the small deviations a reader must survive (phase and status as plain
    int8, id_hex as fixed-length strings, no /summary when with_summary is False).
    failed_keeps_values: the failed jobs (and their point) keep finite statistics, so
    that only the status can keep them out of the figures."""
    points = synthetic_jobs()
    R = replicas or 1
    new = replicas is not None
    rng = np.random.default_rng(3)
    jobs = []
    for k, pt in enumerate(points):
        for r in range(R):
            j = dict(pt, point=k, replica=r)
            if R > 1:
                j["mu"] = pt["mu"] * (1 + 0.06 * (r - (R - 1) / 2))
                j["H"] = pt["H"] * (1 + 0.002 * (r - (R - 1) / 2))
            j["failed"] = k == failed_index or (new and R > 1 and k == partial_index and r == R - 1)
            j["drifting"] = k == drifting_index and r == 0
            jobs.append(j)
    n, m = len(jobs), len(points)

    # The points: their finished replicas combined (as the sweep does).
    pcol = {k: np.full(m, np.nan) for k in (
        "mu", "mu_err", "mu_spread", "mu_within_err", "H_mean", "H_err", "sigma_H_over_H",
        "sigma_H_over_H_err")}
    n_finished = np.zeros(m, dtype=np.int64)
    pstatus = np.zeros(m, dtype=np.int8)
    for k in range(m):
        reps = [j for j in jobs if j["point"] == k and (not j["failed"] or failed_keeps_values)]
        n_finished[k] = sum(1 for j in jobs if j["point"] == k and not j["failed"])
        pstatus[k] = (STATUS_ENUM["failed"] if n_finished[k] == 0 else
                      STATUS_ENUM["drifting"] if any(j["drifting"] for j in reps) else STATUS_ENUM["ok"])
        if not reps:
            continue
        mus = np.array([j["mu"] for j in reps])
        errs = 0.03 * mus
        c = len(reps)
        spread = float(np.std(mus, ddof=1)) if c > 1 else float("nan")
        pcol["mu"][k] = mus.mean()
        pcol["mu_spread"][k] = spread
        pcol["mu_within_err"][k] = math.sqrt(np.mean(errs ** 2) / c)
        pcol["mu_err"][k] = (math.sqrt(max(spread ** 2, np.mean(errs ** 2)) / c) if c > 1
                             else errs[0])
        pcol["H_mean"][k] = np.mean([j["H"] for j in reps])
        pcol["H_err"][k] = 0.01 * pcol["H_mean"][k]
        pcol["sigma_H_over_H"][k] = np.mean([j["sig"] for j in reps])
        pcol["sigma_H_over_H_err"][k] = 0.05 * pcol["sigma_H_over_H"][k] / math.sqrt(c)
    mu0_of = {}
    for k, pt in enumerate(points):
        if pt["reference"]:
            if new:
                mu0_of[pt["p"]] = (pcol["mu"][k], pcol["mu_err"][k])
            else:
                mu0_of[pt["p"]] = (jobs[k]["mu"], 0.03 * jobs[k]["mu"])

    ids = np.array([int(hashlib.sha256(("%r %r %r %d" % (j["p"], j["f"], j["A"], j["replica"]))
                                       .encode()).hexdigest()[:16], 16) for j in jobs],
                   dtype=np.uint64)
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

    def penalty(mu, mu0, p, f, A):
        w = 2 * math.pi * f
        return (mu / mu0 + (1 / mu0) * (1 / (24 * math.sqrt(3))) * w ** 3 / p * A ** 2
                + (2 / (mu0 * math.pi)) * w * A - 1)

    for i, j in enumerate(jobs):
        p, f, A = j["p"], j["f"], j["A"]
        col["p"][i], col["f"][i], col["A"][i] = p, f, A
        col["u"][i], col["Gamma"][i] = j["u"], j["Gamma"]
        reference[i] = j["reference"]
        phase_pred[i] = predicted(p, f, A)
        steps[i] = int(4e5 * math.sqrt(p)) + 1000
        col["wall_time"][i] = steps[i] * 3150 * 5e-8
        col["max_overlap"][i] = 0.01 + 0.001 * j["replica"]
        if j["failed"]:
            status[i] = STATUS_ENUM["failed"]
            reason[i] = "overlap 0.31 d exceeds the bound 0.2 d at t = 12.5 d/V"
            col["max_overlap"][i] = 0.31
            phase[i] = PHASE_ENUM["none"] if new else 0
            if not failed_keeps_values:
                continue
        if j["drifting"]:
            status[i] = STATUS_ENUM["drifting"]
            reason[i] = "H drifts: slope 3.1 sigma over the window"
        mu, mu_err = j["mu"], 0.03 * j["mu"]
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
        col["energy_penalty"][i] = penalty(mu, mu0, p, f, A)
        col["vibration_power_estimate"][i] = p * (2 / math.pi) * 2 * math.pi * f * A * area
        col["vibration_power"][i] = 0.9 * col["vibration_power_estimate"][i]
        col["shear_power"][i] = mu * p * area
        if not j["failed"]:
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
    if new:
        config["run"]["replicas"] = R
    sdt = h5py.string_dtype()
    pe = h5py.enum_dtype(PHASE_ENUM if new else PHASE_ENUM_V1, basetype="i1")
    se = h5py.enum_dtype(STATUS_ENUM, basetype="i1")

    def enum(group, name, data, dtype):
        group.create_dataset(name, data=data, dtype=np.int8 if plain_enums else dtype)

    with h5py.File(path, "w") as h5:
        h5.attrs["program"] = program
        h5.attrs["version"] = "0.1.0"
        h5.attrs["git_commit"] = "0000000"
        h5.attrs["config"] = json.dumps(config)
        h5.attrs["units"] = "d = rho_p = V = 1; time d/V; pressure rho_p V^2"
        h5.attrs["layout_version"] = np.int64(1)
        g = h5.create_group("jobs")
        g.create_dataset("id", data=ids)
        if plain_enums:
            g.create_dataset("id_hex", data=np.array(id_hex, dtype="S16"))
        else:
            g.create_dataset("id_hex", data=id_hex, dtype=sdt)
        for k, v in col.items():
            g.create_dataset(k, data=v)
        g.create_dataset("reference", data=reference)
        if new:
            g.create_dataset("replica", data=np.array([j["replica"] for j in jobs], dtype=np.int64))
            g.create_dataset("point", data=np.array([j["point"] for j in jobs], dtype=np.int64))
        enum(g, "phase", phase, pe)
        enum(g, "phase_predicted", phase_pred, pe)
        enum(g, "status", status, se)
        g.create_dataset("status_reason", data=reason, dtype=sdt)
        g.create_dataset("steps", data=steps)
        g.create_dataset("H_histogram", data=hist)
        for i in (0, 10):
            s = g.create_group("series/" + id_hex[i])
            t = np.arange(1, 101) * 0.05
            s.create_dataset("t", data=t)
            s.create_dataset("H", data=col["H_mean"][i] + 0.01 * rng.standard_normal(100))
            s.create_dataset("mu", data=col["mu"][i] + 0.02 * rng.standard_normal(100))
        pphase = np.full(m, PHASE_ENUM["none"], dtype=np.int8)
        ppred = np.array([predicted(pt["p"], pt["f"], pt["A"]) for pt in points], dtype=np.int8)
        pf = {k: np.array([pt[k] for pt in points], dtype=float) for k in ("p", "f", "A", "u", "Gamma")}
        mu0 = np.array([mu0_of[pt["p"]][0] for pt in points])
        mu0_err = np.array([mu0_of[pt["p"]][1] for pt in points])
        ratio = pcol["mu"] / mu0
        ratio_err = ratio * np.hypot(pcol["mu_err"] / pcol["mu"], mu0_err / mu0)
        for k in range(m):
            if np.isfinite(pcol["mu"][k]) and n_finished[k] > 0:
                pphase[k] = classify(pcol["mu"][k], pcol["mu_err"][k], mu0[k], mu0_err[k])
        if 0 <= undetermined_index < m and n_finished[undetermined_index] > 0:
            pphase[undetermined_index] = PHASE_ENUM["undetermined"]
        if new:
            pg = h5.create_group("points")
            for k in ("p", "f", "A"):
                pg.create_dataset(k, data=pf[k])
            pg.create_dataset("reference", data=np.array([pt["reference"] for pt in points], dtype=np.int8))
            pg.create_dataset("u", data=pf["u"])
            pg.create_dataset("Gamma", data=pf["Gamma"])
            pg.create_dataset("n_replicas", data=np.full(m, R, dtype=np.int64))
            pg.create_dataset("n_finished", data=n_finished)
            pg.create_dataset("n_failed", data=R - n_finished)
            for k in ("mu", "mu_err"):
                pg.create_dataset(k, data=pcol[k])
            pg.create_dataset("mu_ci_low", data=pcol["mu"] - 1.96 * pcol["mu_err"])
            pg.create_dataset("mu_ci_high", data=pcol["mu"] + 1.96 * pcol["mu_err"])
            for k in ("mu_spread", "mu_within_err"):
                pg.create_dataset(k, data=pcol[k])
            pg.create_dataset("mu0", data=mu0)
            pg.create_dataset("mu0_err", data=mu0_err)
            pg.create_dataset("mu_over_mu0", data=ratio)
            pg.create_dataset("mu_over_mu0_err", data=ratio_err)
            for k in ("H_mean", "H_err", "sigma_H_over_H", "sigma_H_over_H_err"):
                pg.create_dataset(k, data=pcol[k])
            pg.create_dataset("energy_penalty", data=np.array(
                [penalty(pcol["mu"][k], mu0[k], pt["p"], pt["f"], pt["A"]) for k, pt in enumerate(points)]))
            pg.create_dataset("max_overlap", data=np.array(
                [max(col["max_overlap"][i] for i in range(n) if jobs[i]["point"] == k) for k in range(m)]))
            enum(pg, "phase", pphase, pe)
            enum(pg, "phase_predicted", ppred, pe)
            enum(pg, "status", pstatus, se)
            pg.create_dataset("steady", data=(pstatus == STATUS_ENUM["ok"]).astype(np.int8))
            pg.create_dataset("first_job", data=np.arange(m, dtype=np.int64) * R)
            pg.create_dataset("steps", data=steps.reshape(m, R).sum(axis=1))
            pg.create_dataset("wall_time", data=col["wall_time"].reshape(m, R).sum(axis=1))
        if with_summary:
            # The fit mu = c/u over the weakened points with Gamma > 0.2.
            u, mu, err = (pf["u"], pcol["mu"], pcol["mu_err"]) if new else \
                (col["u"], col["mu"], col["mu_err"])
            sel = (np.nan_to_num(pf["Gamma"] if new else col["Gamma"]) > 0.2) & (
                np.nan_to_num(ratio if new else col["mu_over_mu0"], nan=1) < 0.9)
            u, mu, err = u[sel], mu[sel], err[sel]
            wgt = 1 / err ** 2
            c = np.sum(wgt * mu / u) / np.sum(wgt / u ** 2)
            c_err = 1 / math.sqrt(np.sum(wgt / u ** 2))
            sm = h5.create_group("summary")
            sm.attrs["fit_c"] = c
            sm.attrs["fit_c_err"] = c_err
            if new:
                sm.attrs["points"] = np.int64(m)
    meta = dict(n=n, points=m, replicas=R, failed=failed_index, drifting=drifting_index,
                partial=partial_index if new and R > 1 else None,
                undetermined=undetermined_index if new else None,
                job_point=np.array([j["point"] for j in jobs]), n_finished=n_finished)
    if new:
        meta.update(u=pf["u"], Gamma=pf["Gamma"], phase=pphase, phase_predicted=ppred,
                    mu=pcol["mu"], job_phase=phase)
    else:
        meta.update(u=col["u"], Gamma=col["Gamma"], phase=phase, phase_predicted=phase_pred)
    return meta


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

def run(module, *args):
    return subprocess.run([PYTHON, "-m", module, *args], capture_output=True, text=True, timeout=300)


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
        res = self.mod.read(h5)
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
        got = sorted((x, y) for x, y, _ in PlotLogicTest.plotted_points(None, fig))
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

    def test_figures_draw_the_points(self):
        import matplotlib.pyplot as plt

        res = self.mod.read(self.h5)
        pts = res.results.points
        fig = self.mod.fig_mu_vs_u(res, self.mod.pressure_colours(res.pressures()))
        got = sorted((x, y) for x, y, _ in PlotLogicTest.plotted_points(None, fig))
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
