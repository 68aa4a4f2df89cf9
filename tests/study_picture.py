"""Synthetic results files for the tests of vibroshear.reproduce, whose truth is known:
the study's picture (Picture), or a picture changed where a claim should then fail, on
a grid of pressures, frequencies and amplitudes (write_file); the tool run as a user runs
it (run), and the claims' verdicts on a file (verdicts).
"""

import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import h5py

import vibroshear.reproduce as rp

REPRODUCE = "vibroshear.reproduce"
PYTHON = sys.executable

PHASE_ENUM = {"none": -1, "no_weakening": 0, "weakening": 1, "superlubric": 2, "undetermined": 3}
STATUS_ENUM = {"ok": 0, "drifting": 1, "failed": 2}
STUDY_P = [1.0, 5.0, 10.0, 50.0, 100.0]
FREQS = list(np.logspace(-2, 1, 16))
BINS = 60
SAMPLES = 6000


# ----------------------------------------------------------------------------------
# The study's picture, with knobs to break it
# ----------------------------------------------------------------------------------

class Picture:
    """The truth of a synthetic sweep: mu0 = mu0 + mu0_slope log10 p (falling with p, as the
    study's SI has it, and inside 0.2 +- 0.05 at p >= 50); mu = mu0 below
    Gamma = gamma_weak, mu = max(mu_min, min(mu0, c/u)) above 2 gamma_weak (a log blend
    between), mu = floor above u = u_sl; sigma_H/H_bar flat at s0 below gamma_rise0, up to s_peak
    at gamma_peak, a drop to s_low after it, growing again above Gamma = 10, where the
    H distribution has two modes (when bimodal)."""

    def __init__(self, **kw):
        self.mu0, self.mu0_slope, self.c = 0.22, -0.015, 0.1
        self.gamma_weak, self.u_sl, self.floor = 0.1, 10.0, 0.003
        self.s0, self.gamma_rise0, self.gamma_peak, self.s_peak, self.s_low = 0.002, 0.1, 1.5, 0.05, 0.005
        self.mu_min = 0.0
        self.gamma_weak_at = {}  # A -> a factor on gamma_weak at that amplitude
        self.bimodal = True
        self.rel_err = 0.02
        self.__dict__.update(kw)

    def mu0_at(self, p):
        return self.mu0 + self.mu0_slope * math.log10(p)

    def mu(self, p, f, A):
        mu0 = self.mu0_at(p)
        if f == 0:
            return mu0
        u, g = 2 * math.pi * f * A, A * (2 * math.pi * f) ** 2 / p
        if u > self.u_sl:
            return self.floor
        gw = self.gamma_weak * self.gamma_weak_at.get(A, 1.0)
        if g < gw:
            return mu0
        high = max(self.mu_min, min(mu0, self.c / u))
        if g >= 2 * gw:
            return high
        w = math.log(g / gw) / math.log(2.0)
        return math.exp((1 - w) * math.log(mu0) + w * math.log(high))

    def sigma(self, p, f, A):
        g = A * (2 * math.pi * f) ** 2 / p if f > 0 else 0.0
        if g < self.gamma_rise0:
            return self.s0
        if g <= self.gamma_peak:
            w = math.log(g / self.gamma_rise0) / math.log(self.gamma_peak / self.gamma_rise0)
            return self.s0 * (self.s_peak / self.s0) ** w
        if g <= 10:
            return self.s_low
        return self.s_low * (g / 10) ** 0.5


def classify(mu, err, mu0, mu0_err):
    """The file's phase rule (analysis defaults: 0.01, 0.9, 2 sigma) on a 95 % interval."""
    if mu + 1.96 * err < 0.01:
        return PHASE_ENUM["superlubric"]
    if mu - 1.96 * err < 0.01:
        return PHASE_ENUM["undetermined"]
    r = mu / mu0
    sr = r * math.hypot(err / mu, mu0_err / mu0)
    if r + 2 * sr < 0.9:
        return PHASE_ENUM["weakening"]
    if r - 2 * sr >= 0.9:
        return PHASE_ENUM["no_weakening"]
    return PHASE_ENUM["undetermined"]


