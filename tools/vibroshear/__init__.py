"""vibroshear: read, check, plot and reproduce the results files of vibroshear sweeps.

    import vibroshear
    res = vibroshear.load("sweep.h5")          # vibroshear.results: the one reader
    res.points["mu"], res.points["phase"]      # phases as the file's enum spells them

The modules (docs/python.md): results (the reader), points (the state points as the
figures and the claims use them), plot, reproduce, validate, accuracy,
compare_ensembles, compare_settings, compare_windows, height_distribution, snapshots
(the extended XYZ reader), render_snapshot, snapshot_structure. Each tool is a
console command (vibroshear-plot, ...) and `python3 -m vibroshear.<module>`. The larger
ones are in parts, modules of their own (plot_style, reproduce_rules, tables, ...), whose
names the tool's module gives too.

Importing the package has no side effects: it imports numpy, opens no file and imports
neither h5py nor matplotlib (those come with the first load or figure).
"""

from .results import (PHASE_CODES, PHASE_LABELS, PHASE_NAMES, STATUS_CODES, STATUS_NAMES, Results,
                      ResultsError, Table, combine, load, load_many, open_h5, phase_label, select)

__version__ = "1.0"

__all__ = ["load", "load_many", "combine", "open_h5", "select", "Results", "Table", "ResultsError",
           "PHASE_CODES", "PHASE_NAMES", "PHASE_LABELS", "STATUS_CODES", "STATUS_NAMES", "phase_label",
           "__version__"]
