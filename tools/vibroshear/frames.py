"""A results file's tables as pandas and xarray objects (Results.to_pandas and
Results.to_xarray of vibroshear.results call to_pandas and to_xarray here), and select:
the cells of an xarray grid at given values, without comparing floats for equality.
pandas and xarray are imported when first asked for.
"""

import numpy as np

from .tables import ResultsError, _text


def to_pandas(res, table="points"):
    """/points or /jobs of `res` as a pandas DataFrame (the 1-D columns; enums as names)."""
    try:
        import pandas as pd
    except ImportError:
        raise ResultsError("to_pandas needs pandas, which is not installed")
    source = {"points": res.points, "jobs": res.jobs}.get(table)
    if source is None:
        raise ValueError("table is 'points' or 'jobs', not %r" % (table,))
    return pd.DataFrame({k: v for k, v in source.items() if np.ndim(v) == 1})


def to_xarray(res, table="phase_diagram"):
    """/phase_diagram, /points or /jobs of `res` as an xarray Dataset, laid out as
    Results.to_xarray says; xarray must be installed."""
    try:
        import xarray as xr
    except ImportError:
        raise ResultsError("to_xarray needs xarray, which is not installed "
                           "(Debian: apt-get install python3-xarray)")
    if table == "phase_diagram":
        pd = res.phase_diagram
        if not pd and res._parts:
            raise ResultsError("%s: joined files have no /phase_diagram of their own (each file's "
                               "is load(path).to_xarray())" % res.path)
        if not pd:
            raise ResultsError("%s: group /phase_diagram is missing" % res.path)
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
            data[name] = xr.Variable(dims, value, attrs=res._phase_diagram_attrs.get(name, {}))
        coords = {}
        for a in axes:
            coords[a] = xr.Variable((a,), np.asarray(pd[a], dtype=float),
                                    attrs=res._phase_diagram_attrs.get(a, {}))
            coords[a + "_index"] = xr.Variable((a,), np.arange(len(pd[a]), dtype=np.int64))
        return xr.Dataset(data, coords=coords, attrs={"source": res.path})
    source = {"points": (res.points, "point"), "jobs": (res.jobs, "job")}.get(table)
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
                      attrs={"source": res.path})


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
