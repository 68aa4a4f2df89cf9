"""The tables of a results file as vibroshear.results reads them: a Table per group (/jobs,
/points) of equal-length columns, read from HDF5 with the enum columns as names; what an
older or hand-made file lacks filled in from what it has (a file written before /points:
its points are its jobs); and ResultsError, the error every reader raises.
"""

import numpy as np

from .phases import (PHASE_CODES, PHASE_NAMES, STATUS_CODES, STATUS_NAMES, gamma_and_u,
                     predicted_phase)

ENUMS = {"phase": (PHASE_CODES, PHASE_NAMES), "phase_predicted": (PHASE_CODES, PHASE_NAMES),
         "status": (STATUS_CODES, STATUS_NAMES)}

# The numerical settings that may be sweep axes, as columns of /jobs and /points.
SETTING_COLUMNS = ("particles", "stiffness", "dt_fraction", "production")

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


def _read_table(h5, path, group_name, required, length_of, enums=True):
    """Every dataset of a group of equal-length columns, as a Table (the ENUMS columns as
    names and codes; with enums False every text column stays text, as /boundaries'
    status)."""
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
        if enums and name in ENUMS:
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
