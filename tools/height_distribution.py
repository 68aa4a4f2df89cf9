"""The former path of vibroshear.height_distribution (the command vibroshear-height-distribution), kept so that
existing commands and scripts work: `python3 tools/height_distribution.py ARGS` is
`python3 -m vibroshear.height_distribution ARGS`, and `import height_distribution` (tools/ on the module
path) is `import vibroshear.height_distribution`. Python puts this file's folder first on the module
path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import height_distribution as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
