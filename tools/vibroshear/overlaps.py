"""The peak overlaps a sweep's jobs reached, against the bound and the prediction.

For every finished job of the files it reads /jobs/max_overlap (the largest overlap the
run reached, in d) and /jobs/k_n, and computes a calibrated prediction at the job's k_n
(whatever stiffness rule chose it: the files of a sweep run with the impact rule, another
calibrated model or a fixed stiffness are judged by the same model): `--model
calibrated_flow` (the default, docs/model.md eq. (10.2b)) or `calibrated` (eq. (10.2)).
Per pressure and over all jobs it prints:

- jobs: finished jobs (failed ones are left out: they have no peak of a whole run);
- above bound: jobs whose peak passed scene.max_overlap (the /jobs/overlap_exceeded flag);
- largest: the largest peak;
- measured/predicted: its median, and the 10 % and 90 % quantiles;
- within x2: the share of jobs whose peak is within a factor 2 of the prediction;
- below margin: the share below overlap_margin (default 1.5) times the prediction, the
  share that auto stiffness's margin is meant to cover (docs/model.md eq. (10.3)).

`--bands` adds the same table by band of Gamma (below 0.2, 0.2 to 2.5 where the layer
starts to flow, above 2.5). `--fit` refits the model's constants to the files' jobs (least
squares in the log of measured/predicted, scipy), `--leave-out p` refits without each
pressure in turn, judging the left-out pressure by the others' fit, and `--vs FILE ...`
judges other files' jobs, which the fit did not see, by it. Linear contacts only
(the models' Hertz form is not calibrated).

    python3 -m vibroshear.overlaps FILE.h5 [FILE.h5 ...] [--model M] [--markdown] [--bands]
        [--fit [--leave-out p] [--vs FILE.h5 ...]]
"""

import argparse
import math
import sys

import numpy as np

from . import results as vr
from .phases import gamma_and_u
from .text_table import print_table

# The calibrated models' constants (engine/scene.hpp, docs/model.md §10): chain force
# a p d^2, plane impacts at b u, the load's impacts at c sqrt(p) g(Gamma)^(1/2), with
# g = min(Gamma, 1)^q (calibrated, eq. (10.2)) or Gamma^q / (1 + (Gamma/G0)^s)
# (calibrated_flow, eq. (10.2b)).
CALIBRATION = {"a": 173.0, "b": 2.81, "c": 5.15, "q": 0.92}
CALIBRATION_FLOW = {"a": 168.0, "b": 3.04, "c": 9.48, "q": 1.54, "G0": 1.74, "s": 5.63}
MODELS = {"calibrated": CALIBRATION, "calibrated_flow": CALIBRATION_FLOW}
GAMMA_BANDS = ((0.0, 0.2), (0.2, 2.5), (2.5, math.inf))


def heaviest_mass(config):
    """The heaviest flowing grain's mass (rho_p = 1): pi/6 (d_max)^3, d_max from scene.dispersity."""
    scene = (config or {}).get("scene", {})
    dispersity = scene.get("dispersity") or {}
    width = float(dispersity.get("width", 0.0)) if isinstance(dispersity, dict) else 0.0
    return math.pi / 6.0 * (1.0 + width / 2.0) ** 3


def predicted(p, f, A, k_n, m, constants=None):
    """The calibrated prediction of the peak overlap / d for the linear law (arrays):
    eq. (10.2b) when `constants` hold G0 and s (calibrated_flow, the default), else (10.2)."""
    c = constants or CALIBRATION_FLOW
    p = np.asarray(p, dtype=float)
    gamma, u = gamma_and_u(p, f, A)
    chain = c["a"] * p / k_n
    if "G0" in c:
        lift = gamma ** c["q"] / (1.0 + (gamma / c["G0"]) ** c["s"])
    else:
        lift = np.minimum(gamma, 1.0) ** c["q"]
    speeds = (c["b"] * u) ** 2 + c["c"] ** 2 * p * lift
    return np.sqrt(chain * chain + m / k_n * speeds)


