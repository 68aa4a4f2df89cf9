"""The names and integer codes of the results file's enums (phase, status), the words a
figure shows for a phase, and the phase that eqs. 2 and 3 predict for a state point.
vibroshear.results (the reader) gives every enum column by these names; the same names
are re-exported there and at the package's top (vibroshear.PHASE_CODES, ...).
"""

import numpy as np

# Canonical integer codes (the layout's enums) and the names the loader gives them: the
# HDF5 enum's member names, which the CSV export writes too.
PHASE_CODES = {"none": -1, "no_weakening": 0, "weakening": 1, "superlubric": 2,
               "undetermined": 3}
PHASE_NAMES = {code: name for name, code in PHASE_CODES.items()}
# The words a figure or a report shows for a phase (not a name to filter on).
PHASE_LABELS = {"none": "none", "no_weakening": "no weakening", "weakening": "weakening",
                "superlubric": "superlubric", "undetermined": "undetermined"}
STATUS_CODES = {"ok": 0, "drifting": 1, "failed": 2}
STATUS_NAMES = {0: "ok", 1: "drifting", 2: "failed"}

GAMMA_ONSET = 0.1        # eq. 2
GAMMA_INDEPENDENT = 0.2  # eq. 3
U_SUPERLUBRIC = 10.0


def phase_label(phase):
    """The human words for a phase, given as its name ("no_weakening") or its code (0):
    "no weakening". Raises ValueError naming the value for anything else."""
    if isinstance(phase, (bytes, np.bytes_)):
        phase = phase.decode("utf-8", "replace")
    if isinstance(phase, str):
        if phase not in PHASE_LABELS:
            raise ValueError("phase %r: not a phase name (%s)" % (phase, ", ".join(PHASE_CODES)))
        return PHASE_LABELS[phase]
    if isinstance(phase, (bool, np.bool_)) or not isinstance(phase, (int, np.integer)):
        raise ValueError("phase %r: not a phase name or code" % (phase,))
    if int(phase) not in PHASE_NAMES:
        raise ValueError("phase %r: not a phase code (%s)" % (
            phase, ", ".join("%d" % c for c in sorted(PHASE_NAMES))))
    return PHASE_LABELS[PHASE_NAMES[int(phase)]]


def gamma_and_u(p, f, A):
    """The dimensionless acceleration Gamma = A (2 pi f)^2 / p and velocity amplitude
    u = 2 pi f A of the vibration (docs/model.md (3.3)), elementwise, as float arrays."""
    p, f, A = (np.asarray(x, dtype=float) for x in (p, f, A))
    with np.errstate(divide="ignore", invalid="ignore"):
        return A * (2 * np.pi * f) ** 2 / p, 2 * np.pi * f * A


def predicted_phase(p, f, A):
    """Eqs. 2 and 3: no weakening for Gamma < 0.1, superlubric for u > max(10, eq. 3),
    weakening in between (codes 0, 1, 2)."""
    p, f, A = (np.asarray(x, dtype=float) for x in (p, f, A))
    gamma, u = gamma_and_u(p, f, A)
    with np.errstate(invalid="ignore"):
        u3 = np.sqrt(GAMMA_INDEPENDENT * A * p)
    out = np.ones(np.shape(p), dtype=np.int64)
    out[~(gamma >= GAMMA_ONSET)] = PHASE_CODES["no_weakening"]
    out[(gamma >= GAMMA_ONSET) & (u > np.maximum(U_SUPERLUBRIC, u3))] = PHASE_CODES["superlubric"]
    return out
