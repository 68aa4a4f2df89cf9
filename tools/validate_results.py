"""The former path of vibroshear.validate (the command vibroshear-validate), kept so that
existing commands and scripts work: `python3 tools/validate_results.py ARGS` is
`python3 -m vibroshear.validate ARGS`, and `import validate_results` (tools/ on the module
path) is `import vibroshear.validate`. Python puts this file's folder first on the module
path when it runs the file, so the package next to it is found. docs/python.md."""

import sys

from vibroshear import validate as _module

if __name__ == "__main__":
    sys.exit(_module.main())
sys.modules[__name__] = _module
