"""The results file checked whole by vibroshear.validate (Validator.run): every group the
layout requires; /jobs, /points, the time series, /phase_diagram, /summary and
/boundaries against the layout and against each other (equal lengths, each point's
replicas, counts and first_job, the grid's cells, the summary's counts).
"""

import h5py
import numpy as np

from .validate_layout import SERIES, LayoutChecks, as_text, other_dimension_scale


class Validator(LayoutChecks):
    """The checks of a file (run), on an open h5py.File and the parsed layout; the
    problems found are in `problems`."""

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
            bad = sorted(statuses - {"bracketed", "zone", "capped", "none", "open"})
            if bad:
                self.problem("/boundaries/status: %s not one of bracketed, zone, capped, none, open" % ", ".join(bad))
        if "u_low" in found and "u_high" in found:
            lo, hi = np.asarray(found["u_low"][()], float), np.asarray(found["u_high"][()], float)
            both = np.isfinite(lo) & np.isfinite(hi)
            if np.any(lo[both] > hi[both]):
                self.problem("/boundaries: u_low above u_high in %d rows" % int(np.sum(lo[both] > hi[both])))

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
            self.problem("/jobs/series: no group for %d job%s (first %s)" % (len(missing), "" if len(missing) == 1 else "s", missing[0]))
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
