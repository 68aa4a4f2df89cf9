"""Synthetic inputs of the package's tests: small results files in the layout of
results_schema/ (with replicas, and as written before /points existed), whose state
points follow the study's picture, and a snapshot of two walls and grains between them.

    PYTHONPATH=tools /usr/bin/python3 tests/synthetic_results.py --write-sample DIR
        writes DIR/results.h5 and DIR/snap.xyz, to look at by hand
"""

import hashlib
import json
import math
import os
import sys

import numpy as np
import h5py

PHASE_ENUM = {"none": -1, "no_weakening": 0, "weakening": 1, "superlubric": 2, "undetermined": 3}
PHASE_ENUM_V1 = {"no_weakening": 0, "weakening": 1, "superlubric": 2}  # before /points
STATUS_ENUM = {"ok": 0, "drifting": 1, "failed": 2}
BINS = 40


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
                  replicas=None, partial_index=12, undetermined_index=16, flags=False,
                  bistable_index=22, overlap_index=27):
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
    that only the status can keep them out of the figures.
    flags (with replicas R > 1): the datasets of two branches and of the overlap bound
    (/points bistable, n_dilated, mu_dense, mu_dilated, H_dense, H_dilated,
    overlap_exceeded, decided; /jobs branch, overlap_exceeded): point bistable_index is
    bistable (replica 0 dense, the others dilated), a replica of point overlap_index
    overlaps grains by 0.08 d (the bound 0.05 d), and every failed job by 0.31 d."""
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
            if flags and k == bistable_index:
                j["H"] = pt["H"] * (1.0 if r == 0 else 1.4)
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
        if flags and j["point"] == overlap_index and j["replica"] == 0:
            col["max_overlap"][i] = 0.08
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
            if flags:
                write_flags(h5, jobs, col, m, bistable_index)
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
                bistable=bistable_index if flags else None, overlap=overlap_index if flags else None,
                partial=partial_index if new and R > 1 else None,
                undetermined=undetermined_index if new else None,
                job_point=np.array([j["point"] for j in jobs]), n_finished=n_finished)
    if new:
        meta.update(u=pf["u"], Gamma=pf["Gamma"], phase=pphase, phase_predicted=ppred,
                    mu=pcol["mu"], job_phase=phase)
    else:
        meta.update(u=col["u"], Gamma=col["Gamma"], phase=phase, phase_predicted=phase_pred)
    return meta


def write_flags(h5, jobs, col, m, bistable_index):
    """/points and /jobs datasets of two branches and of the overlap bound (0.05 d)."""
    n = len(jobs)
    exceeded = (col["max_overlap"] > 0.05).astype(np.int8)
    branch = np.full(n, -1, dtype=np.int8)
    pts = {k: np.full(m, np.nan) for k in ("mu_dense", "mu_dilated", "H_dense", "H_dilated")}
    bistable, n_dilated = np.zeros(m, dtype=np.int8), np.zeros(m, dtype=np.int64)
    point_exceeded = np.zeros(m, dtype=np.int8)
    for i, j in enumerate(jobs):
        point_exceeded[j["point"]] |= exceeded[i]
    rows = [i for i, j in enumerate(jobs) if j["point"] == bistable_index and not j["failed"]]
    dense, dilated = rows[:1], rows[1:]
    branch[dense], branch[dilated] = 0, 1
    bistable[bistable_index], n_dilated[bistable_index] = 1, len(dilated)
    for name, side in (("dense", dense), ("dilated", dilated)):
        pts["mu_" + name][bistable_index] = np.mean([jobs[i]["mu"] for i in side])
        pts["H_" + name][bistable_index] = np.mean([jobs[i]["H"] for i in side])
    g, pg = h5["jobs"], h5["points"]
    g.create_dataset("branch", data=branch)
    g.create_dataset("overlap_exceeded", data=exceeded)
    pg.create_dataset("bistable", data=bistable)
    pg.create_dataset("n_dilated", data=n_dilated)
    for k, v in pts.items():
        pg.create_dataset(k, data=v)
    pg.create_dataset("overlap_exceeded", data=point_exceeded)
    pg.create_dataset("decided", data=np.ones(m, dtype=np.int8))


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


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] != "--write-sample":
        sys.exit("usage: synthetic_results.py --write-sample DIR")
    os.makedirs(sys.argv[2], exist_ok=True)
    write_results(os.path.join(sys.argv[2], "results.h5"))
    write_snapshot(os.path.join(sys.argv[2], "snap.xyz"), grains=1400)
