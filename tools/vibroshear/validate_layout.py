"""What vibroshear.validate checks object by object against the layout
(results_schema/results_layout.json): the features a file has or predates and the specs
that apply to it, each group's datasets (dtype, shape, units, enum and flag values) and
each object's attributes; the problems found are collected, not raised (LayoutChecks,
the base of vibroshear.validate_tables.Validator).
"""

import json

import h5py
import numpy as np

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


class LayoutChecks:
    """The checks of single objects against the layout; Validator (validate_tables) adds
    the file checked whole."""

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

    def config(self):
        try:
            return json.loads(as_text(self.h5.attrs["config"]))
        except (KeyError, ValueError, TypeError):
            return None
