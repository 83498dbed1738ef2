"""Refinement of Omega onto Theta, eqs (3)-(4).

docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.evidence.focal_sets import HM, HS, OM, OMEGA_SIZE, OS, THETA_F, THETA_SIZE, F, H, O
from evlog.evidence.validation import check_masses

__all__ = ["REFINED", "refine", "refined_set"]

_ELEMENT_IMAGE: Final = {H: HS | HM, O: OS | OM, F: THETA_F}


def refined_set(omega_subset: int) -> int:
    """The Theta subset that an Omega subset refines to: eq (3), extended by union."""
    return sum(image for element, image in _ELEMENT_IMAGE.items() if omega_subset & element)


REFINED: Final = tuple(refined_set(b) for b in range(OMEGA_SIZE))
"""``REFINED[b]``: the Theta bitmask of Omega subset ``b`` (0 stays empty)."""


def refine(m_omega: NDArray[np.floating]) -> NDArray[np.float64]:
    """Move masses over Omega onto Theta, eq (4).

    ``m_omega``: ``(..., 8)`` masses over Omega, interchange layout. Returns
    ``(..., 32)`` float64 masses over Theta: ``m_theta(refined(B)) = m_omega(B)``.
    """
    omega = check_masses(m_omega, OMEGA_SIZE, "m_omega", "Omega")
    theta = np.zeros((*omega.shape[:-1], THETA_SIZE))
    theta[..., list(REFINED)] = omega
    return theta
