"""The former path of vibroshear.accuracy, kept so that existing commands and scripts work:
`python3 tools/accuracy.py ARGS` runs `python3 -m vibroshear.accuracy ARGS` (the command vibroshear-accuracy). Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import accuracy as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
