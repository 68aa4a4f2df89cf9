"""The former path of vibroshear.snapshot_structure, kept so that existing commands and scripts work:
`python3 tools/snapshot_structure.py ARGS` runs `python3 -m vibroshear.snapshot_structure ARGS` (the command vibroshear-snapshot-structure). Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import snapshot_structure as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
