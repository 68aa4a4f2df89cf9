"""The state points of a results file as the figures and the study's claims use them:
the data layer under vibroshear.plot and vibroshear.reproduce (no plotting here).

    from vibroshear.points import read
    pts = read("sweep.h5")                     # or Points(vibroshear.load_many([...]))
    pts["mu"], pts.valid, pts.phase, pts.mu0_of(10)
"""

import math

import numpy as np

from . import results as vr  # the one reader of results files

__all__ = ["Points", "read", "max_overlap_bound", "energy_penalty_err", "reference_sigma", "histogram_selection",
           "histogram_density", "histogram_rows_near_gamma"]

STATUS = vr.STATUS_CODES
GAMMA_INDEPENDENT = vr.GAMMA_INDEPENDENT  # eq. 3


class Points:
    """The state points of a results file (/points; an old file's jobs), as the figures
    use them: float columns by name, flags (valid, drifting, bistable, overlap_exceeded),
    phase codes; `results` is the file read by vibroshear.results (the one reader), `jobs`
    its /jobs table (histograms)."""

    FLOAT_COLUMNS = ["p", "f", "A", "u", "Gamma", "mu", "mu_err", "mu0", "mu0_err",
                     "mu_over_mu0", "mu_over_mu0_err", "H_mean", "H_err", "mu_spread",
                     "sigma_H_over_H", "sigma_H_over_H_err", "energy_penalty", "max_overlap",
                     "mu_dense", "mu_dilated", "H_dense", "H_dilated"]
    MAX_OVERLAP = 0.05  # scene.max_overlap's default, d (docs/model.md §10)

    def __init__(self, results):
        if not isinstance(results, vr.Results):
            results = vr.load(results)
        self.results = results
        self.path = results.path
        self.jobs = results.jobs
        pts = results.points
        self.n = pts.n
        self.col = {name: np.asarray(pts.column(name), dtype=float) for name in self.FLOAT_COLUMNS}
        self.col["energy_penalty_err"] = energy_penalty_err(self)
        self.reference = np.asarray(pts["reference"]).astype(int) != 0
        self.status = pts.code("status")
        self.n_replicas = np.asarray(pts.column("n_replicas", 1), dtype=np.int64)
        self.n_finished = np.asarray(pts["n_finished"], dtype=np.int64)
        # A point is drawn when one of its replicas finished.
        self.valid = (self.n_finished > 0) & (self.status != STATUS["failed"])
        self.drifting = self.valid & (self.status == STATUS["drifting"])
        self.phase = pts.codes.get("phase")
        # Two branches (docs/model.md §3.3) and the overlap bound (§10); a file without
        # these datasets has no bistable point, and its overlap flag is its max_overlap
        # against the config's scene.max_overlap.
        self.bistable = self.valid & (np.asarray(pts.column("bistable", 0)) != 0)
        self.n_dilated = np.asarray(pts.column("n_dilated", 0), dtype=np.int64)
        self.max_overlap_bound = max_overlap_bound(results)
        if "overlap_exceeded" in pts:
            exceeded = np.asarray(pts["overlap_exceeded"]) != 0
        else:
            with np.errstate(invalid="ignore"):
                exceeded = self.col["max_overlap"] > self.max_overlap_bound
        self.overlap_exceeded = self.valid & exceeded
        self.phase_predicted = pts.code("phase_predicted")
        self.hist = results.hist
        summary = results.summary
        self.fit_c = float(summary.get("fit_c", float("nan")))
        self.fit_c_err = float(summary.get("fit_c_err", float("nan")))
        self.fit_gamma_min = float(summary.get("fit_gamma_min", GAMMA_INDEPENDENT))

    def __getitem__(self, name):
        return self.col[name]

    def pressures(self):
        return np.unique(self["p"][self.valid & np.isfinite(self["p"])])

    def amplitudes(self):
        sel = self.valid & ~self.reference & np.isfinite(self["A"]) & (self["A"] > 0)
        return np.unique(self["A"][sel])

    def mu0_of(self, p):
        """mu0 and its error for pressure p: the reference point, else the mu0 column."""
        ref = np.flatnonzero(self.valid & self.reference & (self["p"] == p)
                             & np.isfinite(self["mu"]))
        if len(ref):
            i = ref[0]
            return self["mu"][i], self["mu_err"][i]
        rows = self.valid & (self["p"] == p) & np.isfinite(self["mu0"])
        if rows.any():
            i = np.flatnonzero(rows)[0]
            return self["mu0"][i], self["mu0_err"][i]
        return float("nan"), float("nan")

    def histogram_job(self, point):
        """The job whose histogram stands for a point: replica 0, or the first replica
        that finished when replica 0 failed; None when none finished."""
        rows = self.results.finished_replicas_of(point)
        return int(rows[0]) if len(rows) else None


