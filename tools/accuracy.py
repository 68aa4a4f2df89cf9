"""The former path of vibroshear.accuracy (the command vibroshear-accuracy), kept so that
existing commands and scripts work: `python3 tools/accuracy.py ARGS` is
`python3 -m vibroshear.accuracy ARGS`, and `import accuracy` (tools/ on the module
path) is `import vibroshear.accuracy`. Python puts this file's folder first on the module
path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import accuracy as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
