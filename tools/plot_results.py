"""The former path of vibroshear.plot, kept so that existing commands and scripts work:
`python3 tools/plot_results.py ARGS` runs `python3 -m vibroshear.plot ARGS` (the command vibroshear-plot). Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import plot as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
