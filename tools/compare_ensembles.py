"""The former path of vibroshear.compare_ensembles, kept so that existing commands and scripts work:
`python3 tools/compare_ensembles.py ARGS` runs `python3 -m vibroshear.compare_ensembles ARGS` (the command vibroshear-compare-ensembles). Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import compare_ensembles as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