def predicted(p, f, A):
    if f == 0:
        return 0
    g, u = A * (2 * math.pi * f) ** 2 / p, 2 * math.pi * f * A
    if g < 0.1:
        return 0
    return 2 if u > max(10.0, math.sqrt(0.2 * A * p)) else 1


def penalty(mu, mu0, p, f, A):
    w = 2 * math.pi * f
    return mu / mu0 + (1 / mu0) * (1 / (24 * math.sqrt(3))) * w ** 3 / p * A ** 2 + (2 / (mu0 * math.pi)) * w * A - 1


def h_histogram(rng, H, sd, two):
    if two:
        h = np.concatenate([rng.normal(H - 1.3 * sd, 0.45 * sd, SAMPLES // 2),
                            rng.normal(H + 1.3 * sd, 0.45 * sd, SAMPLES // 2)])
    else:
        h = rng.normal(H, max(sd, 1e-4), SAMPLES)
    lo, hi = h.min(), h.max()
    return np.histogram(h, bins=BINS, range=(lo, hi))[0], lo, hi


def write_file(path, picture=None, pressures=STUDY_P, amplitudes=(0.1, 1.0), freqs=FREQS,
               failed=(), missing_reference=(), seed=5, series=False):
    """A results file (one replica per point, /points and /jobs) of `picture` on the grid;
    points in `failed` ((p, f, A) tuples) have no finished replica; pressures in
    `missing_reference` lack their f = 0 point; `series`: every finished job's time series
    (/jobs/series/<id_hex>: t, H, mu over 20 d/V). Returns the rows written as dicts."""
    pic = picture or Picture()
    rng = np.random.default_rng(seed)
    rows = []
    for p in pressures:
        if p not in missing_reference:
            rows.append(dict(p=p, f=0.0, A=0.0))
        for f in freqs:
            for A in amplitudes:
                rows.append(dict(p=p, f=float(f), A=A))
    n = len(rows)
    col = {k: np.full(n, np.nan) for k in (
        "p", "f", "A", "u", "Gamma", "mu", "mu_err", "mu_ci_low", "mu_ci_high", "mu0", "mu0_err",
        "mu_over_mu0", "mu_over_mu0_err", "H_mean", "H_err", "sigma_H_over_H", "sigma_H_over_H_err",
        "energy_penalty", "H_hist_lo", "H_hist_hi")}
    phase, ppred, status = (np.zeros(n, dtype=np.int8) for _ in range(3))
    reference = np.zeros(n, dtype=np.int8)
    hist = np.zeros((n, BINS), dtype=np.int64)
    mu0s = {p: (pic.mu0_at(p), pic.rel_err * pic.mu0_at(p)) for p in pressures}
    for i, r in enumerate(rows):
        p, f, A = r["p"], r["f"], r["A"]
        col["p"][i], col["f"][i], col["A"][i] = p, f, A
        col["u"][i], col["Gamma"][i] = 2 * math.pi * f * A, A * (2 * math.pi * f) ** 2 / p
        reference[i] = f == 0
        ppred[i] = predicted(p, f, A)
        if (p, f, A) in failed:
            status[i], phase[i] = STATUS_ENUM["failed"], PHASE_ENUM["none"]
            continue
        mu = pic.mu(p, f, A)
        err = pic.rel_err * mu
        mu0, mu0_err = mu0s[p]
        col["mu"][i], col["mu_err"][i] = mu, err
        col["mu_ci_low"][i], col["mu_ci_high"][i] = mu - 1.96 * err, mu + 1.96 * err
        if p not in missing_reference:
            col["mu0"][i], col["mu0_err"][i] = mu0, mu0_err
            col["mu_over_mu0"][i] = mu / mu0
            col["mu_over_mu0_err"][i] = mu / mu0 * math.hypot(err / mu, mu0_err / mu0)
            col["energy_penalty"][i] = penalty(mu, mu0, p, f, A)
            phase[i] = PHASE_ENUM["no_weakening"] if f == 0 else classify(mu, err, mu0, mu0_err)
        else:
            phase[i] = PHASE_ENUM["superlubric"] if mu + 1.96 * err < 0.01 else PHASE_ENUM["undetermined"]
        s = pic.sigma(p, f, A)
        H = 15.0
        col["H_mean"][i], col["H_err"][i] = H, 0.01
        col["sigma_H_over_H"][i], col["sigma_H_over_H_err"][i] = s, 0.03 * s
        two = pic.bimodal and col["Gamma"][i] > 10
        hist[i], col["H_hist_lo"][i], col["H_hist_hi"][i] = h_histogram(rng, H, s * H, two)
    finished = status != STATUS_ENUM["failed"]
    config = {"grid": {"pressure": list(pressures), "frequency": list(freqs), "amplitude": list(amplitudes)},
              "analysis": {"superlubric_mu": 0.01, "weakening_ratio": 0.9, "weakening_sigmas": 2.0,
                           "fit_gamma_min": 0.2}, "run": {"replicas": 1}}
    pe = h5py.enum_dtype(PHASE_ENUM, basetype="i1")
    se = h5py.enum_dtype(STATUS_ENUM, basetype="i1")
    with h5py.File(path, "w") as h5:
        h5.attrs["program"] = "vibroshear"
        h5.attrs["version"] = "test"
        h5.attrs["config"] = json.dumps(config)
        h5.attrs["layout_version"] = np.int64(1)
        for name in ("jobs", "points"):
            g = h5.create_group(name)
            for k, v in col.items():
                if name == "points" and k.startswith("H_hist"):
                    continue
                g.create_dataset(k, data=v)
            g.create_dataset("reference", data=reference)
            g.create_dataset("phase", data=phase, dtype=pe)
            g.create_dataset("phase_predicted", data=ppred, dtype=pe)
            g.create_dataset("status", data=status, dtype=se)
        g = h5["jobs"]
        g.create_dataset("point", data=np.arange(n, dtype=np.int64))
        g.create_dataset("replica", data=np.zeros(n, dtype=np.int64))
        g.create_dataset("H_histogram", data=hist)
        if series:
            ids = ["%016x" % (i + 1) for i in range(n)]
            g.create_dataset("id_hex", data=ids, dtype=h5py.string_dtype())
            t = np.arange(1, 401) * 0.05
            for i in np.flatnonzero(finished):
                s = g.create_group("series/" + ids[i])
                s.create_dataset("t", data=t)
                H, sd = col["H_mean"][i], col["sigma_H_over_H"][i] * col["H_mean"][i]
                s.create_dataset("H", data=H + sd * math.sqrt(2) * np.sin(2 * math.pi * col["f"][i] * t))
                s.create_dataset("mu", data=np.full(len(t), col["mu"][i]))
        g = h5["points"]
        g.create_dataset("n_replicas", data=np.ones(n, dtype=np.int64))
        g.create_dataset("n_finished", data=finished.astype(np.int64))
    return rows


def points(path):
    return rp.load_points(path)


def run(*args):
    return subprocess.run([PYTHON, "-m", REPRODUCE, *args], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, MPLBACKEND="Agg"))


class TempDir:
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    @classmethod
    def file(cls, name, **kw):
        path = os.path.join(cls.tmp.name, name + ".h5")
        write_file(path, **kw)
        return path


def verdicts(path, rules=None):
    pts = points(path)
    rules = rules or rp.Rules()
    return {s.number: s for s in (claim(pts, rules) for claim in rp.CLAIMS)}
