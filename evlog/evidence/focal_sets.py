"""The frames of discernment Omega and Theta (spec section 1), their subsets and names.

The bitmask layout: docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

from typing import Final

__all__ = [
    "HM",
    "HS",
    "OM",
    "OMEGA",
    "OMEGA_ELEMENTS",
    "OMEGA_SIZE",
    "OS",
    "THETA",
    "THETA_ELEMENTS",
    "THETA_F",
    "THETA_MOBILE",
    "THETA_OCCUPIED",
    "THETA_SIZE",
    "F",
    "H",
    "O",
    "omega_name",
    "omega_set",
    "theta_name",
    "theta_set",
]

# Omega = {H, O, F}: the sensor level.
H: Final = 1
O: Final = 2  # noqa: E741  (the paper's name for non-human objects)
F: Final = 4
OMEGA: Final = H | O | F
OMEGA_SIZE: Final = 8
OMEGA_ELEMENTS: Final = ("H", "O", "F")

# Theta = {Hs, Hm, Os, Om, F}: the filter level.
HS: Final = 1
HM: Final = 2
OS: Final = 4
OM: Final = 8
THETA_F: Final = 16
THETA: Final = HS | HM | OS | OM | THETA_F
THETA_SIZE: Final = 32
THETA_ELEMENTS: Final = ("Hs", "Hm", "Os", "Om", "F")
THETA_OCCUPIED: Final = HS | HM | OS | OM
"""Theta minus F: every occupied hypothesis, the set whose belief is Occ, eq (16)."""
THETA_MOBILE: Final = HM | OM
"""{Hm, Om}: the mobile part that eq (13) moves conflict onto."""


def _name(mask: int, elements: tuple[str, ...], full: str) -> str:
    if mask == 0:
        return "empty"
    if mask == (1 << len(elements)) - 1:
        return full
    return "+".join(e for bit, e in enumerate(elements) if mask >> bit & 1)


def _set(name: str, elements: tuple[str, ...], full: str) -> int:
    if name == "empty":
        return 0
    if name == full:
        return (1 << len(elements)) - 1
    mask = 0
    for part in name.split("+"):
        if part not in elements:
            allowed = ", ".join((*elements, full, "empty"))
            raise ValueError(f"{name!r} is not a subset name; elements are {allowed}")
        mask |= 1 << elements.index(part)
    if _name(mask, elements, full) != name:
        raise ValueError(f"{name!r} is not canonical; write {_name(mask, elements, full)!r}")
    return mask


def omega_name(mask: int) -> str:
    """Canonical name of an Omega subset: ``'H+O'``, ``'Omega'``, ``'empty'``."""
    return _name(mask, OMEGA_ELEMENTS, "Omega")


def theta_name(mask: int) -> str:
    """Canonical name of a Theta subset: ``'Hs+Hm'``, ``'Theta'``, ``'empty'``."""
    return _name(mask, THETA_ELEMENTS, "Theta")


def omega_set(name: str) -> int:
    """The bitmask of a canonically named Omega subset (inverse of :func:`omega_name`)."""
    return _set(name, OMEGA_ELEMENTS, "Omega")


def theta_set(name: str) -> int:
    """The bitmask of a canonically named Theta subset (inverse of :func:`theta_name`)."""
    return _set(name, THETA_ELEMENTS, "Theta")
