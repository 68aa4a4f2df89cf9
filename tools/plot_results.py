"""The former path of vibroshear.plot (the command vibroshear-plot), kept so that
existing commands and scripts work: `python3 tools/plot_results.py ARGS` is
`python3 -m vibroshear.plot ARGS`, and `import plot_results` (tools/ on the module
path) is `import vibroshear.plot`. Python puts this file's folder first on the module
path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import plot as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
