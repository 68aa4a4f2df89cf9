"""The former path of vibroshear.render_snapshot, kept so that existing commands and scripts work:
`python3 tools/render_snapshot.py ARGS` runs `python3 -m vibroshear.render_snapshot ARGS` (the command vibroshear-render-snapshot). Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import render_snapshot as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
