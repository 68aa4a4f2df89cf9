"""Reads a vibroshear results file (the layout of results_schema/README.md): the one
reader every tool of the package goes through.

    import vibroshear

    res = vibroshear.load("sweep.h5")
    res.points["mu"], res.points["mu_err"]        # one element per state point
    res.points["phase"]                           # names: "no_weakening", "weakening", ...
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

__all__ = ["load", "load_many", "combine", "open_h5", "Results", "Table", "ResultsError", "PHASE_CODES",
           "PHASE_NAMES", "PHASE_LABELS", "phase_label", "STATUS_CODES", "STATUS_NAMES", "SETTING_COLUMNS",
           "predicted_phase", "error_decimals", "select"]

# Canonical integer codes (the layout's enums) and the names the loader gives them: the
# HDF5 enum's member names, which the CSV export writes too.
PHASE_CODES = {"none": -1, "no_weakening": 0, "weakening": 1, "superlubric": 2,
               "undetermined": 3}
PHASE_NAMES = {code: name for name, code in PHASE_CODES.items()}
# The words a figure or a report shows for a phase (not a name to filter on).
PHASE_LABELS = {"none": "none", "no_weakening": "no weakening", "weakening": "weakening",
                "superlubric": "superlubric", "undetermined": "undetermined"}
STATUS_CODES = {"ok": 0, "drifting": 1, "failed": 2}
STATUS_NAMES = {0: "ok", 1: "drifting", 2: "failed"}
ENUMS = {"phase": (PHASE_CODES, PHASE_NAMES), "phase_predicted": (PHASE_CODES, PHASE_NAMES),
         "status": (STATUS_CODES, STATUS_NAMES)}

# The numerical settings that may be sweep axes, as columns of /jobs and /points.
SETTING_COLUMNS = ("particles", "stiffness", "dt_fraction", "production")

GAMMA_ONSET = 0.1        # eq. 2
GAMMA_INDEPENDENT = 0.2  # eq. 3
U_SUPERLUBRIC = 10.0

# Columns of /points that an old file's /jobs provides one to one.
POINT_COLUMNS_FROM_JOBS = [
    "p", "f", "A", "reference", "u", "Gamma", "mu", "mu_err", "mu_ci_low", "mu_ci_high",
    "mu0", "mu0_err", "mu_over_mu0", "mu_over_mu0_err", "H_mean", "H_err",
    "sigma_H_over_H", "sigma_H_over_H_err", "energy_penalty", "vibration_power",
    "max_overlap", "phase", "phase_predicted", "status", "steady", "steps", "wall_time"]


class ResultsError(Exception):
    """A file that cannot be read as a vibroshear results file, or a missing part of it;
    the message names the file and the group, dataset or attribute."""


class MissingDataError(ResultsError, KeyError):
    """A dataset asked for that the file does not have (also a KeyError)."""

    def __str__(self):
        return str(self.args[0]) if self.args else ""


def phase_label(phase):
    """The human words for a phase, given as its name ("no_weakening") or its code (0):
    "no weakening". Raises ValueError naming the value for anything else."""
    if isinstance(phase, (bytes, np.bytes_)):
        phase = phase.decode("utf-8", "replace")
    if isinstance(phase, str):
        if phase not in PHASE_LABELS:
            raise ValueError("phase %r: not a phase name (%s)" % (phase, ", ".join(PHASE_CODES)))
        return PHASE_LABELS[phase]
    if isinstance(phase, (bool, np.bool_)) or not isinstance(phase, (int, np.integer)):
        raise ValueError("phase %r: not a phase name or code" % (phase,))
    if int(phase) not in PHASE_NAMES:
        raise ValueError("phase %r: not a phase code (%s)" % (
            phase, ", ".join("%d" % c for c in sorted(PHASE_NAMES))))
    return PHASE_LABELS[PHASE_NAMES[int(phase)]]


def _text(value):
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value[()])
    return str(value)


def _attr(value):
    """An HDF5 attribute as a plain Python value."""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray):
        if value.shape == ():
            return _attr(value[()])
        if value.dtype.kind in "SO":
            return [_attr(v) for v in value.tolist()]
        return value
    if isinstance(value, np.generic):
        return value.item()
    return value


def _strings(ds):
    raw = ds[()]
    if np.ndim(raw) == 0:
        raw = [raw]
    return np.array([_text(v) for v in np.asarray(raw, dtype=object).reshape(-1)], dtype=str)


def _enum_codes(ds, where, codes):
    """An enum column (HDF5 enum, plain integers or strings) as canonical int64 codes."""
    import h5py

    if h5py.check_string_dtype(ds.dtype) is not None or ds.dtype.kind in "SUO":
        values = _strings(ds)
        out = np.empty(len(values), dtype=np.int64)
        for i, v in enumerate(values):
            key = v.strip().lower().replace(" ", "_")
            if key not in codes:
                raise ResultsError("%s: unknown value %r" % (where, v))
            out[i] = codes[key]
        return out
    raw = np.asarray(ds[()]).astype(np.int64).reshape(-1)
    mapping = h5py.check_enum_dtype(ds.dtype)
    if not mapping:
        return raw
    # Translate through the names in the file, in case its numbering differs.
    out = raw.copy()
    for name, value in mapping.items():
        key = name.lower()
        if key in codes:
            out[raw == int(value)] = codes[key]
    return out


def _names(codes, names):
    return np.array([names.get(int(c), "code %d" % int(c)) for c in codes], dtype=str)


def error_decimals(err):
    """Decimal places that show a positive, finite error to two significant figures: the
    tools print a value and its error to that same place (0.2133 ± 0.0041)."""
    return max(0, 1 - int(math.floor(math.log10(err))))


def gamma_and_u(p, f, A):
    """The dimensionless acceleration Gamma = A (2 pi f)^2 / p and velocity amplitude
    u = 2 pi f A of the vibration (docs/model.md (3.3)), elementwise, as float arrays."""
    p, f, A = (np.asarray(x, dtype=float) for x in (p, f, A))
    with np.errstate(divide="ignore", invalid="ignore"):
        return A * (2 * np.pi * f) ** 2 / p, 2 * np.pi * f * A


def predicted_phase(p, f, A):
    """Eqs. 2 and 3: no weakening for Gamma < 0.1, superlubric for u > max(10, eq. 3),
    weakening in between (codes 0, 1, 2)."""
    p, f, A = (np.asarray(x, dtype=float) for x in (p, f, A))
    gamma, u = gamma_and_u(p, f, A)
    with np.errstate(invalid="ignore"):
        u3 = np.sqrt(GAMMA_INDEPENDENT * A * p)
    out = np.ones(np.shape(p), dtype=np.int64)
    out[~(gamma >= GAMMA_ONSET)] = PHASE_CODES["no_weakening"]
    out[(gamma >= GAMMA_ONSET) & (u > np.maximum(U_SUPERLUBRIC, u3))] = PHASE_CODES["superlubric"]
    return out


class Table(dict):
    """Columns of one group (/jobs or /points): name -> numpy array, all of length `n`.

    Enum columns (phase, phase_predicted, status) hold names (str arrays); their
    integer codes are in `codes`. A missing column raises a ResultsError naming the
    file and the dataset; `column(name, default)` gives a filler instead."""

    def __init__(self, path, group, n):
        super().__init__()
        self.path = path
        self.group = group
        self.n = n
        self.codes = {}
        self.attrs = {}   # dataset attributes (units, description) by column
        self.stored = set()  # the columns read from the file (the others the loader filled in)

    def __missing__(self, name):
        raise MissingDataError("%s: %s/%s is missing" % (self.path, self.group, name))

    def column(self, name, default=np.nan):
        """The column, or an array of `default` when the file does not have it."""
        if name in self:
            return self[name]
        return np.full(self.n, default)

    def code(self, name):
        """Integer codes of an enum column."""
        if name not in self.codes:
            raise MissingDataError("%s: %s/%s is missing" % (self.path, self.group, name))
        return self.codes[name]

    def set_enum(self, name, codes):
        _, names = ENUMS[name]
        self.codes[name] = np.asarray(codes, dtype=np.int64)
        self[name] = _names(self.codes[name], names)

    def __repr__(self):
        return "<Table %s: %d rows, columns %s>" % (self.group, self.n, ", ".join(self.keys()))


def _read_table(h5, path, group_name, required, length_of):
    """Every dataset of a group of equal-length columns, as a Table."""
    import h5py

    where = "/" + group_name
    group = h5[group_name]
    for name in required:
        if name not in group or not isinstance(group[name], h5py.Dataset):
            raise ResultsError("%s: %s/%s is missing" % (path, where, name))
    n = int(group[length_of].shape[0]) if group[length_of].ndim else 1
    table = Table(path, where, n)
    for name, ds in group.items():
        if not isinstance(ds, h5py.Dataset):
            continue
        if h5py.h5ds.is_scale(ds.id) and ds.shape[0] != n:
            continue  # the scale of another dimension (H_bin: the histogram's bins)
        if ds.ndim == 0 or ds.shape[0] != n:
            raise ResultsError("%s: %s/%s has %s rows, %s/%s has %d"
                               % (path, where, name, ds.shape[0] if ds.ndim else "no", where,
                                  length_of, n))
        table.attrs[name] = {k: _attr(v) for k, v in ds.attrs.items()
                             if k in ("units", "description")}
        table.stored.add(name)
        if name in ENUMS:
            table.set_enum(name, _enum_codes(ds, "%s: %s/%s" % (path, where, name),
                                             ENUMS[name][0]))
        elif h5py.check_string_dtype(ds.dtype) is not None or ds.dtype.kind in "SO":
            table[name] = _strings(ds)
        elif ds.dtype.kind == "f":
            table[name] = np.asarray(ds[()], dtype=np.float64)
        else:
            table[name] = np.asarray(ds[()])
    return table


def _complete_state(table):
    """Fills u, Gamma and reference, where an older or hand-made table lacks them, from
    its p, f and A; returns those three as float arrays."""
    p, f, A = (np.asarray(table[k], dtype=float) for k in ("p", "f", "A"))
    gamma, u = gamma_and_u(p, f, A)
    if "u" not in table:
        table["u"] = u
    if "Gamma" not in table:
        table["Gamma"] = gamma
    if "reference" not in table:
        table["reference"] = (f == 0).astype(np.int8)
    return p, f, A


def _complete_jobs(jobs):
    """Fills what an older or hand-made file lacks, from what it has."""
    n = jobs.n
    p, f, A = _complete_state(jobs)
    if "id_hex" not in jobs:
        if "id" in jobs:
            jobs["id_hex"] = np.array(["%016x" % int(v) for v in jobs["id"]], dtype=str)
        else:
            jobs["id_hex"] = np.array([str(i) for i in range(n)], dtype=str)
    if "status" not in jobs:
        jobs.set_enum("status", np.zeros(n, dtype=np.int64))
    if "status_reason" not in jobs:
        jobs["status_reason"] = np.array([""] * n, dtype=str)
    if "phase_predicted" not in jobs:
        jobs.set_enum("phase_predicted", predicted_phase(p, f, A))
    failed = jobs.codes["status"] == STATUS_CODES["failed"]
    if "phase" in jobs:
        # A failed job has no phase (old files stored a placeholder there).
        codes = jobs.codes["phase"].copy()
        codes[failed] = PHASE_CODES["none"]
        jobs.set_enum("phase", codes)
    if "steady" not in jobs:
        jobs["steady"] = (jobs.codes["status"] == STATUS_CODES["ok"]).astype(np.int8)


def _points_from_jobs(jobs):
    """The points of a file without /points: its jobs, one replica each."""
    n = jobs.n
    points = Table(jobs.path, "/points", n)
    for name in POINT_COLUMNS_FROM_JOBS:
        if name in jobs.codes:
            points.set_enum(name, jobs.codes[name])
        elif name in jobs:
            points[name] = np.array(jobs[name], copy=True)
        if name in jobs.attrs:
            points.attrs[name] = dict(jobs.attrs[name])
    finished = jobs.codes["status"] != STATUS_CODES["failed"]
    points["n_replicas"] = np.ones(n, dtype=np.int64)
    points["n_finished"] = finished.astype(np.int64)
    points["n_failed"] = (~finished).astype(np.int64)
    points["mu_spread"] = np.full(n, np.nan)
    if "mu_err" in jobs:
        points["mu_within_err"] = np.array(jobs["mu_err"], copy=True)
    points["first_job"] = np.arange(n, dtype=np.int64)
    return points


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
        try:
            import pandas as pd
        except ImportError:
            raise ResultsError("to_pandas needs pandas, which is not installed")
        source = {"points": self.points, "jobs": self.jobs}.get(table)
        if source is None:
            raise ValueError("table is 'points' or 'jobs', not %r" % (table,))
        return pd.DataFrame({k: v for k, v in source.items() if np.ndim(v) == 1})

    def to_xarray(self, table="phase_diagram"):
        """/phase_diagram, /points or /jobs as an xarray Dataset (xarray must be installed).

        "phase_diagram": the grid, arrays over the coordinates p, f, A (float, as in the
        file) and, alongside, the integer coordinates p_index, f_index, A_index (0, 1, ...
        along each axis): `ds.isel(f=2)` or `select(ds, f=0.171)` pick a value without
        comparing floats for equality (`ds.sel(f=0.171)` raises KeyError: the file's f is
        0.17099999...). "points" / "jobs": the 1-D columns over the dimension point / job,
        text as str (id_hex, status_reason), enums as their names (phase: "no_weakening",
        ...) with the integer codes as <name>_code. Units and descriptions are attrs."""
        try:
            import xarray as xr
        except ImportError:
            raise ResultsError("to_xarray needs xarray, which is not installed "
                               "(Debian: apt-get install python3-xarray)")
        if table == "phase_diagram":
            pd = self.phase_diagram
            if not pd and self._parts:
                raise ResultsError("%s: joined files have no /phase_diagram of their own (each file's "
                                   "is load(path).to_xarray())" % self.path)
            if not pd:
                raise ResultsError("%s: group /phase_diagram is missing" % self.path)
            axes = [a for a in ("p", "f", "A") if a in pd]
            shape = tuple(len(pd[a]) for a in axes)
            data = {}
            for name, value in pd.items():
                if name in axes:
                    continue
                value = np.asarray(value)
                if value.shape == shape:
                    dims = tuple(axes)
                elif "p" in pd and value.shape == (len(pd["p"]),):
                    dims = ("p",)
                else:
                    continue
                if value.dtype.kind in "SO":
                    value = np.array([_text(v) for v in value.reshape(-1)], dtype=str).reshape(value.shape)
                data[name] = xr.Variable(dims, value, attrs=self._phase_diagram_attrs.get(name, {}))
            coords = {}
            for a in axes:
                coords[a] = xr.Variable((a,), np.asarray(pd[a], dtype=float),
                                        attrs=self._phase_diagram_attrs.get(a, {}))
                coords[a + "_index"] = xr.Variable((a,), np.arange(len(pd[a]), dtype=np.int64))
            return xr.Dataset(data, coords=coords, attrs={"source": self.path})
        source = {"points": (self.points, "point"), "jobs": (self.jobs, "job")}.get(table)
        if source is None:
            raise ValueError("table is 'phase_diagram', 'points' or 'jobs', not %r" % (table,))
        columns, dim = source
        data = {}
        for name, value in columns.items():
            if np.ndim(value) != 1 or name == dim:
                continue
            data[name] = xr.Variable((dim,), np.asarray(value), attrs=columns.attrs.get(name, {}))
            if name in columns.codes:
                data[name + "_code"] = xr.Variable((dim,), columns.codes[name])
        return xr.Dataset(data, coords={dim: np.arange(columns.n, dtype=np.int64)},
                          attrs={"source": self.path})

    def __repr__(self):
        return "<vibroshear Results %s: %d points, %d jobs%s>" % (
            self.path, self.points.n, self.jobs.n, ", legacy layout" if self.legacy else "")


def load(path):
    """Reads the results file at `path`; raises ResultsError with the file's name and
    what is missing when it cannot."""
    return Results(os.fspath(path))


def select(data, rtol=1e-5, **values):
    """The cells of an xarray Dataset or DataArray at the grid values given (select(grid,
    p=10, f=0.171, A=1)), each matched to the nearest coordinate within a relative
    tolerance `rtol` (the file's 0.17099999999999998 for 0.171; the default 1e-5 also
    takes a value as "%g" prints it, 1.58489 for 1.584893...) instead of float equality. Raises KeyError naming the coordinate, the value asked for and the nearest
    one when none is within rtol, ValueError for a name that is not a coordinate."""
    chosen = {}
    for name, value in values.items():
        if name not in data.coords:
            raise ValueError("select: %s is not a coordinate (coordinates: %s)"
                             % (name, ", ".join(str(c) for c in data.coords)))
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError("select: %s=%r is not a number" % (name, value))
        axis = np.asarray(data.coords[name].values, dtype=float)
        if axis.ndim != 1 or not len(axis):
            raise ValueError("select: %s is not a one-dimensional coordinate" % name)
        k = int(np.nanargmin(np.abs(axis - value)))
        if not abs(axis[k] - value) <= rtol * max(abs(value), abs(axis[k])):
            raise KeyError("select: %s=%r is not on the grid within rtol=%g (nearest %r; values %s)"
                           % (name, value, rtol, float(axis[k]), ", ".join("%g" % v for v in axis)))
        chosen[name] = k
    return data.isel(chosen)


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
    joined.phase_diagram = {}
    joined.summary = {}
    joined._series_groups = None
    joined._parts = tuple(results)
    joined._job_source = [(k, local) for k, m in enumerate(job_masks) for local in np.flatnonzero(m)]
    return joined


def load_many(paths):
    """Reads several results files and joins them (combine); one path is load(path)."""
    return combine([load(p) for p in paths])