def collect(paths):
    """Rows of every finished job: dict of arrays p, f, A, k_n, m, measured, bound, margin, file."""
    cols = {k: [] for k in ("p", "f", "A", "k_n", "m", "measured", "bound", "margin", "law", "file")}
    for path in paths:
        res = vr.load(path)
        jobs = res.jobs
        for name in ("k_n", "max_overlap"):
            if name not in jobs:
                raise vr.ResultsError("%s: /jobs/%s is missing: the file has no peak overlaps" % (path, name))
        scene = (res.config or {}).get("scene", {})
        bound = float(scene.get("max_overlap", 0.05))
        margin = float(scene.get("overlap_margin", 1.5))
        law = str(scene.get("contact_law", "linear"))
        finished = jobs.codes["status"] != vr.STATUS_CODES["failed"]
        n = int(np.count_nonzero(finished))
        for key, values in (("p", jobs["p"]), ("f", jobs["f"]), ("A", jobs["A"]), ("k_n", jobs["k_n"]),
                            ("measured", jobs["max_overlap"])):
            cols[key].append(np.asarray(values, dtype=float)[finished])
        cols["m"].append(np.full(n, heaviest_mass(res.config)))
        cols["bound"].append(np.full(n, bound))
        cols["margin"].append(np.full(n, margin))
        cols["law"].append(np.array([law] * n))
        cols["file"].append(np.array([path] * n))
    return {k: np.concatenate(v) if v else np.array([]) for k, v in cols.items()}


def table(rows, constants=None):
    """One dict per pressure and one for all jobs (p = None)."""
    pred = predicted(rows["p"], rows["f"], rows["A"], rows["k_n"], rows["m"], constants)
    ratio = rows["measured"] / pred
    out = []
    groups = [(p, rows["p"] == p) for p in sorted(set(rows["p"].tolist()))] + [(None, np.ones(len(ratio), bool))]
    for p, sel in groups:
        r = ratio[sel]
        if r.size == 0:
            continue
        out.append({
            "p": p,
            "jobs": int(r.size),
            "above_bound": int(np.count_nonzero(rows["measured"][sel] > rows["bound"][sel])),
            "largest": float(rows["measured"][sel].max()),
            "ratio_median": float(np.median(r)),
            "ratio_q10": float(np.quantile(r, 0.1)),
            "ratio_q90": float(np.quantile(r, 0.9)),
            "within_2": float(np.mean((r >= 0.5) & (r <= 2.0))),
            "below_margin": float(np.mean(r <= rows["margin"][sel])),
        })
    return out


def fit(rows, start=None):
    """The constants of the model `start` (default calibrated_flow's) that minimise the
    squared log of measured/predicted."""
    try:
        from scipy.optimize import least_squares
    except ImportError as exc:  # pragma: no cover - scipy is an optional dependency
        raise SystemExit("vibroshear-overlaps: --fit needs scipy (%s)" % exc)
    c0 = start or CALIBRATION_FLOW
    names = [k for k in ("a", "b", "c", "q", "G0", "s") if k in c0]
    logged = {"a", "b", "c", "G0"}  # positive: fitted in log
    x0 = np.array([math.log(c0[k]) if k in logged else c0[k] for k in names])

    def constants(x):
        return {k: math.exp(v) if k in logged else float(v) for k, v in zip(names, x)}

    def residuals(x):
        return np.log(rows["measured"] / predicted(rows["p"], rows["f"], rows["A"], rows["k_n"], rows["m"],
                                                   constants(x)))

    return constants(least_squares(residuals, x0).x)


def _describe(c):
    return ", ".join("%s = %.4g" % (k, v) for k, v in c.items())


def _subset(rows, sel):
    return {k: v[sel] for k, v in rows.items()}


