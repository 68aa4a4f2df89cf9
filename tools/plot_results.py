"""`python3 tools/plot_results.py ARGS` is `python3 -m vibroshear.plot ARGS` (installed:
vibroshear-plot), for the callers that run a script by its path (tests/test_sweep.cpp).
Python puts this file's folder first on the module path when it runs the file, so the
package next to it is found. docs/python.md."""

import sys

from vibroshear import plot

if __name__ == "__main__":
    sys.exit(plot.main())
