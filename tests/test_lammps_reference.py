#!/usr/bin/python3
"""tools/lammps/reference.sh: a short LAMMPS run of the study's scene prints one JSON
line, and SERIES_DIR keeps its window's series, the rows its samples counted; the
vibration's phase runs on from the transient into the window; a dilated start; bad
arguments are refused by name. Skipped when LAMMPS (lmp) is not installed."""
import json
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(os.path.dirname(HERE), "tools", "lammps", "reference.sh")


def run(args, env=None):
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.run(["bash", SCRIPT, *args], capture_output=True, text=True, env=e, timeout=300)


@unittest.skipIf(shutil.which("lmp") is None, "LAMMPS (lmp) is not installed")
class ReferenceRun(unittest.TestCase):
    def test_series_kept_with_the_samples(self):
        with tempfile.TemporaryDirectory() as d:
            series = os.path.join(d, "series")  # created by the script
            r = run(["10", "1", "1", "1", "0.5", "3"], {"LAW": "spec", "MUP": "0.5", "SERIES_DIR": series})
            self.assertEqual(r.returncode, 0, r.stderr)
            line = json.loads(r.stdout.strip().splitlines()[-1])
            self.assertEqual((line["law"], line["friction"], line["p"], line["f"], line["seed"]), ("spec", 0.5, 10.0, 1.0, 3))
            path = os.path.join(series, "lammps_spec_mup0.5_p10_f1_A1_seed3.txt")
            data = np.loadtxt(path)
            self.assertEqual(len(data), line["samples"])
            self.assertAlmostEqual(data[:, 1].mean(), line["H"], places=9)  # the same window's H
            self.assertAlmostEqual(data[:, 2].mean(), line["mu"], places=9)

    def test_the_vibration_runs_on_into_the_window(self):
        # A quarter-period transient at f = 0.5: the window starts with the plane at its
        # top, +A (a reset of fix move's phase would put it back at the middle), and the
        # series' fourth column, the plane's height, swings by A over the window.
        with tempfile.TemporaryDirectory() as d:
            series = os.path.join(d, "series")
            r = run(["1", "0.5", "1", "0.5", "2", "1"], {"SERIES_DIR": series})
            self.assertEqual(r.returncode, 0, r.stderr)
            data = np.loadtxt(os.path.join(series, "lammps_study_mup0_p1_f0.5_A1_seed1.txt"))
            z = data[:, 3]
            middle, amplitude = (z.max() + z.min()) / 2, (z.max() - z.min()) / 2
            self.assertAlmostEqual(amplitude, 1.0, delta=0.01)
            self.assertGreater((z[0] - middle) / amplitude, 0.95)
            self.assertGreater(data[0, 0], 0)  # steps count from the transient's start

    def test_time_step_fraction(self):
        # DTFRAC=100 halves the step: twice the steps over the same window, the JSON line
        # says so, and the series' name carries it.
        with tempfile.TemporaryDirectory() as d:
            series = os.path.join(d, "series")
            runs = {}
            for dtfrac in ("50", "100"):
                r = run(["10", "0", "1", "0.2", "0.2", "2"], {"DTFRAC": dtfrac, "SERIES_DIR": series})
                self.assertEqual(r.returncode, 0, r.stderr)
                runs[dtfrac] = json.loads(r.stdout.strip().splitlines()[-1])
            self.assertEqual((runs["50"]["dtfrac"], runs["100"]["dtfrac"]), (50, 100))
            self.assertEqual(runs["100"]["samples"], 2 * runs["50"]["samples"])
            self.assertEqual(sorted(os.listdir(series)), ["lammps_study_mup0_p10_f0_A1_dt100_seed2.txt",
                                                          "lammps_study_mup0_p10_f0_A1_seed2.txt"])

    def test_dilated_start(self):
        # START=dilated, H0=60: the spheres start hot between walls 60 d apart. Their
        # pressure, about n m <v^2> = 5 p at p = 1, f = A = 1, pushes the shearing plane up,
        # where at rest it falls under the load; the line and the series' name say so.
        with tempfile.TemporaryDirectory() as d:
            series = os.path.join(d, "series")
            lines = {}
            for start in ("dense", "dilated"):
                r = run(["1", "1", "1", "0", "0.5", "3"], {"START": start, "H0": "60", "SERIES_DIR": series})
                self.assertEqual(r.returncode, 0, r.stderr)
                lines[start] = json.loads(r.stdout.strip().splitlines()[-1])
                self.assertEqual((lines[start]["start"], lines[start]["H0"]), (start, 60.0))
            self.assertGreater(lines["dilated"]["H"], lines["dense"]["H"] + 0.1)
            self.assertLess(lines["dense"]["H"], 60.0)
            self.assertEqual(sorted(os.listdir(series)), ["lammps_study_mup0_p1_f1_A1_H060_seed3.txt",
                                                          "lammps_study_mup0_p1_f1_A1_dilated_H060_seed3.txt"])

    def test_without_series_dir_nothing_is_kept(self):
        with tempfile.TemporaryDirectory() as d:
            r = subprocess.run(["bash", SCRIPT, "1", "0", "1", "0.2", "0.2", "1"], capture_output=True, text=True, cwd=d,
                               timeout=300, env={k: v for k, v in os.environ.items() if k != "SERIES_DIR"})
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual(os.listdir(d), [])


class ReferenceArguments(unittest.TestCase):
    def test_bad_seed_named(self):
        r = run(["1", "0", "1", "1", "1", "zero"])
        self.assertEqual(r.returncode, 2)
        self.assertIn("seed must be a positive integer, got 'zero'", r.stderr)

    def test_bad_time_step_fraction_named(self):
        for bad in ("5", "fifty", "0.5"):
            r = run(["1", "0", "1", "1", "1", "1"], {"DTFRAC": bad})
            self.assertEqual(r.returncode, 2)
            self.assertIn(f"DTFRAC must be an integer of at least 10 (dt = t_c / DTFRAC), got '{bad}'", r.stderr)

    def test_bad_start_and_height_named(self):
        r = run(["1", "0", "1", "1", "1", "1"], {"START": "hot"})
        self.assertEqual(r.returncode, 2)
        self.assertIn("START must be dense or dilated, got 'hot'", r.stderr)
        for bad in ("5", "tall", "-30"):
            r = run(["1", "0", "1", "1", "1", "1"], {"H0": bad})
            self.assertEqual(r.returncode, 2)
            self.assertIn(f"H0 must be a number of at least 20 (d, the walls' distance at the placement), got '{bad}'",
                          r.stderr)

    def test_friction_needs_the_spec_law(self):
        r = run(["1", "0", "1", "1", "1", "1"], {"LAW": "study", "MUP": "0.5"})
        self.assertEqual(r.returncode, 2)
        self.assertIn("MUP > 0 needs LAW=spec", r.stderr)

    def test_series_dir_that_cannot_be_made(self):
        with tempfile.NamedTemporaryFile() as f:  # a file where the directory would go
            r = run(["1", "0", "1", "1", "1", "1"], {"SERIES_DIR": os.path.join(f.name, "x")})
            self.assertEqual(r.returncode, 2)
            self.assertIn("SERIES_DIR", r.stderr)
            self.assertIn("cannot be created", r.stderr)


if __name__ == "__main__":
    unittest.main()
