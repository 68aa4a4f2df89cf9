#!/usr/bin/env python3
"""same_results.py A.h5 B.h5: exit 0 when two results files hold the same /jobs, /points and
/phase_diagram datasets (bit for bit, NaN equal to NaN), wall times apart; else names the
datasets that differ. Used by tools/slurm/local_cluster.sh."""
import sys

import h5py
import numpy as np


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        for group in ("jobs", "points", "phase_diagram"):
            def visit(name, obj, group=group):
                if isinstance(obj, h5py.Dataset) and not name.endswith("wall_time"):
                    out[f"/{group}/{name}"] = obj[()]
            f[group].visititems(visit)
    return out


def same(x, y):
    x, y = np.asarray(x), np.asarray(y)
    if x.shape != y.shape or x.dtype != y.dtype:
        return False
    if x.dtype.kind == "f":
        return np.array_equal(x.view(np.uint8), y.view(np.uint8)) or np.array_equal(x, y, equal_nan=True)
    return np.array_equal(x, y)


a, b = datasets(sys.argv[1]), datasets(sys.argv[2])
differ = sorted(k for k in a.keys() | b.keys() if k not in a or k not in b or not same(a[k], b[k]))
if differ:
    print(f"{sys.argv[2]} differs from {sys.argv[1]} in {len(differ)} datasets: {', '.join(differ[:10])}")
    sys.exit(1)
print(f"{len(a)} datasets equal")
