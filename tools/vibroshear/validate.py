"""Validates a vibroshear results file against results_schema/results_layout.json.

Checks that every required group, dataset and attribute is present with its dtype,
shape and units; that the one-element-per-job datasets of /jobs (and the
one-element-per-point datasets of /points) have equal lengths; that /points and /jobs
agree (each point's replicas, counts, first_job, status); that each time series group
is consistent and present exactly when the config asks for time series; that enum and
flag values are valid; that the phase diagram's dimension scales are attached; that
the summary counts agree with /jobs and /points.

A file written before a feature of the layout existed (results_layout.json:
"features", e.g. replicas and /points) is checked against the layout as it was then:
the specs marked "since" that feature are not required, those with "before" take their
earlier values; the file is taken to predate the feature when none of the feature's
marks (groups, datasets) is present and its config lacks the feature's key. A feature
marked "optional" (the energy account, output.energy) is one a file has only when its
config asks for it: a file without it is said to be without it, not to predate it. An
attribute marked "optional" (derived_from) is checked when present, not required.

Usage: vibroshear-validate FILE.h5 [--layout results_layout.json]   (python3 -m vibroshear.validate)
Exit 0 when the file is valid; 1 with the list of problems otherwise; 2 on bad usage.
"""

import argparse
import json
import os
import sys

import h5py
import numpy as np

from . import results as vr  # the one place results files are opened

# The layout (results_schema/results_layout.json), shipped inside the package: in the
# checkout tools/vibroshear/results_layout.json is a link to it, an installed package
# holds a copy.
DEFAULT_LAYOUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results_layout.json")
SERIES = "/jobs/series/<id_hex>"


def other_dimension_scale(obj, table_scale):
    """A dimension scale of a dimension other than the table's rows (e.g. /jobs/H_bin)."""
    return (isinstance(obj, h5py.Dataset) and h5py.h5ds.is_scale(obj.id)
            and obj.name.rsplit("/", 1)[-1] != table_scale)


