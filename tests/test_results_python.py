"""Python-side checks of a results file written by tests/make_sample_results:
vibroshear.validate accepts it (and a copy turned into a file written before
replicas and /points existed) and rejects broken copies, and xarray (engine h5netcdf)
opens /phase_diagram as a grid labelled by p, f, A.

Usage: test_results_python.py SAMPLE.h5 SAMPLE_NO_SERIES.h5 [unittest arguments, e.g. XarrayTests]
"""

import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
VALIDATOR = "vibroshear.validate"
SAMPLE = None
SAMPLE_NO_SERIES = None


def run_validator(path):
    r = subprocess.run([sys.executable, "-m", VALIDATOR, path], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


def has_points(path):
    with h5py.File(path, "r") as h5:
        return "points" in h5


OLD_PHASE = {"no_weakening": 0, "weakening": 1, "superlubric": 2}


def to_layout_before_replicas(h5):
    """Turns a file with /points into one as the sweep wrote it before replicas existed:
    no /points, no /jobs replica/point/seed/mu_run_err (nor production_stop, of the
    same time), the three-member phase enum, the earlier /phase_diagram and /summary."""
    import json

    h5.pop("points", None)
    jobs = h5["jobs"]
    for name in ("replica", "point", "seed", "mu_run_err", "production_stop"):
        jobs.pop(name, None)
    dt = h5py.enum_dtype(OLD_PHASE, basetype="i1")
    for name in ("phase", "phase_predicted"):
        values = np.asarray(jobs[name][()]).astype(np.int8)
        values[(values < 0) | (values > 2)] = 0  # the placeholder of a failed job
        attrs = dict(jobs[name].attrs)
        del jobs[name]
        ds = jobs.create_dataset(name, data=values, dtype=dt)
        ds.attrs.update(attrs)
    config = json.loads(h5.attrs["config"])
    for key in ("replicas", "target_error", "max_production"):
        config.get("run", {}).pop(key, None)
    h5.attrs["config"] = json.dumps(config)
    pd = h5["phase_diagram"]
    for name in ("mu_spread", "H_mean", "sigma_H_over_H", "phase_predicted", "steady", "n_replicas",
                 "point_index", "reference_point"):
        pd.pop(name, None)
    phase = pd["phase"][()]
    phase[phase == 3] = 0
    pd["phase"][...] = phase
    pd["phase"].attrs["flag_values"] = np.array([0, 1, 2], dtype=np.int8)
    pd["phase"].attrs["flag_meanings"] = "no_weakening weakening superlubric"
    for name in ("points", "replicas", "phase_undetermined"):
        if name in h5["summary"].attrs:
            del h5["summary"].attrs[name]


class ValidateTests(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="vibroshear_validate_")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def broken(self, edit, source=None):
        """A copy of the sample changed by edit(h5file); returns the validator's (code, output)."""
        path = os.path.join(self.dir, "broken.h5")
        shutil.copy(source or SAMPLE, path)
        with h5py.File(path, "r+") as h5:
            edit(h5)
        return run_validator(path)

    def assert_rejected(self, edit, *words, source=None):
        code, out = self.broken(edit, source)
        self.assertNotEqual(code, 0, out)
        for w in words:
            self.assertIn(w, out)

    def test_sample_files_are_valid(self):
        for path in (SAMPLE, SAMPLE_NO_SERIES):
            code, out = run_validator(path)
            self.assertEqual(code, 0, out)

    def test_energy_account_off_is_not_called_predating(self):
        """A file whose config did not ask for the energy account (an option) lacks it; the
        validator says so, not that the file predates it."""
        with h5py.File(SAMPLE, "r") as h5:
            has_energy = "energy_in" in h5["jobs"]
        if has_energy:
            self.skipTest("the sample file has the energy account")
        code, out = run_validator(SAMPLE)
        self.assertEqual(code, 0, out)
        self.assertIn("without energy_account: `output.energy` not asked for", out)
        self.assertNotRegex(out, r"written before [^;)]*energy_account")

    def test_file_before_replicas_is_valid(self):
        code, out = self.broken(to_layout_before_replicas)
        self.assertEqual(code, 0, out)
        self.assertIn("written before", out)
        self.assertIn("replicas", out)

    def require_points(self):
        if not has_points(SAMPLE):
            self.skipTest("the sample file has no /points")

    def test_sample_has_the_replicas_layout(self):
        self.require_points()
        code, out = run_validator(SAMPLE)
        self.assertEqual(code, 0, out)
        self.assertNotIn("replicas", out)  # checked as a file with replicas, not an older one

    def test_missing_points_dataset(self):
        self.require_points()
        self.assert_rejected(lambda h5: h5.__delitem__("/points/mu_err"), "missing dataset /points/mu_err")
        self.assert_rejected(lambda h5: h5.__delitem__("/points/n_replicas"), "missing dataset /points/n_replicas")

    def test_missing_points_group(self):
        self.require_points()
        self.assert_rejected(lambda h5: h5.__delitem__("/points"), "missing group /points")

    def test_missing_replica_column(self):
        self.require_points()
        self.assert_rejected(lambda h5: h5.__delitem__("/jobs/replica"), "missing dataset /jobs/replica")

    def test_points_disagree_with_jobs(self):
        self.require_points()

        def edit(h5):
            n_finished = h5["/points/n_finished"][()]
            n_finished[0] += 1
            h5["/points/n_finished"][...] = n_finished
            first = h5["/points/first_job"][()]
            first[1] = first[0]
            h5["/points/first_job"][...] = first
            h5["/summary"].attrs["points"] = 99
        self.assert_rejected(edit, "/points/n_finished: row 0", "/points/first_job: row 1",
                             "/summary@points: 99")

    def test_job_of_no_point(self):
        self.require_points()

        def edit(h5):
            point = h5["/jobs/point"][()]
            point[0] = len(h5["/points/p"])
            h5["/jobs/point"][...] = point
        self.assert_rejected(edit, "/jobs/point: rows outside")

    def test_undetermined_phase_is_valid(self):
        self.require_points()

        def edit(h5):
            finished = np.flatnonzero(h5["/points/n_finished"][()] > 0)
            phase = h5["/points/phase"][()]
            phase[finished[-1]] = 3
            h5["/points/phase"][...] = phase
        code, out = self.broken(edit)
        self.assertEqual(code, 0, out)

    def test_phase_none_only_without_finished_replica(self):
        self.require_points()

        def edit(h5):
            finished = np.flatnonzero(h5["/points/n_finished"][()] > 0)
            phase = h5["/points/phase"][()]
            phase[finished[0]] = -1
            h5["/points/phase"][...] = phase
        self.assert_rejected(edit, "/points/phase: row", "none exactly when no replica finished")

    def test_phase_diagram_cell_of_another_point(self):
        self.require_points()

        def edit(h5):
            index = h5["/phase_diagram/point_index"][()]
            cells = list(zip(*np.nonzero(index >= 0)))
            a, b = cells[0], cells[1]
            index[a], index[b] = index[b], index[a]
            h5["/phase_diagram/point_index"][...] = index
        self.assert_rejected(edit, "/phase_diagram/point_index: cell")

    def test_missing_dataset(self):
        self.assert_rejected(lambda h5: h5.__delitem__("/jobs/mu_err"), "missing dataset /jobs/mu_err")

    def test_unequal_lengths(self):
        def edit(h5):
            del h5["/jobs/H_mean"]
            h5["/jobs/H_mean"] = np.zeros(3)
            h5["/jobs/H_mean"].attrs["units"] = "d"
            h5["/jobs/H_mean"].attrs["description"] = "x"
        self.assert_rejected(edit, "/jobs/H_mean")

    def test_extra_dataset_of_other_length(self):
        self.assert_rejected(lambda h5: h5["/jobs"].create_dataset("extra", data=np.zeros(2)), "/jobs/extra")

    def test_invalid_enum_value(self):
        def edit(h5):
            dt = h5py.enum_dtype({"ok": 0, "drifting": 1, "failed": 2}, basetype="i1")
            values = h5["/jobs/status"][()]
            values[0] = 5
            attrs = dict(h5["/jobs/status"].attrs)
            del h5["/jobs/status"]
            ds = h5["/jobs"].create_dataset("status", data=values, dtype=dt)
            ds.attrs.update(attrs)
        self.assert_rejected(edit, "/jobs/status", "[5]")

    def test_wrong_dtype_and_units(self):
        def edit(h5):
            h5["/jobs/steps"].attrs["units"] = "s"
            del h5["/jobs/p"]
            h5["/jobs/p"] = np.arange(7, dtype=np.int32)
            h5["/jobs/p"].attrs["units"] = "rho_p V^2"
            h5["/jobs/p"].attrs["description"] = "x"
        self.assert_rejected(edit, "/jobs/steps: units", "/jobs/p: dtype int32")

    def test_root_attributes(self):
        def edit(h5):
            h5.attrs["program"] = "other"
            h5.attrs["config"] = "{not json"
            del h5.attrs["git_commit"]
        self.assert_rejected(edit, "/@program", "/@config: not valid JSON", "missing attribute git_commit")

    def test_series_missing_or_inconsistent(self):
        def edit(h5):
            groups = sorted(h5["/jobs/series"].keys())
            del h5["/jobs/series"][groups[0]]
            g = h5["/jobs/series"][groups[1]]
            data, attrs = g["H"][()], dict(g["H"].attrs)
            del g["H"]
            g["H"] = data[:-1]
            g["H"].attrs.update(attrs)
            h5["/jobs/series"][groups[2]].attrs["job_index"] = 99
        self.assert_rejected(edit, "/jobs/series: no group for 1 job ", "/H: dimension samples", "job_index: 99")

    def test_series_present_although_not_asked(self):
        self.assert_rejected(lambda h5: h5["/jobs"].create_group("series"), "output.time_series is false",
                             source=SAMPLE_NO_SERIES)

    def test_phase_diagram_and_summary(self):
        def edit(h5):
            h5["/summary"].attrs["failed"] = 3
            mu = h5["/phase_diagram/mu"]
            mu.dims[0].detach_scale(h5["/phase_diagram/p"])
            h5["/phase_diagram/phase"][0, 0, 0] = 7
        self.assert_rejected(edit, "/summary@failed: 3", "scale p not attached to dimension 0",
                             "/phase_diagram/phase: values [7]")

    def test_not_hdf5(self):
        path = os.path.join(self.dir, "text.h5")
        with open(path, "w") as f:
            f.write("not hdf5\n")
        code, out = run_validator(path)
        self.assertNotEqual(code, 0)
        self.assertIn("text.h5", out)


class XarrayTests(unittest.TestCase):
    def test_phase_diagram_is_a_labelled_grid(self):
        import xarray as xr
        with h5py.File(SAMPLE, "r") as h5:
            # The grid holds the state points (/points); a file before replicas: the jobs.
            table = "/points" if "points" in h5 else "/jobs"
            jobs = {k: h5[table][k][()] for k in ("p", "f", "A", "mu", "mu_over_mu0", "status", "phase")}
        with xr.open_dataset(SAMPLE, engine="h5netcdf", group="phase_diagram") as ds:
            self.assertEqual(ds["mu"].dims, ("p", "f", "A"))
            self.assertEqual(ds["phase"].dims, ("p", "f", "A"))
            self.assertEqual(ds["mu0"].dims, ("p",))
            for axis in ("p", "f", "A"):
                self.assertIn(axis, ds.coords)
            np.testing.assert_array_equal(ds["p"].values, np.unique(jobs["p"]))
            vibrated = jobs["f"] > 0
            np.testing.assert_array_equal(ds["f"].values, np.unique(jobs["f"][vibrated]))
            np.testing.assert_array_equal(ds["A"].values, np.unique(jobs["A"][vibrated]))
            finished = 0
            for i in np.flatnonzero(vibrated & (jobs["status"] != 2)):
                cell = ds.sel(p=jobs["p"][i], f=jobs["f"][i], A=jobs["A"][i])
                self.assertEqual(float(cell["mu"]), jobs["mu"][i])
                self.assertEqual(float(cell["mu_over_mu0"]), jobs["mu_over_mu0"][i])
                self.assertEqual(int(cell["phase"]), int(jobs["phase"][i]))
                finished += 1
            self.assertGreater(finished, 0)
            self.assertEqual(int(np.isnan(ds["mu"].values).sum()), ds["mu"].size - finished)
            self.assertEqual(ds["mu"].attrs["units"], "1")

    def test_tables_and_series_open_in_one_call(self):
        # /jobs and /points are tables over a dimension scale (job, point); each series
        # has t as its dimension scale, so xarray labels it by time.
        import xarray as xr
        with h5py.File(SAMPLE, "r") as h5:
            n_jobs = len(h5["jobs/p"])
            n_points = len(h5["points/p"])
            first = h5["jobs/id_hex"][0].decode()
            t = h5["jobs/series/" + first + "/t"][()]
        with xr.open_dataset(SAMPLE, engine="h5netcdf", group="jobs") as jobs:
            self.assertEqual(jobs["mu"].dims, ("job",))
            self.assertEqual(jobs.sizes["job"], n_jobs)
            self.assertEqual(jobs["H_histogram"].dims[0], "job")
            frame = jobs[["p", "f", "A", "mu", "replica", "point"]].to_dataframe()
            self.assertEqual(len(frame), n_jobs)
        with xr.open_dataset(SAMPLE, engine="h5netcdf", group="points") as points:
            self.assertEqual(points["mu_err"].dims, ("point",))
            self.assertEqual(points.sizes["point"], n_points)
        with xr.open_dataset(SAMPLE, engine="h5netcdf", group="jobs/series/" + first) as series:
            self.assertEqual(series["mu"].dims, ("t",))
            np.testing.assert_array_equal(series["t"].values, t)

    def test_grid_values_selected_without_float_equality(self):
        # The package's view of the grid: float coordinates p, f, A as in the file, their
        # integer positions alongside, and select() matching within a relative tolerance.
        import vibroshear
        res = vibroshear.load(SAMPLE)
        grid = res.to_xarray("phase_diagram")
        self.assertEqual(grid["mu"].dims, ("p", "f", "A"))
        for axis in ("p", "f", "A"):
            np.testing.assert_array_equal(grid[axis + "_index"].values, np.arange(grid.sizes[axis]))
        pts = res.points
        cells = 0
        for i in np.flatnonzero((pts["f"] > 0) & (pts["n_finished"] > 0)):
            # a value as a user types it: not the file's float bit for bit
            asked = {k: float(pts[k][i]) * (1 + 1e-9) for k in ("p", "f", "A")}
            with self.assertRaises(KeyError):
                grid["mu"].sel(**asked)
            cell = vibroshear.select(grid["mu"], **asked)
            self.assertEqual(float(cell), pts["mu"][i])
            self.assertEqual(float(grid["mu"].sel(**asked, method="nearest")), pts["mu"][i])
            k = {a: int(cell[a + "_index"]) for a in ("p", "f", "A")}
            self.assertEqual(float(grid["mu"].isel(p=k["p"], f=k["f"], A=k["A"])), pts["mu"][i])
            cells += 1
        self.assertGreater(cells, 0)
        f = grid["f"].values
        off = float(f[-1]) * 1.5
        with self.assertRaises(KeyError) as cm:
            vibroshear.select(grid, f=off)
        self.assertIn("f=%r is not on the grid within rtol=1e-05" % off, str(cm.exception))
        # a value as "%g" prints it is on the grid; a wider rtol is the caller's choice
        for value in f:
            self.assertEqual(float(vibroshear.select(grid, f=float("%g" % value))["f"]), value)
        near = float(f[0]) * 1.001
        with self.assertRaises(KeyError):
            vibroshear.select(grid, f=near)
        self.assertEqual(float(vibroshear.select(grid, f=near, rtol=0.01)["f"]), f[0])
        with self.assertRaises(ValueError) as cm:
            vibroshear.select(grid, q=1)
        self.assertIn("q is not a coordinate", str(cm.exception))
        with self.assertRaises(ValueError) as cm:
            vibroshear.select(grid, f="fast")
        self.assertIn("f='fast' is not a number", str(cm.exception))

    def test_tables_have_strings_as_str(self):
        import vibroshear
        import xarray as xr
        res = vibroshear.load(SAMPLE)
        jobs = res.to_xarray("jobs")
        self.assertEqual(jobs["mu"].dims, ("job",))
        first = jobs["id_hex"].values[0]
        self.assertIsInstance(first, str)
        self.assertEqual(len(first), 16)
        with h5py.File(SAMPLE, "r") as h5:
            self.assertEqual(first, h5["jobs/id_hex"][0].decode())
            self.assertIn(first, h5["jobs/series"])
        self.assertIsInstance(jobs["status_reason"].values[0], str)
        self.assertTrue(set(jobs["phase"].values) <= set(vibroshear.PHASE_CODES))
        np.testing.assert_array_equal(jobs["phase_code"].values, res.jobs.codes["phase"])
        points = res.to_xarray("points")
        self.assertEqual(points.sizes["point"], res.points.n)
        np.testing.assert_array_equal(points["mu"].values, res.points["mu"])
        # xarray's own reading keeps the file's fixed-length bytes: the reason for to_xarray
        with xr.open_dataset(SAMPLE, engine="h5netcdf", group="jobs") as raw:
            self.assertIsInstance(raw["id_hex"].values[0], bytes)
        with self.assertRaises(ValueError) as cm:
            res.to_xarray("grid")
        self.assertIn("'grid'", str(cm.exception))
        # a joined Results: its tables, but no grid of its own
        joined = vibroshear.combine([res, vibroshear.load(SAMPLE)])
        self.assertEqual(joined.to_xarray("points").sizes["point"], res.points.n)
        with self.assertRaises(vibroshear.ResultsError) as cm:
            joined.to_xarray("phase_diagram")
        self.assertIn("joined files have no /phase_diagram", str(cm.exception))


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    SAMPLE, SAMPLE_NO_SERIES = sys.argv[1], sys.argv[2]
    unittest.main(argv=[sys.argv[0]] + sys.argv[3:])
