"""The former path of vibroshear.reproduce (the command vibroshear-reproduce), kept so that
existing commands and scripts work: `python3 tools/reproduce.py ARGS` is
`python3 -m vibroshear.reproduce ARGS`, and `import reproduce` (tools/ on the module
path) is `import vibroshear.reproduce`. Python puts this file's folder first on the module
path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import reproduce as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
