"""`python3 tools/validate_results.py ARGS` is `python3 -m vibroshear.validate ARGS`
(installed: vibroshear-validate), for the callers that run a script by its path
(tests/test_sweep.cpp, tests/test_rewindow.cpp). Python puts this file's folder first on
the module path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import validate

if __name__ == "__main__":
    sys.exit(validate.main())
