"""Reads a vibroshear results file (the layout of results_schema/README.md): the one
reader every tool of the package goes through.

    import vibroshear

    res = vibroshear.load("sweep.h5")
    res.points["mu"], res.points["mu_err"]        # one element per state point
    res.points["phase"]                           # names: "no_weakening", "weakening", ...
    res.boundaries["u_low"], res.boundaries["status"]  # the phase boundaries' brackets
    res.points.codes["phase"]                     # the same as integers (none = -1)
    vibroshear.phase_label("no_weakening")        # "no weakening": for figure legends
    res.jobs["mu"][res.replicas_of(3)]            # the replicas of point 3
    res.series(0)["mu"], res.series("0123456789abcdef")["t"]
    res.config["run"]["replicas"], res.attrs["version"], res.summary["fit_c"]
    res.to_pandas("points")                       # when pandas is installed
    grid = res.to_xarray("phase_diagram")         # when xarray is installed
    vibroshear.select(grid.mu, p=10, f=0.171, A=1)  # a grid value without float equality
    both = vibroshear.load_many(["stage_p1.h5", "stage_p5.h5"])   # sweeps of one scene, joined

A grid too long for one run can be run as several sweeps of the same scene and run
settings (one per pressure, say): `load_many` joins their tables into one Results, and
refuses files whose scene or run settings differ, or that hold the same state point.

Phases are spelled as the HDF5 enum and the CSV tables spell them: "none",
"no_weakening", "weakening", "superlubric", "undetermined" (PHASE_CODES); a filter
written for one matches the others. `phase_label` gives the words a figure shows.

Importing this module has no side effects (no matplotlib, no files opened); h5py is
imported by load().

Files written before /points existed (one job per state point, no replicas) are
read too: their points are their jobs, one replica each (`res.legacy` is True).
Everywhere a failed job or a point without a finished replica has the phase
"none", as in the current layout (old files stored a placeholder phase there).
"""

import json
import math
import os

import numpy as np

# The reader's parts: the enums and eqs. 2-3 (phases), the tables read column by column
# (tables), the pandas and xarray views (frames), the joining of files (join). The names
# a caller uses are names of this module too (vibroshear.results.PHASE_CODES, ...).
from . import frames
from .frames import select
from .join import combine
from .phases import (GAMMA_INDEPENDENT, GAMMA_ONSET, PHASE_CODES, PHASE_LABELS, PHASE_NAMES,  # noqa: F401
                     STATUS_CODES, STATUS_NAMES, U_SUPERLUBRIC, gamma_and_u, phase_label, predicted_phase)
from .tables import (ENUMS, POINT_COLUMNS_FROM_JOBS, SETTING_COLUMNS, MissingDataError,  # noqa: F401
                     ResultsError, Table, _attr, _complete_jobs, _complete_state, _points_from_jobs,
                     _read_table, _text)

__all__ = ["load", "load_many", "combine", "open_h5", "Results", "Table", "ResultsError", "PHASE_CODES",
           "PHASE_NAMES", "PHASE_LABELS", "phase_label", "STATUS_CODES", "STATUS_NAMES", "SETTING_COLUMNS",
           "predicted_phase", "error_decimals", "select"]


def error_decimals(err):
    """Decimal places that show a positive, finite error to two significant figures: the
    tools print a value and its error to that same place (0.2133 ± 0.0041)."""
    return max(0, 1 - int(math.floor(math.log10(err))))


