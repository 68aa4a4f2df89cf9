"""The former path of vibroshear.results, the reader of results files, kept so that
existing scripts work: `import vibroshear_results` (tools/ on the module path) is
`import vibroshear.results`. New code: `import vibroshear; vibroshear.load(path)`
(docs/python.md)."""

import sys

from vibroshear import results as _module

sys.modules[__name__] = _module
