"""The former path of vibroshear.height_distribution, kept so that existing commands and scripts work:
`python3 tools/height_distribution.py ARGS` runs `python3 -m vibroshear.height_distribution ARGS` (the command vibroshear-height-distribution). Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import height_distribution as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