def as_text(value):
    """An attribute or string element as str (h5py gives str or bytes)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.shape == ():
        return as_text(value[()])
    return value


def dtype_problem(obj, want, layout):
    """None when the HDF5 object's dtype matches the layout's token, else a description."""
    dt = obj.dtype
    if want.startswith("enum:"):
        mapping = h5py.check_enum_dtype(dt)
        expected = layout["enums"][want[5:]]
        if mapping is None:
            return "dtype %s, expected an HDF5 enum %s" % (dt, want[5:])
        if dict(mapping) != expected:
            return "enum members %s, expected %s" % (dict(mapping), expected)
        return None
    if want == "string":
        if h5py.check_string_dtype(dt) is None:
            return "dtype %s, expected a string" % dt
        return None
    if h5py.check_enum_dtype(dt) is not None or dt != np.dtype(want):
        return "dtype %s, expected %s" % (dt, want)
    return None


def config_has(config, dotted):
    node = config
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node:
            return False
        node = node[key]
    return True


class Validator:
    def __init__(self, h5, layout):
        self.h5 = h5
        self.layout = layout
        self.problems = []
        self.sizes = {}
        self.features = self.detect_features()

    def detect_features(self):
        """{feature: whether the file has it}; see the module's docstring."""
        config = self.config()
        out = {}
        for name, spec in self.layout.get("features", {}).items():
            has = any(mark in self.h5 for mark in spec.get("marks", []))
            if "config" in spec and isinstance(config, dict) and config_has(config, spec["config"]):
                has = True
            out[name] = has
        return out

    def lacking(self, optional):
        """The features the file lacks that are (not) optional."""
        return sorted(name for name, has in self.features.items()
                      if not has and bool(self.layout["features"][name].get("optional")) == optional)

    def predated(self):
        """The features the file predates (lacks and are not optional)."""
        return self.lacking(optional=False)

    def not_asked(self):
        """The optional features the file lacks (its config did not ask for them)."""
        return self.lacking(optional=True)

    def applicable(self, spec):
        """The spec as it applies to this file, or None when the file predates it."""
        since = spec.get("since")
        if since is not None and not self.features.get(since, True):
            return None
        before = spec.get("before")
        if before:
            spec = dict(spec)
            for feature, changes in before.items():
                if not self.features.get(feature, True):
                    spec.update(changes)
        return spec

    def applicable_list(self, specs):
        return [s for s in (self.applicable(x) for x in specs) if s is not None]

    def problem(self, text):
        self.problems.append(text)

    def bind(self, path, shape, names):
        """Checks `shape` against dimension names, binding names met for the first time."""
        if len(shape) != len(names):
            self.problem("%s: shape %s, expected %d dimensions (%s)" % (path, shape, len(names), ", ".join(names)))
            return False
        ok = True
        for size, name in zip(shape, names):
            if name not in self.sizes:
                self.sizes[name] = size
            elif self.sizes[name] != size:
                self.problem("%s: dimension %s is %d, elsewhere %d" % (path, name, size, self.sizes[name]))
                ok = False
        return ok

    def check_attributes(self, obj, path, specs):
        for spec in self.applicable_list(specs):
            name = spec["name"]
            if name not in obj.attrs:
                if not spec.get("optional"):  # optional: checked when present
                    self.problem("%s: missing attribute %s" % (path, name))
                continue
            value = obj.attrs[name]
            kind = spec["dtype"]
            if kind == "string":
                value = as_text(value)
                if not isinstance(value, str):
                    self.problem("%s@%s: not a string" % (path, name))
                    continue
            elif kind in ("int64", "int8"):
                if not np.issubdtype(np.asarray(value).dtype, np.integer):
                    self.problem("%s@%s: not an integer" % (path, name))
                    continue
            elif kind == "float64":
                if not np.issubdtype(np.asarray(value).dtype, np.floating):
                    self.problem("%s@%s: not a float" % (path, name))
                    continue
            if "value" in spec and value != spec["value"]:
                self.problem("%s@%s: %r, expected %r" % (path, name, value, spec["value"]))
            if spec.get("json"):
                try:
                    json.loads(value)
                except ValueError as e:
                    self.problem("%s@%s: not valid JSON (%s)" % (path, name, e))

    def check_datasets(self, group, path, spec):
        """The datasets a group spec requires; returns {name: dataset} of those found."""
        found = {}
        for d in self.applicable_list(spec["datasets"]):
            where = "%s/%s" % (path, d["name"])
            if d["name"] not in group or not isinstance(group[d["name"]], h5py.Dataset):
                self.problem("missing dataset %s" % where)
                continue
            ds = group[d["name"]]
            found[d["name"]] = ds
            bad = dtype_problem(ds, d["dtype"], self.layout)
            if bad:
                self.problem("%s: %s" % (where, bad))
            self.bind(where, ds.shape, d["shape"])
            for a in spec.get("dataset_attributes", []):
                if a not in ds.attrs:
                    self.problem("%s: missing attribute %s" % (where, a))
            if "units" in ds.attrs and as_text(ds.attrs["units"]) != d["units"]:
                self.problem("%s: units %r, expected %r" % (where, as_text(ds.attrs["units"]), d["units"]))
            self.check_attributes(ds, where, d.get("attributes", []))
            if d["dtype"].startswith("enum:") and ds.size:
                allowed = set(self.layout["enums"][d["dtype"][5:]].values())
                bad_values = sorted(set(np.asarray(ds[()]).reshape(-1).tolist()) - allowed)
                if bad_values:
                    self.problem("%s: values %s are not members of enum %s" % (where, bad_values, d["dtype"][5:]))
            if "values" in d and ds.size:
                bad_values = sorted(set(np.asarray(ds[()]).reshape(-1).tolist()) - set(d["values"]))
                if bad_values:
                    self.problem("%s: values %s not in %s" % (where, bad_values, d["values"]))
        return found

    def run(self):
        groups = self.layout["groups"]
        self.check_attributes(self.h5, "/", self.layout["attributes"]["/"])
        for path, spec in groups.items():
            if path != SERIES and path not in self.h5 and self.applicable(spec) is not None:
                self.problem("missing group %s" % path)
        if "/jobs" not in self.h5:
            return
        jobs_group = self.h5["/jobs"]
        jobs = self.check_datasets(jobs_group, "/jobs", groups["/jobs"])
        n = self.sizes.get("jobs")
        for name, obj in jobs_group.items():  # every one-per-job dataset, required or extra
            if other_dimension_scale(obj, "job"):
                continue  # e.g. H_bin, the scale of H_histogram's bins
            if isinstance(obj, h5py.Dataset) and obj.ndim == 1 and n is not None and obj.shape[0] != n:
                self.problem("/jobs/%s: %d elements, /jobs/id has %d" % (name, obj.shape[0], n))
        if "H_histogram" in jobs:
            hist = jobs["H_histogram"]
            if hist.ndim == 2 and "bins" in hist.attrs and int(hist.attrs["bins"]) != hist.shape[1]:
                self.problem("/jobs/H_histogram: attribute bins %d, %d columns" % (hist.attrs["bins"], hist.shape[1]))
            if hist.size and np.min(hist[()]) < 0:
                self.problem("/jobs/H_histogram: negative counts")
        self.check_series(jobs_group, jobs, n)
        if "/points" in self.h5:
            self.check_points(self.h5["/points"], jobs, n)
        if "/phase_diagram" in self.h5:
            self.check_phase_diagram(self.h5["/phase_diagram"], n)
        if "/summary" in self.h5:
            self.check_summary(self.h5["/summary"], jobs, n)
        if "/boundaries" in self.h5 and "/boundaries" in groups:
            self.check_boundaries(self.h5["/boundaries"], groups["/boundaries"])

    def check_boundaries(self, group, spec):
        found = self.check_datasets(group, "/boundaries", spec)
        if "status" in found:
            statuses = set(as_text(x) for x in np.asarray(found["status"][()]).reshape(-1).tolist())
            bad = sorted(statuses - {"bracketed", "capped", "none", "open"})
            if bad:
                self.problem("/boundaries/status: %s not one of bracketed, capped, none, open" % ", ".join(bad))
        if "u_low" in found and "u_high" in found:
            lo, hi = np.asarray(found["u_low"][()], float), np.asarray(found["u_high"][()], float)
            both = np.isfinite(lo) & np.isfinite(hi)
            if np.any(lo[both] > hi[both]):
                self.problem("/boundaries: u_low above u_high in %d rows" % int(np.sum(lo[both] > hi[both])))

    def config(self):
        try:
            return json.loads(as_text(self.h5.attrs["config"]))
        except (KeyError, ValueError, TypeError):
            return None

    def check_series(self, jobs_group, jobs, n):
        config = self.config()
        wanted = None
        if isinstance(config, dict) and isinstance(config.get("output"), dict):
            wanted = config["output"].get("time_series")
        present = "series" in jobs_group
        if wanted is True and not present:
            self.problem("missing group /jobs/series (config output.time_series is true)")
        if wanted is False and present:
            self.problem("/jobs/series is present but config output.time_series is false")
        if not present or "id_hex" not in jobs or n is None:
            return
        ids = [as_text(x) for x in jobs["id_hex"][()]]
        series = jobs_group["series"]
        missing = [h for h in ids if h not in series]
        if missing:
            self.problem("/jobs/series: no group for %d jobs (first %s)" % (len(missing), missing[0]))
        extra = sorted(set(series.keys()) - set(ids))
        if extra:
            self.problem("/jobs/series: groups of no job: %s" % ", ".join(extra[:5]))
        spec = self.layout["groups"][SERIES]
        for index, hex_id in enumerate(ids):
            if hex_id not in series:
                continue
            path = "/jobs/series/" + hex_id
            group = series[hex_id]
            self.check_attributes(group, path, self.layout["attributes"][SERIES])
            if "job_index" in group.attrs and int(group.attrs["job_index"]) != index:
                self.problem("%s@job_index: %d, but the job is row %d of /jobs" % (path, group.attrs["job_index"], index))
            self.sizes.pop("samples", None)  # each job has its own length
            self.check_datasets(group, path, spec)

    def check_phase_diagram(self, group, n):
        found = self.check_datasets(group, "/phase_diagram", self.layout["groups"]["/phase_diagram"])
        for axis in ("p", "f", "A"):
            if axis in found:
                values = found[axis][()]
                if values.size > 1 and not np.all(np.diff(values) > 0):
                    self.problem("/phase_diagram/%s: not strictly increasing" % axis)
                if axis == "f" and np.any(values <= 0):
                    self.problem("/phase_diagram/f: holds a frequency <= 0")
        for d in self.layout["groups"]["/phase_diagram"]["datasets"]:
            ds = found.get(d["name"])
            if ds is None:
                continue
            if d.get("scale"):
                if as_text(ds.attrs.get("CLASS", b"")) != "DIMENSION_SCALE":
                    self.problem("/phase_diagram/%s: not a dimension scale" % d["name"])
                continue
            for k, axis in enumerate(d["shape"]):
                if k < ds.ndim and not any(s.name == "/phase_diagram/" + axis for s in ds.dims[k].values()):
                    self.problem("/phase_diagram/%s: scale %s not attached to dimension %d" % (d["name"], axis, k))
        m = self.sizes.get("points")
        for name, rows in (("job_index", n), ("reference_index", n), ("point_index", m),
                           ("reference_point", m)):
            if name in found and rows is not None and found[name].size:
                v = found[name][()]
                if np.any((v < -1) | (v >= rows)):
                    self.problem("/phase_diagram/%s: rows outside -1..%d" % (name, rows - 1))
        self.check_grid_points(found)

    def check_grid_points(self, found):
        """Each cell's point_index names a point of /points at the cell's p, f, A, and
        job_index is that point's first_job."""
        if "/points" not in self.h5 or "point_index" not in found:
            return
        pts = self.h5["/points"]
        if not all(k in pts for k in ("p", "f", "A")) or not all(k in found for k in ("p", "f", "A")):
            return
        index = found["point_index"][()]
        m = pts["p"].shape[0]
        if index.ndim != 3 or np.any((index < -1) | (index >= m)):
            return
        cols = {k: pts[k][()] for k in ("p", "f", "A")}
        axes = [found[k][()] for k in ("p", "f", "A")]
        first = pts["first_job"][()] if "first_job" in pts else None
        jobs = found["job_index"][()] if "job_index" in found else None
        for cell in zip(*np.nonzero(index >= 0)):
            k = index[cell]
            where = [axes[d][cell[d]] for d in range(3)]
            if [cols["p"][k], cols["f"][k], cols["A"][k]] != where:
                self.problem("/phase_diagram/point_index: cell (p=%g, f=%g, A=%g) holds point %d at "
                             "(p=%g, f=%g, A=%g)" % (tuple(where) + (k, cols["p"][k], cols["f"][k], cols["A"][k])))
                return
            if first is not None and jobs is not None and jobs.shape == index.shape and jobs[cell] != first[k]:
                self.problem("/phase_diagram/job_index: cell (p=%g, f=%g, A=%g) is %d, the first_job of its "
                             "point %d is %d" % (tuple(where) + (jobs[cell], k, first[k])))
                return

    def check_points(self, group, jobs, n):
        """/points: its datasets, equal lengths, and agreement with /jobs."""
        spec = self.layout["groups"]["/points"]
        found = self.check_datasets(group, "/points", spec)
        m = self.sizes.get("points")
        if m is None:
            return found
        for name, obj in group.items():
            if other_dimension_scale(obj, "point"):
                continue
            if isinstance(obj, h5py.Dataset) and obj.ndim == 1 and obj.shape[0] != m:
                self.problem("/points/%s: %d elements, /points/p has %d" % (name, obj.shape[0], m))
        if n is None or "point" not in jobs or "replica" not in jobs:
            return found
        point = np.asarray(jobs["point"][()]).astype(np.int64).reshape(-1)
        replica = np.asarray(jobs["replica"][()]).astype(np.int64).reshape(-1)
        if point.shape[0] != n or replica.shape[0] != n:
            return found
        if np.any((point < 0) | (point >= m)):
            self.problem("/jobs/point: rows outside 0..%d of /points" % (m - 1))
            return found
        if np.any(replica < 0):
            self.problem("/jobs/replica: negative values")
            return found
        per_point = np.bincount(point, minlength=m)
        if np.any(per_point == 0):
            self.problem("/points: %d point(s) with no job in /jobs (first row %d)"
                         % (int(np.sum(per_point == 0)), int(np.flatnonzero(per_point == 0)[0])))

        def first_bad(mask):
            return int(np.flatnonzero(mask)[0])

        def compare(name, want, what):
            if name not in found:
                return
            have = np.asarray(found[name][()]).reshape(-1)
            if have.shape != want.shape:
                return
            bad = have != want
            if np.issubdtype(have.dtype, np.floating):
                bad &= ~(np.isnan(have) & np.isnan(want))
            if np.any(bad):
                i = first_bad(bad)
                self.problem("/points/%s: row %d is %s, %s gives %s" % (name, i, have[i], what, want[i]))

        compare("n_replicas", per_point, "/jobs/point")
        for k in range(m):
            reps = np.sort(replica[point == k])
            if len(reps) and not np.array_equal(reps, np.arange(len(reps))):
                self.problem("/jobs/replica: point %d has replicas %s, expected 0..%d"
                             % (k, reps.tolist(), len(reps) - 1))
                break
        if "status" in jobs:
            status = np.asarray(jobs["status"][()]).astype(np.int64).reshape(-1)
            codes = self.layout["enums"]["status"]
            finished = np.bincount(point[status != codes["failed"]], minlength=m)
            drifting = np.bincount(point[status == codes["drifting"]], minlength=m)
            compare("n_finished", finished, "/jobs/status")
            compare("n_failed", per_point - finished, "/jobs/status")
            want = np.where(finished == 0, codes["failed"],
                            np.where(drifting > 0, codes["drifting"], codes["ok"]))
            compare("status", want, "/jobs/status of its replicas")
            compare("steady", ((finished > 0) & (drifting == 0)).astype(np.int64), "/jobs/status of its replicas")
            if "phase" in found:
                phase = np.asarray(found["phase"][()]).astype(np.int64).reshape(-1)
                none = self.layout["enums"]["phase"]["none"]
                bad = (finished == 0) != (phase == none)
                if np.any(bad):
                    i = first_bad(bad)
                    self.problem("/points/phase: row %d is %d with %d finished replica(s) (none exactly "
                                 "when no replica finished)" % (i, phase[i], finished[i]))
        if "first_job" in found:
            first = np.asarray(found["first_job"][()]).astype(np.int64).reshape(-1)
            if np.any((first < 0) | (first >= n)):
                self.problem("/points/first_job: rows outside 0..%d of /jobs" % (n - 1))
            else:
                bad = (point[first] != np.arange(m)) | (replica[first] != 0)
                if np.any(bad):
                    i = first_bad(bad)
                    self.problem("/points/first_job: row %d points at job %d, which is replica %d of point %d"
                                 % (i, first[i], replica[first[i]], point[first[i]]))
        for axis in ("p", "f", "A", "reference"):
            if axis in found and axis in jobs:
                want = np.asarray(found[axis][()]).reshape(-1)
                have = np.asarray(jobs[axis][()]).reshape(-1)
                if have.shape == (n,) and want.shape == (m,):
                    bad = (have != want[point]) & ~(np.isnan(have.astype(float)) & np.isnan(want[point].astype(float)))
                    if np.any(bad):
                        i = first_bad(bad)
                        self.problem("/jobs/%s: job %d has %s, its point %d has %s"
                                     % (axis, i, have[i], point[i], want[point[i]]))
        return found

    def check_summary(self, group, jobs, n):
        self.check_attributes(group, "/summary", self.layout["attributes"]["/summary"])
        if n is not None and "jobs" in group.attrs and int(group.attrs["jobs"]) != n:
            self.problem("/summary@jobs: %d, /jobs has %d" % (group.attrs["jobs"], n))
        m = self.sizes.get("points")
        if m is not None and "points" in group.attrs and int(group.attrs["points"]) != m:
            self.problem("/summary@points: %d, /points has %d" % (group.attrs["points"], m))
        if "status" in jobs:
            codes = self.layout["enums"]["status"]
            status = np.asarray(jobs["status"][()])
            counts = {name: int(np.sum(status == code)) for name, code in codes.items()}
            counts["finished"] = counts["ok"] + counts["drifting"]
            for name in ("finished", "failed", "drifting"):
                if name in group.attrs and int(group.attrs[name]) != counts[name]:
                    self.problem("/summary@%s: %d, /jobs/status has %d" % (name, group.attrs[name], counts[name]))


