"""The mathematics of the evidential filter (Labourey et al.), with no I/O.

Frames Omega and Theta (:mod:`~evlog.evidence.frames`), sensor grids of simple
support functions, the perception rule, eqs (1)-(2), refinement, eqs (3)-(4), the
temporal filter, eqs (7)-(19), and the readings of a cell (bel, pl, pignistic
probability, max-mass label). Arrays in and out of this package use the interchange
layout of ``shared/spec/evidential-filter.md``: the last axis indexed by bitmask.
"""

from evlog.evidence.frames import omega_name, omega_set, theta_name, theta_set
from evlog.evidence.simple import SimpleSupportGrid

__all__ = [
    "SimpleSupportGrid",
    "omega_name",
    "omega_set",
    "theta_name",
    "theta_set",
]
