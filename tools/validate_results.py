"""The former path of vibroshear.validate, kept so that existing commands and scripts work:
`python3 tools/validate_results.py ARGS` runs `python3 -m vibroshear.validate ARGS` (the command vibroshear-validate). Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import validate as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
