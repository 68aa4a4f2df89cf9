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

from . import results as vr  # the one place results files are opened
# The checks: of single objects against the layout (validate_layout), and of the file
# whole (validate_tables); names of this module too.
from .validate_layout import (SERIES, LayoutChecks, as_text, config_has, dtype_problem,  # noqa: F401
                              other_dimension_scale)
from .validate_tables import Validator

# The layout (results_schema/results_layout.json), shipped inside the package: in the
# checkout tools/vibroshear/results_layout.json is a link to it, an installed package
# holds a copy.
DEFAULT_LAYOUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results_layout.json")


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
