"""Where a sweep's cost went: its jobs' particle-steps and hours, per pressure and part.

For every job of the files (finished or failed: what was run) the cost is its steps times
its particles (the transient included) and its wall time. The jobs fall into five parts:

- references: the f = 0 points (run.reference_replicas each);
- grid, first replicas: the grid's vibrated points, their first run.replicas.min replicas
  (the whole of a fixed run.replicas);
- grid, added replicas: the replicas adaptive rounds added to them;
- refined, first replicas and refined, added replicas: the same for the frequencies that
  grid.refine added (/points/refined).

The first round is the references and the grid's first replicas, what `vibroshear check`
costs at its minimum; the table gives the whole run against it. Core-hours are given both
as measured (the jobs' wall times: on a shared machine they carry its load) and at
`--ns` nanoseconds per particle-step (default 20, check's figure), with the measured ns
per particle-step job by job (its 10, 50 and 90 % quantiles).

    python3 -m vibroshear.cost FILE.h5 [FILE.h5 ...] [--ns 20] [--markdown]
"""

import argparse
import sys

import numpy as np

from . import results as vr
from .text_table import print_table

PARTS = ("references", "grid, first replicas", "grid, added replicas",
         "refined, first replicas", "refined, added replicas")


def min_replicas(config):
    """run.replicas.min of an adaptive config, or run.replicas when it is a number (1)."""
    replicas = ((config or {}).get("run") or {}).get("replicas", 1)
    if isinstance(replicas, dict):
        return int(replicas.get("min", 2))
    return int(replicas)


def job_parts(res):
    """Per job of a results file: its part (an index into PARTS), particle-steps and wall
    time in seconds."""
    jobs, pts = res.jobs, res.points
    for name in ("steps", "particles", "wall_time"):
        if name not in jobs:
            raise vr.ResultsError("%s: /jobs/%s is missing: the file has no job costs" % (res.path, name))
    n_min = min_replicas(res.config)
    point = np.asarray(jobs["point"], dtype=int)
    refined = np.asarray(pts.column("refined", 0), dtype=bool)[point]
    added = np.asarray(jobs["replica"], dtype=int) >= n_min
    reference = np.asarray(jobs["f"], dtype=float) <= 0
    part = np.where(reference, 0, np.where(refined, 3, 1) + added.astype(int))
    steps = np.asarray(jobs["steps"], dtype=float) * np.asarray(jobs["particles"], dtype=float)
    return part, steps, np.asarray(jobs["wall_time"], dtype=float), np.asarray(jobs["p"], dtype=float)


def rows_of(paths, ns=20.0):
    """One row per pressure and a total row: jobs, particle-steps and core-hours (measured, at
    ns) per part and in all, and the whole against the first round."""
    parts, steps, wall, p = [], [], [], []
    for path in paths:
        a, b, c, d = job_parts(vr.load(path))
        parts.append(a)
        steps.append(b)
        wall.append(c)
        p.append(d)
    parts, steps, wall, p = (np.concatenate(x) for x in (parts, steps, wall, p))
    rows = []
    for label, sel in [("%g" % q, p == q) for q in sorted(set(p.tolist()))] + [("all", np.ones(len(p), dtype=bool))]:
        row = {"p": label, "jobs": int(np.count_nonzero(sel)), "steps": float(steps[sel].sum()),
               "hours": float(wall[sel].sum()) / 3600.0}
        row["hours_ns"] = row["steps"] * ns * 1e-9 / 3600.0
        ran = sel & (steps > 0)
        row["ns_quantiles"] = (np.percentile(wall[ran] / steps[ran] * 1e9, [10, 50, 90]).tolist()
                               if np.any(ran) else [float("nan")] * 3)
        for k in range(len(PARTS)):
            row["part%d" % k] = float(steps[sel & (parts == k)].sum())
            row["jobs%d" % k] = int(np.count_nonzero(sel & (parts == k)))
        first = row["part0"] + row["part1"]
        row["first"] = first
        row["growth"] = row["steps"] / first if first > 0 else float("nan")
        rows.append(row)
    return rows


def print_rows(rows, ns, markdown=False, out=None):
    head = (("p", "jobs", "particle-steps", "core-hours measured", "at %g ns" % ns,
             "ns per particle-step, job by job (10, 50, 90 %)")
            + tuple("%s (jobs)" % name for name in PARTS) + ("first round", "whole / first round"))
    lines = []
    for r in rows:
        shares = tuple("%.0f %% (%d)" % (100.0 * r["part%d" % k] / r["steps"] if r["steps"] > 0 else 0.0,
                                         r["jobs%d" % k]) for k in range(len(PARTS)))
        lines.append((r["p"], "%d" % r["jobs"], "%.3g" % r["steps"], "%.2f" % r["hours"], "%.2f" % r["hours_ns"],
                      ", ".join("%.0f" % x for x in r["ns_quantiles"]))
                     + shares + ("%.3g" % r["first"], "%.2f" % r["growth"]))
    print_table(head, lines, markdown, out)


def positive(text):
    """argparse type: a float > 0."""
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError("must be > 0, got %s" % text)
    return value


def main(argv=None):
    ap = argparse.ArgumentParser(prog="vibroshear-cost", description=__doc__.split("\n\n")[0])
    ap.add_argument("--markdown", action="store_true", help="the table as Markdown")
    ap.add_argument("--ns", type=positive, default=20.0,
                    help="nanoseconds per particle-step for the estimated core-hours (20, vibroshear check's)")
    ap.add_argument("files", nargs="+", help="results files (the shards of one sweep are read together)")
    args = ap.parse_args(argv)
    try:
        print_rows(rows_of(args.files, args.ns), args.ns, args.markdown)
    except (vr.ResultsError, OSError) as exc:
        print("vibroshear-cost: %s" % exc, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
