"""Several results files joined into one Results (combine, and vibroshear.load_many): sweeps
of the same scene and run settings over different grids, as a grid run in stages, one
pressure per sweep. Files whose settings differ, or that hold the same state point with
different numbers, are refused.
"""

import json

import numpy as np

from .tables import SETTING_COLUMNS, ResultsError, Table

# What may differ between sweeps that are joined: the grid, the output options, the
# sharding, and the run's keys that change no number of a job (the checkpoint interval)
# or only how many replicas a point has. Every other key of the resolved config (scene,
# the rest of run, analysis, bootstrap, seed) must match.
_JOIN_IGNORED = {"grid": None, "output": None, "shard": None,
                 "run": {"checkpoint_interval", "replicas", "reference_replicas"}}


def _join_view(config):
    out = {}
    for k, v in config.items():
        if k in _JOIN_IGNORED and _JOIN_IGNORED[k] is None:
            continue
        if k in _JOIN_IGNORED and isinstance(v, dict):
            v = {kk: vv for kk, vv in v.items() if kk not in _JOIN_IGNORED[k]}
        out[k] = v
    return out


def _first_difference(a, b, where=""):
    """The first key path where two JSON values differ, as 'scene.particles (3150 vs 800)'."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if a.get(k) != b.get(k):
                return _first_difference(a.get(k), b.get(k), where + ("." if where else "") + k)
        return where
    return "%s (%s vs %s)" % (where, json.dumps(a), json.dumps(b))


def _concat_tables(tables, masks, group, path):
    """The rows of each table that its mask keeps, one after another."""
    n = int(sum(int(m.sum()) for m in masks))
    out = Table(path, group, n)
    names = [name for name in tables[0] if all(name in t for t in tables)]
    for name in names:
        if name in tables[0].codes:
            out.set_enum(name, np.concatenate([t.codes[name][m] for t, m in zip(tables, masks)]))
        else:
            out[name] = np.concatenate([np.asarray(t[name])[m] for t, m in zip(tables, masks)])
        out.attrs[name] = dict(tables[0].attrs.get(name, {}))
    return out


# Columns that may differ between two runs of the same jobs: timings, and row indices.
_RERUN_FREE = {"wall_time", "point", "job", "first_job"}


def _same_rows(a, rows_a, b, rows_b):
    """The first column whose values differ between rows of two tables (NaN equal to NaN),
    or None when every shared column agrees."""
    for name in a:
        if name in _RERUN_FREE or name not in b:
            continue
        x, y = np.asarray(a[name])[rows_a], np.asarray(b[name])[rows_b]
        if x.shape != y.shape:
            return name
        if x.dtype.kind == "f" and y.dtype.kind == "f":
            if not np.array_equal(x, y, equal_nan=True):
                return name
        elif not np.array_equal(x, y):
            return name
    return None


def combine(results, path=None):
    """One Results of several (sweeps of the same scene and run settings over different
    grids): /jobs and /points one after another in the order given, the jobs' point rows
    and the points' first_job pointing into the joined tables. A state point that two
    files both hold is kept once when both hold it bit for bit (the same jobs with the
    same numbers: the f = 0 reference of a pressure run in two parts, say, since a job's
    numbers do not depend on the grid around it); the summary is empty (a fit over the
    joined points is the caller's); attrs, config and version are the first file's, with
    `sources` listing every file. Raises ResultsError naming the files when their
    settings differ, when one is an old layout without /points, or when a state point is
    in two of them with different numbers."""
    results = list(results)
    if not results:
        raise ResultsError("no results files to join")
    if len(results) == 1:
        return results[0]
    first = results[0]
    for r in results:
        if r.legacy:
            raise ResultsError("%s: written before /points existed; only files with /points can be joined" % r.path)
        if r.config is None:
            raise ResultsError("%s: has no root attribute config; its settings cannot be compared" % r.path)
        first_view, view = _join_view(first.config), _join_view(r.config)
        if view != first_view:
            raise ResultsError("%s and %s: sweeps of different settings cannot be joined: %s differs"
                               % (first.path, r.path, _first_difference(first_view, view)))
    bins = {r.hist.shape[1] for r in results if r.hist is not None}
    if len(bins) > 1:
        raise ResultsError("files with different H histogram bins (%s) cannot be joined"
                           % ", ".join(str(b) for b in sorted(bins)))
    # A state point is its (p, f, A) and its numerical settings (a file with setting axes
    # holds one (p, f, A) at several).
    key_columns = ("p", "f", "A") + tuple(c for c in SETTING_COLUMNS if all(c in r.points for r in results))
    seen = {}  # key -> (file index, point row)
    point_masks, job_masks = [], []
    for k, r in enumerate(results):
        keep = np.ones(r.points.n, dtype=bool)
        for row in range(r.points.n):
            key = tuple(float(r.points[c][row]) for c in key_columns)
            if key not in seen:
                seen[key] = (k, row)
                continue
            k0, row0 = seen[key]
            r0 = results[k0]
            differs = _same_rows(r0.points, [row0], r.points, [row])
            jobs0, jobs1 = r0.replicas_of(row0), r.replicas_of(row)
            if differs is None:
                differs = _same_rows(r0.jobs, jobs0, r.jobs, jobs1)
            if differs is not None:
                raise ResultsError("%s and %s: both hold the state point p = %g, f = %g, A = %g, with different "
                                   "%s; join files of different grids (or of the same jobs)"
                                   % (r0.path, r.path, *key[:3], differs))
            keep[row] = False
        point_masks.append(keep)
        job_masks.append(keep[np.asarray(r.jobs["point"], dtype=np.int64)])
    from .results import Results  # here, not at the top: vibroshear.results imports this module

    joined = Results.__new__(Results)
    joined.path = path or " + ".join(r.path for r in results)
    joined.sources = [r.path for r in results]
    joined.attrs = dict(first.attrs)
    joined.version = first.version
    joined.layout_version = first.layout_version
    joined.config = first.config
    joined.legacy = False
    jobs = [r.jobs for r in results]
    points = [r.points for r in results]
    joined.jobs = _concat_tables(jobs, job_masks, "/jobs", joined.path)
    joined.points = _concat_tables(points, point_masks, "/points", joined.path)
    # Old row -> joined row, per file (-1: a row kept from an earlier file instead).
    point_maps, job_maps, p0, j0 = [], [], 0, 0
    for pm, jm in zip(point_masks, job_masks):
        point_maps.append(np.where(pm, p0 + np.cumsum(pm) - 1, -1))
        job_maps.append(np.where(jm, j0 + np.cumsum(jm) - 1, -1))
        p0, j0 = p0 + int(pm.sum()), j0 + int(jm.sum())
    joined.jobs["point"] = np.concatenate([pmap[np.asarray(t["point"], dtype=np.int64)[jm]]
                                           for t, jm, pmap in zip(jobs, job_masks, point_maps)])
    joined.points["first_job"] = np.concatenate([
        np.where(fj >= 0, jmap[np.maximum(fj, 0)], -1)
        for fj, jmap in ((np.asarray(t["first_job"], dtype=np.int64)[pm], jmap)
                         for t, pm, jmap in zip(points, point_masks, job_maps))])
    # The row indices (dimension scales of the tables) count the joined rows.
    if "point" in joined.points:
        joined.points["point"] = np.arange(joined.points.n, dtype=np.asarray(points[0]["point"]).dtype)
    if "job" in joined.jobs:
        joined.jobs["job"] = np.arange(joined.jobs.n, dtype=np.asarray(jobs[0]["job"]).dtype)
    if all(r.hist is not None for r in results):
        joined.hist = np.concatenate([r.hist[m] for r, m in zip(results, job_masks)])
        joined.jobs["H_histogram"] = joined.hist
    else:
        joined.hist = None
        joined.jobs.pop("H_histogram", None)
    # The boundaries are per (settings, p, A): each file's rows, one after another (a (p, A)
    # two files both hold is kept from the first); None when no file has them.
    bounds = [r.boundaries for r in results if r.boundaries is not None and r.boundaries.n]
    joined.boundaries = None
    if bounds:
        keys = ("p", "A", "boundary") + tuple(c for c in SETTING_COLUMNS if all(c in b for b in bounds))
        seen_rows, masks = set(), []
        for b in bounds:
            mask = np.zeros(b.n, dtype=bool)
            for row in range(b.n):
                key = tuple(str(b[c][row]) if c == "boundary" else float(b[c][row]) for c in keys)
                if key not in seen_rows:
                    seen_rows.add(key)
                    mask[row] = True
            masks.append(mask)
        joined.boundaries = _concat_tables(bounds, masks, "/boundaries", joined.path)
        if "row" in joined.boundaries:
            joined.boundaries["row"] = np.arange(joined.boundaries.n, dtype=np.int64)
    joined.phase_diagram = {}
    joined.summary = {}
    joined._series_groups = None
    joined._parts = tuple(results)
    joined._job_source = [(k, local) for k, m in enumerate(job_masks) for local in np.flatnonzero(m)]
    return joined
