"""The former path of vibroshear.snapshot_structure (the command vibroshear-snapshot-structure), kept so that
existing commands and scripts work: `python3 tools/snapshot_structure.py ARGS` is
`python3 -m vibroshear.snapshot_structure ARGS`, and `import snapshot_structure` (tools/ on the module
path) is `import vibroshear.snapshot_structure`. Python puts this file's folder first on the module
path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import snapshot_structure as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
