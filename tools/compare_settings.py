"""The former path of vibroshear.compare_settings, kept so that existing commands and scripts work:
`python3 tools/compare_settings.py ARGS` runs `python3 -m vibroshear.compare_settings ARGS` (the command vibroshear-compare-settings). Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import compare_settings as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