def validate(path, layout_path=DEFAULT_LAYOUT, predated=None, not_asked=None):
    """The list of problems of the file at `path` (empty when valid). When `predated` is a
    list, the features the file predates are appended to it; when `not_asked` is, the
    optional features its config did not ask for, as (feature, its config key)."""
    with open(layout_path) as f:
        layout = json.load(f)
    try:
        h5 = vr.open_h5(path)
    except vr.ResultsError as e:
        return ["%s (cannot open it as HDF5)" % e]
    with h5:
        v = Validator(h5, layout)
        v.run()
        if predated is not None:
            predated.extend(v.predated())
        if not_asked is not None:
            not_asked.extend((name, layout["features"][name].get("config", name)) for name in v.not_asked())
        return v.problems


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--layout", default=DEFAULT_LAYOUT, help="layout JSON (default: %(default)s)")
    args = parser.parse_args(argv)
    predated, not_asked = [], []
    problems = validate(args.file, args.layout, predated, not_asked)
    notes = []
    if predated:
        notes.append("written before %s: checked against the layout as it was then" % ", ".join(predated))
    if not_asked:
        notes.append("without %s: %s not asked for" % (", ".join(name for name, _ in not_asked),
                                                        ", ".join("`%s`" % key for _, key in not_asked)))
    older = " (%s)" % "; ".join(notes) if notes else ""
    if problems:
        print("%s: %d problem%s%s" % (args.file, len(problems), "" if len(problems) == 1 else "s", older))
        for p in problems:
            print("  " + p)
        return 1
    print("%s: valid vibroshear results file%s" % (args.file, older))
    return 0


if __name__ == "__main__":
    sys.exit(main())
