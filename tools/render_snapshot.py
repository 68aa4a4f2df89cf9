"""The former path of vibroshear.render_snapshot (the command vibroshear-render-snapshot), kept so that
existing commands and scripts work: `python3 tools/render_snapshot.py ARGS` is
`python3 -m vibroshear.render_snapshot ARGS`, and `import render_snapshot` (tools/ on the module
path) is `import vibroshear.render_snapshot`. Python puts this file's folder first on the module
path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import render_snapshot as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
