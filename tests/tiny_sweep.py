"""A real tiny sweep for the Python tests: configs/tiny.json, edited, run by the vibroshear
program that ctest names in VIBROSHEAR_BIN (tests/tools_tests.cmake)."""
import json
import os
import subprocess
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def vibroshear_bin():
    """The program, or the test class is skipped, saying why."""
    path = os.environ.get("VIBROSHEAR_BIN")
    if not path or not os.path.isfile(path):
        raise unittest.SkipTest("VIBROSHEAR_BIN is not set to the vibroshear program")
    return path


def run(folder, name, edit):
    """configs/tiny.json changed by edit(config) as folder/name.json, swept on one thread into
    folder/name.h5; returns (the config's path, the results file's path)."""
    with open(os.path.join(ROOT, "configs", "tiny.json")) as fh:
        config = json.load(fh)
    edit(config)
    config_path = os.path.join(folder, name + ".json")
    with open(config_path, "w") as fh:
        json.dump(config, fh)
    h5 = os.path.join(folder, name + ".h5")
    proc = subprocess.run([vibroshear_bin(), "sweep", config_path, "--out", h5, "--threads", "1"],
                          capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise AssertionError("vibroshear sweep failed:\n" + proc.stdout + proc.stderr)
    return config_path, h5


def adaptive(cfg):
    """An edit for run(): an adaptive tiny sweep at p = 1, A = 1, two frequencies, replicas
    {2, 4} (2 per reference) and grid.refine of both boundaries (ratio 1.5, 3 points)."""
    cfg["run"]["replicas"] = {"min": 2, "max": 4}
    cfg["run"]["reference_replicas"] = 2
    cfg["grid"] = {"pressure": [1], "frequency": [0.05, 0.5], "amplitude": [1],
                   "refine": {"boundaries": ["weakening", "superlubric"], "ratio": 1.5, "max_points": 3}}


class SweptOnce(unittest.TestCase):
    """A test class whose tests share one tiny sweep, run once before them: configs/tiny.json
    with two replicas (or as the class's `edit` changes it) in cls.tmp, its results file
    cls.h5, the program cls.bin. A class without tests of its own runs nothing."""
    name = "tiny"

    @staticmethod
    def edit(config):
        config["run"]["replicas"] = 2

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.bin = vibroshear_bin()
        cls.tmp = tempfile.TemporaryDirectory()
        _, cls.h5 = run(cls.tmp.name, cls.name, cls.edit)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()
        super().tearDownClass()