def max_overlap_bound(results):
    """scene.max_overlap of the file's config (d), or its default 0.05."""
    scene = (results.config or {}).get("scene", {}) if isinstance(results.config, dict) else {}
    value = scene.get("max_overlap", Points.MAX_OVERLAP) if isinstance(scene, dict) else Points.MAX_OVERLAP
    try:
        return float(value)
    except (TypeError, ValueError):
        return Points.MAX_OVERLAP


def read(path):
    """The points of the results file at `path` (raises ResultsError)."""
    return Points(vr.load(path))


def energy_penalty_err(res):
    """Standard error of eps (eq. 1) per point from those of mu and mu0: eps + 1 =
    (mu + K)/mu0 with K the vibration terms (known exactly), so
    err^2 = (mu_err/mu0)^2 + ((eps + 1) mu0_err/mu0)^2."""
    eps, mu0 = res["energy_penalty"], res["mu0"]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.hypot(res["mu_err"] / mu0, (eps + 1) * res["mu0_err"] / mu0)


def reference_sigma(res):
    def value(p):
        rows = np.flatnonzero(res.valid & res.reference & (res["p"] == p)
                              & np.isfinite(res["sigma_H_over_H"]))
        return res["sigma_H_over_H"][rows[0]] if len(rows) else float("nan")
    return value


def histogram_selection(res):
    """Per pressure: (p, job row of the reference point or None, job row of the point
    with the largest Gamma or None); a point stands by replica 0 (or its first
    finished replica)."""
    out = []
    g = res["Gamma"]
    for p in res.pressures():
        rows = res.valid & (res["p"] == p)
        ref = np.flatnonzero(rows & res.reference)
        vib = np.flatnonzero(rows & ~res.reference & np.isfinite(g))
        top = vib[np.argmax(g[vib])] if len(vib) else None
        out.append((p, res.histogram_job(ref[0]) if len(ref) else None,
                    res.histogram_job(top) if top is not None else None))
    return out


def histogram_density(res, row):
    """(edges, probability density) of job `row`'s H/d histogram, or None when the file
    has no histogram for it (failed job, no samples, no /jobs/H_histogram)."""
    if row is None or res.hist is None:
        return None
    jobs = res.jobs
    counts = res.hist[row]
    lo, hi = jobs.column("H_hist_lo")[row], jobs.column("H_hist_hi")[row]
    total = counts.sum()
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo and total > 0):
        return None
    edges = np.linspace(lo, hi, len(counts) + 1)
    return edges, counts / (total * (edges[1] - edges[0]))


def histogram_rows_near_gamma(res, p, A, gammas):
    """For one series (pressure p, amplitude A), the job standing for the point whose
    Gamma is nearest (in log) each of `gammas`: a list of (asked Gamma, job row or None),
    without repeating a point."""
    g = res["Gamma"]
    rows = np.flatnonzero(res.valid & ~res.reference & (res["p"] == p) & (res["A"] == A)
                          & np.isfinite(g) & (g > 0))
    out, used = [], set()
    for want in gammas:
        free = [r for r in rows if r not in used]
        if not free:
            out.append((want, None))
            continue
        best = min(free, key=lambda r: abs(math.log(g[r] / want)))
        used.add(best)
        out.append((want, res.histogram_job(best)))
    return out
