"""The former path of vibroshear.compare_settings (the command vibroshear-compare-settings), kept so that
existing commands and scripts work: `python3 tools/compare_settings.py ARGS` is
`python3 -m vibroshear.compare_settings ARGS`, and `import compare_settings` (tools/ on the module
path) is `import vibroshear.compare_settings`. Python puts this file's folder first on the module
path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import compare_settings as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