def open_h5(path):
    """The results file at `path` opened read-only with h5py (an h5py.File, to be closed
    by the caller: `with open_h5(path) as h5:`), for the tools that check the layout
    itself (vibroshear.validate). Raises ResultsError naming the file when it does not
    exist or is not HDF5."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise ResultsError("%s: no such file" % path)
    import h5py

    try:
        return h5py.File(path, "r")
    except OSError as exc:
        raise ResultsError("%s: not an HDF5 file (%s)" % (path, exc))


class Results:
    """A results file read whole (except the time series, read on demand).

    jobs, points   Tables (one row per job = replica; one row per state point)
    phase_diagram  dict of the arrays of /phase_diagram (empty when absent)
    boundaries     Table of /boundaries (one row per (settings, p, A) and boundary;
                   status as text), or None when the file has none
    summary        dict of the attributes of /summary (empty when absent)
    attrs          root attributes; config: the parsed root attribute `config`
    legacy         True for a file written before /points (points = jobs)
    hist           /jobs/H_histogram as float [jobs, bins], or None
    """

    def __init__(self, path):
        self.path = path
        import h5py

        h5 = open_h5(path)
        with h5:
            self.attrs = {k: _attr(v) for k, v in h5.attrs.items()}
            program = self.attrs.get("program")
            if program != "vibroshear":
                raise ResultsError(
                    "%s: not a vibroshear results file (root attribute program = %r)"
                    % (path, program))
            if "jobs" not in h5 or not isinstance(h5["jobs"], h5py.Group):
                raise ResultsError("%s: group /jobs is missing" % path)
            self.version = str(self.attrs.get("version", "?"))
            self.layout_version = self.attrs.get("layout_version")
            self.config = None
            if "config" in self.attrs:
                try:
                    self.config = json.loads(self.attrs["config"])
                except (TypeError, ValueError) as exc:
                    raise ResultsError("%s: root attribute config is not JSON (%s)" % (path, exc))
            self.jobs = _read_table(h5, path, "jobs", ("p", "f", "A", "mu"), "p")
            _complete_jobs(self.jobs)
            self.hist = None
            if "H_histogram" in self.jobs:
                hist = np.asarray(self.jobs["H_histogram"])
                if hist.ndim == 2:
                    self.hist = hist.astype(float)
            self.legacy = "points" not in h5
            if self.legacy:
                self.points = _points_from_jobs(self.jobs)
                n = self.jobs.n
                if "replica" not in self.jobs:
                    self.jobs["replica"] = np.zeros(n, dtype=np.int64)
                if "point" not in self.jobs:
                    self.jobs["point"] = np.arange(n, dtype=np.int64)
            else:
                self.points = _read_table(h5, path, "points",
                                          ("p", "f", "A", "mu", "mu_err", "n_replicas"), "p")
                self._complete_points()
            self.phase_diagram = {}
            self._phase_diagram_attrs = {}
            if "phase_diagram" in h5:
                for name, ds in h5["phase_diagram"].items():
                    if isinstance(ds, h5py.Dataset):
                        self.phase_diagram[name] = ds[()]
                        self._phase_diagram_attrs[name] = {k: _attr(v) for k, v in ds.attrs.items()
                                                           if k in ("units", "description")}
            self.boundaries = None
            if "boundaries" in h5 and isinstance(h5["boundaries"], h5py.Group):
                self.boundaries = _read_table(h5, path, "boundaries", ("p", "A", "boundary", "u_low", "u_high",
                                                                      "status"), "p", enums=False)
            self.summary = {}
            if "summary" in h5:
                self.summary = {k: _attr(v) for k, v in h5["summary"].attrs.items()}
            self._series_groups = None
            if "series" in h5["jobs"]:
                self._series_groups = set(h5["jobs/series"].keys())

    def _complete_points(self):
        points, jobs, path = self.points, self.jobs, self.path
        n = points.n
        p, f, A = _complete_state(points)
        for name in ("point", "replica"):
            if name not in jobs:
                raise ResultsError("%s: /jobs/%s is missing (the file has /points)" % (path, name))
        point = np.asarray(jobs["point"], dtype=np.int64)
        if jobs.n and (point.min() < 0 or point.max() >= n):
            raise ResultsError("%s: /jobs/point holds rows outside 0..%d of /points" % (path, n - 1))
        status = jobs.codes["status"]
        finished = np.bincount(point[status != STATUS_CODES["failed"]], minlength=n)
        if "n_finished" not in points:
            points["n_finished"] = finished.astype(np.int64)
        if "n_failed" not in points:
            points["n_failed"] = np.asarray(points["n_replicas"], dtype=np.int64) - points["n_finished"]
        if "status" not in points:
            drifting = np.bincount(point[status == STATUS_CODES["drifting"]], minlength=n)
            codes = np.where(points["n_finished"] == 0, STATUS_CODES["failed"],
                             np.where(drifting > 0, STATUS_CODES["drifting"], STATUS_CODES["ok"]))
            points.set_enum("status", codes)
        if "phase_predicted" not in points:
            points.set_enum("phase_predicted", predicted_phase(p, f, A))
        if "first_job" not in points:
            first = np.full(n, -1, dtype=np.int64)
            for row in range(jobs.n - 1, -1, -1):
                if jobs["replica"][row] == 0:
                    first[point[row]] = row
            points["first_job"] = first
        if "steady" not in points:
            points["steady"] = ((points["n_finished"] > 0)
                                & (points.codes["status"] == STATUS_CODES["ok"])).astype(np.int8)

    # ------------------------------------------------------------------------------

    def replicas_of(self, point_row):
        """Rows in /jobs of the replicas of point `point_row`, in replica order."""
        point_row = int(point_row)
        if not 0 <= point_row < self.points.n:
            raise IndexError("%s: point %d is not a row of /points (0..%d)"
                             % (self.path, point_row, self.points.n - 1))
        rows = np.flatnonzero(np.asarray(self.jobs["point"]) == point_row)
        return rows[np.argsort(np.asarray(self.jobs["replica"])[rows], kind="stable")]

    def finished_replicas_of(self, point_row):
        rows = self.replicas_of(point_row)
        return rows[self.jobs.codes["status"][rows] != STATUS_CODES["failed"]]

    def job_row(self, job):
        """A job given as its row or its id_hex, as a row of /jobs."""
        if isinstance(job, (str, bytes)):
            key = _text(job).lower()
            rows = np.flatnonzero(self.jobs["id_hex"] == key)
            if not len(rows):
                raise ResultsError("%s: no job with id_hex %s in /jobs" % (self.path, key))
            return int(rows[0])
        row = int(job)
        if not 0 <= row < self.jobs.n:
            raise IndexError("%s: job %d is not a row of /jobs (0..%d)"
                             % (self.path, row, self.jobs.n - 1))
        return row

    # A joined Results (combine) keeps its parts and, per joined job row, (part, row there).
    _parts = ()
    _phase_diagram_attrs = {}
    _job_source = ()

    @property
    def parts(self):
        """The files a joined Results was made of (combine), or this one alone."""
        return list(self._parts) or [self]

    def has_series(self):
        if self._parts:
            return all(part.has_series() for part in self._parts)
        return self._series_groups is not None

    def series(self, job):
        """The time series of a job (its row in /jobs or its id_hex): a dict of arrays
        t, H, mu, Fz_top, Fz_bottom, power, max_overlap (those the file holds)."""
        import h5py

        row = self.job_row(job)
        if self._parts:
            part, local = self._job_source[row]
            return self._parts[part].series(int(local))
        key = str(self.jobs["id_hex"][row])
        if self._series_groups is None:
            raise ResultsError("%s: group /jobs/series is missing (the sweep ran with "
                               "output.time_series false)" % self.path)
        if key not in self._series_groups:
            raise ResultsError("%s: /jobs/series/%s is missing (job %d)" % (self.path, key, row))
        with open_h5(self.path) as h5:
            group = h5["jobs/series/" + key]
            return {name: np.asarray(ds[()]) for name, ds in group.items()
                    if isinstance(ds, h5py.Dataset)}

    def to_pandas(self, table="points"):
        """/points or /jobs as a pandas DataFrame (the 1-D columns; enums as names)."""
        return frames.to_pandas(self, table)

    def to_xarray(self, table="phase_diagram"):
        """/phase_diagram, /points or /jobs as an xarray Dataset (xarray must be installed).

        "phase_diagram": the grid, arrays over the coordinates p, f, A (float, as in the
        file) and, alongside, the integer coordinates p_index, f_index, A_index (0, 1, ...
        along each axis): `ds.isel(f=2)` or `select(ds, f=0.171)` pick a value without
        comparing floats for equality (`ds.sel(f=0.171)` raises KeyError: the file's f is
        0.17099999...). "points" / "jobs": the 1-D columns over the dimension point / job,
        text as str (id_hex, status_reason), enums as their names (phase: "no_weakening",
        ...) with the integer codes as <name>_code. Units and descriptions are attrs."""
        return frames.to_xarray(self, table)

    def __repr__(self):
        return "<vibroshear Results %s: %d points, %d jobs%s>" % (
            self.path, self.points.n, self.jobs.n, ", legacy layout" if self.legacy else "")


def load(path):
    """Reads the results file at `path`; raises ResultsError with the file's name and
    what is missing when it cannot."""
    return Results(os.fspath(path))


def load_many(paths):
    """Reads several results files and joins them (combine); one path is load(path)."""
    return combine([load(p) for p in paths])
