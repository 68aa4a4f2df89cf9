"""The former path of vibroshear.results, kept so that existing commands and scripts work:
`import vibroshear_results` (tools/ on the path) is `vibroshear.results`. Python puts this file's folder, tools/, first on the module path, so the
package next to it is found. New code: `import vibroshear` (docs/python.md)."""

import sys

from vibroshear import results as _module

sys.modules[__name__] = _module
