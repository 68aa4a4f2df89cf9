"""vibroshear.validate on an adaptive sweep's /boundaries: a real tiny file passes; a
status outside the four, or a bracket upside down, is refused."""
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

import tiny_sweep

def validate(path):
    run = subprocess.run([sys.executable, "-m", "vibroshear.validate", path], capture_output=True, text=True)
    return run.returncode, run.stdout + run.stderr


class Boundaries(unittest.TestCase):
    def test_real_file_and_broken_copies(self):
        with tempfile.TemporaryDirectory() as d:
            _, out = tiny_sweep.run(d, "adaptive", tiny_sweep.adaptive)
            code, text = validate(out)
            self.assertEqual(code, 0, text)
            with h5py.File(out) as h:
                self.assertEqual(len(h["boundaries/p"]), 2)
            bad = os.path.join(d, "bad.h5")
            with open(out, "rb") as src, open(bad, "wb") as dst:
                dst.write(src.read())
            with h5py.File(bad, "r+") as h:
                b = h["boundaries"]
                status = [s.decode() if isinstance(s, bytes) else s for s in b["status"][()]]
                status[0] = "wrong"
                attrs = dict(b["status"].attrs)
                del b["status"]
                b.create_dataset("status", data=np.array(status, dtype=object), dtype=h5py.string_dtype())
                for k, v in attrs.items():
                    b["status"].attrs[k] = v
                b["u_low"][0] = 1e9
                b["u_high"][0] = 1.0
            code, text = validate(bad)
            self.assertNotEqual(code, 0, text)
            self.assertIn("/boundaries/status: wrong not one of bracketed, zone, capped, none, open", text)
            self.assertIn("/boundaries: u_low above u_high in 1 rows", text)


if __name__ == "__main__":
    unittest.main()