def _print(tab, markdown, title):
    head = ("p", "jobs", "above bound", "largest / d", "measured/predicted median (10-90 %)",
            "within x2", "below margin")
    lines = [("all" if row["p"] is None else "%g" % row["p"], "%d" % row["jobs"], "%d" % row["above_bound"],
              "%.4f" % row["largest"],
              "%.2f (%.2f-%.2f)" % (row["ratio_median"], row["ratio_q10"], row["ratio_q90"]),
              "%.1f %%" % (100 * row["within_2"]), "%.1f %%" % (100 * row["below_margin"])) for row in tab]
    print(title)
    print_table(head, lines, markdown)


def _linear_only(rows, what):
    """The rows of linear contacts; the Hertz ones left out, said on stderr."""
    hertz = rows["law"] != "linear"
    if np.any(hertz):
        print("vibroshear-overlaps: %d Hertz jobs of %s left out (the models are calibrated for the linear law)"
              % (np.count_nonzero(hertz), what), file=sys.stderr)
    return _subset(rows, ~hertz)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="vibroshear-overlaps",
                                 description="Peak overlaps of a sweep's jobs against the bound and a "
                                             "calibrated prediction (docs/model.md eqs. (10.2), (10.2b)).")
    ap.add_argument("files", nargs="+", help="results files (FILE.h5)")
    ap.add_argument("--model", choices=sorted(MODELS), default="calibrated_flow",
                    help="the prediction the jobs are judged by (default calibrated_flow, eq. (10.2b))")
    ap.add_argument("--markdown", action="store_true", help="tables as Markdown")
    ap.add_argument("--bands", action="store_true",
                    help="also the table by band of Gamma: below 0.2, 0.2 to 2.5, above 2.5")
    ap.add_argument("--fit", action="store_true", help="refit the model's constants to these jobs (scipy)")
    ap.add_argument("--leave-out", choices=("p",), help="with --fit: refit without each pressure, judge it by the rest")
    ap.add_argument("--vs", nargs="+", metavar="FILE", default=[],
                    help="with --fit: judge these files' jobs, which the fit did not see, by the fit to FILES")
    args = ap.parse_args(argv)
    try:
        rows = collect(args.files)
        other = collect(args.vs) if args.vs else None
    except (vr.ResultsError, OSError) as exc:
        print("vibroshear-overlaps: %s" % exc, file=sys.stderr)
        return 1
    if rows["p"].size == 0:
        print("vibroshear-overlaps: no finished job in %s" % ", ".join(args.files), file=sys.stderr)
        return 1
    rows = _linear_only(rows, " ".join(args.files))
    if rows["p"].size == 0:
        return 1
    constants = MODELS[args.model]
    _print(table(rows, constants), args.markdown, "%s prediction, %s:" % (args.model, _describe(constants)))
    if args.bands:
        gamma, _ = gamma_and_u(rows["p"], rows["f"], rows["A"])
        for lo, hi in GAMMA_BANDS:
            sel = (gamma >= lo) & (gamma < hi)
            if not np.any(sel):
                continue
            print()
            band = ("Gamma < %g" % hi if lo == 0 else "Gamma >= %g" % lo if math.isinf(hi)
                    else "%g <= Gamma < %g" % (lo, hi))
            _print(table(_subset(rows, sel), constants), args.markdown, "jobs at %s (%s):" % (band, args.model))
    if args.fit:
        fitted = fit(rows, constants)
        print()
        _print(table(rows, fitted), args.markdown,
               "%s refitted to these %d jobs, %s:" % (args.model, rows["p"].size, _describe(fitted)))
        if other is not None:
            other = _linear_only(other, " ".join(args.vs))
            print()
            _print(table(other, fitted), args.markdown,
                   "the %d jobs of %s judged by that fit:" % (other["p"].size, " ".join(args.vs)))
        if args.leave_out == "p":
            print()
            left = []
            for p in sorted(set(rows["p"].tolist())):
                rest = fit(_subset(rows, rows["p"] != p), constants)
                tab = table(_subset(rows, rows["p"] == p), rest)
                left.append(tab[0])
            _print(left, args.markdown, "each pressure judged by a fit to the others:")
    return 0


if __name__ == "__main__":
    sys.exit(main())
