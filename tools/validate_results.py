#!/usr/bin/python3
"""Validates a vibroshear results file against results_schema/results_layout.json.

Checks that every required group, dataset and attribute is present with its dtype,
shape and units; that the one-element-per-job datasets of /jobs have equal lengths;
that each time series group is consistent and present exactly when the config asks
for time series; that enum and flag values are valid; that the phase diagram's
dimension scales are attached; that the summary counts agree with /jobs.

Usage: validate_results.py FILE.h5 [--layout results_layout.json]
Exit 0 when the file is valid; 1 with the list of problems otherwise; 2 on bad usage.
"""

import argparse
import json
import os
import sys

import h5py
import numpy as np

DEFAULT_LAYOUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir,
                              "results_schema", "results_layout.json")
SERIES = "/jobs/series/<id_hex>"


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


class Validator:
    def __init__(self, h5, layout):
        self.h5 = h5
        self.layout = layout
        self.problems = []
        self.sizes = {}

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
        for spec in specs:
            name = spec["name"]
            if name not in obj.attrs:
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
        for d in spec["datasets"]:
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
        for path in groups:
            if path != SERIES and path not in self.h5:
                self.problem("missing group %s" % path)
        if "/jobs" not in self.h5:
            return
        jobs_group = self.h5["/jobs"]
        jobs = self.check_datasets(jobs_group, "/jobs", groups["/jobs"])
        n = self.sizes.get("jobs")
        for name, obj in jobs_group.items():  # every one-per-job dataset, required or extra
            if isinstance(obj, h5py.Dataset) and obj.ndim == 1 and n is not None and obj.shape[0] != n:
                self.problem("/jobs/%s: %d elements, /jobs/id has %d" % (name, obj.shape[0], n))
        if "H_histogram" in jobs:
            hist = jobs["H_histogram"]
            if hist.ndim == 2 and "bins" in hist.attrs and int(hist.attrs["bins"]) != hist.shape[1]:
                self.problem("/jobs/H_histogram: attribute bins %d, %d columns" % (hist.attrs["bins"], hist.shape[1]))
            if hist.size and np.min(hist[()]) < 0:
                self.problem("/jobs/H_histogram: negative counts")
        self.check_series(jobs_group, jobs, n)
        if "/phase_diagram" in self.h5:
            self.check_phase_diagram(self.h5["/phase_diagram"], n)
        if "/summary" in self.h5:
            self.check_summary(self.h5["/summary"], jobs, n)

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
        for name in ("job_index", "reference_index"):
            if name in found and n is not None and found[name].size:
                v = found[name][()]
                if np.any((v < -1) | (v >= n)):
                    self.problem("/phase_diagram/%s: rows outside -1..%d" % (name, n - 1))

    def check_summary(self, group, jobs, n):
        self.check_attributes(group, "/summary", self.layout["attributes"]["/summary"])
        if n is not None and "jobs" in group.attrs and int(group.attrs["jobs"]) != n:
            self.problem("/summary@jobs: %d, /jobs has %d" % (group.attrs["jobs"], n))
        if "status" in jobs:
            codes = self.layout["enums"]["status"]
            status = np.asarray(jobs["status"][()])
            counts = {name: int(np.sum(status == code)) for name, code in codes.items()}
            counts["finished"] = counts["ok"] + counts["drifting"]
            for name in ("finished", "failed", "drifting"):
                if name in group.attrs and int(group.attrs[name]) != counts[name]:
                    self.problem("/summary@%s: %d, /jobs/status has %d" % (name, group.attrs[name], counts[name]))


def validate(path, layout_path=DEFAULT_LAYOUT):
    """The list of problems of the file at `path` (empty when valid)."""
    with open(layout_path) as f:
        layout = json.load(f)
    try:
        h5 = h5py.File(path, "r")
    except OSError as e:
        return ["%s: cannot open as HDF5 (%s)" % (path, e)]
    with h5:
        v = Validator(h5, layout)
        v.run()
        return v.problems


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--layout", default=DEFAULT_LAYOUT, help="layout JSON (default: %(default)s)")
    args = parser.parse_args(argv)
    problems = validate(args.file, args.layout)
    if problems:
        print("%s: %d problem%s" % (args.file, len(problems), "" if len(problems) == 1 else "s"))
        for p in problems:
            print("  " + p)
        return 1
    print("%s: valid vibroshear results file" % args.file)
    return 0


if __name__ == "__main__":
    sys.exit(main())
