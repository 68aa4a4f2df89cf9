"""The package installed as a user installs it (docs/python.md): a fresh venv that sees
Debian's numpy, h5py and matplotlib (--system-site-packages), `pip install
--no-build-isolation` of tools/ offline (--no-index), then, from outside the checkout and
without PYTHONPATH, `import vibroshear` from the venv, vibroshear.load on a small results
file, and the console commands vibroshear-validate and vibroshear-plot.

    /usr/bin/python3 tests/test_package_install.py RESULTS.h5 WORKDIR

WORKDIR (in the build tree under ctest) holds the venv and a copy of tools/ to build from,
so that the checkout is left as it was (pip builds in the source folder)."""

import os
import shutil
import subprocess
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

def console_commands():
    """The console commands tools/pyproject.toml declares ([project.scripts])."""
    import tomllib

    with open(os.path.join(ROOT, "tools", "pyproject.toml"), "rb") as fh:
        return sorted(tomllib.load(fh)["project"]["scripts"])


COMMANDS = console_commands()


def run(cmd, **kw):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env, **kw)


class PackageInstallTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(WORK, ignore_errors=True)
        os.makedirs(WORK)
        cls.venv = os.path.join(WORK, "venv")
        source = os.path.join(WORK, "tools")
        # the package's files only (the layout link copied as the file it points to)
        shutil.copytree(os.path.join(ROOT, "tools"), source, symlinks=False,
                        ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info", "lammps", "slurm"))
        made = run([sys.executable, "-m", "venv", "--system-site-packages", cls.venv])
        if made.returncode != 0:
            raise AssertionError("venv failed (Debian: python3-venv, tools/setup.sh):\n" + made.stdout + made.stderr)
        cls.python = os.path.join(cls.venv, "bin", "python")
        cls.install = run([cls.python, "-m", "pip", "install", "--no-index", "--no-build-isolation", source])
        cls.outside = os.path.join(WORK, "elsewhere")
        os.makedirs(cls.outside)

    def test_pip_install_offline(self):
        self.assertEqual(self.install.returncode, 0, self.install.stdout + self.install.stderr)
        self.assertIn("Successfully installed vibroshear", self.install.stdout)

    def test_import_and_load_from_the_venv(self):
        self.assertEqual(self.install.returncode, 0, self.install.stderr)
        code = ("import os, vibroshear; res = vibroshear.load(%r); "
                "print(os.path.dirname(vibroshear.__file__)); print(res.points.n, res.jobs.n); "
                "print(sorted(set(res.points['phase'])))" % RESULTS)
        proc = run([self.python, "-c", code], cwd=self.outside)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        where, counts, phases = proc.stdout.splitlines()
        self.assertTrue(where.startswith(os.path.realpath(self.venv)) or where.startswith(self.venv), where)
        n_points, n_jobs = map(int, counts.split())
        self.assertGreater(n_points, 0)
        self.assertGreaterEqual(n_jobs, n_points)
        self.assertTrue(set(eval(phases)) <= {"none", "no_weakening", "weakening", "superlubric", "undetermined"})

    def test_console_commands(self):
        self.assertEqual(self.install.returncode, 0, self.install.stderr)
        bindir = os.path.join(self.venv, "bin")
        self.assertIn("vibroshear-plot", COMMANDS)
        for name in COMMANDS:
            self.assertTrue(os.access(os.path.join(bindir, name), os.X_OK), name)
            # each command starts outside the checkout and says how to use it
            proc = run([os.path.join(bindir, name), "--help"], cwd=self.outside)
            self.assertEqual(proc.returncode, 0, name + ": " + proc.stderr)
            self.assertIn("usage:", proc.stdout.lower(), name)
        # the validator with the layout the package carries
        proc = run([os.path.join(bindir, "vibroshear-validate"), RESULTS], cwd=self.outside)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        self.assertIn("valid vibroshear results file", proc.stdout)
        out = os.path.join(self.outside, "figures")
        proc = run([os.path.join(bindir, "vibroshear-plot"), RESULTS, "--out", out, "--dpi", "40"], cwd=self.outside)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        self.assertTrue(os.path.getsize(os.path.join(out, "mu_vs_u.png")) > 0)
        proc = run([os.path.join(bindir, "vibroshear-plot"), os.path.join(self.outside, "absent.h5")],
                   cwd=self.outside)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("absent.h5: no such file", proc.stderr)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    RESULTS, WORK = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    unittest.main(argv=[sys.argv[0]] + sys.argv[3:])
