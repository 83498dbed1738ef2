"""One colour per focal set of the filter (Okabe and Ito's), for every picture evlog draws.

Which set is which colour: docs/export_check.md#worked-example-the-papers-figure-4f.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from evlog.evidence import FILTER_SETS, theta_name

__all__ = ["SET_STYLES", "SetStyle", "style_of"]


@dataclass(frozen=True, slots=True)
class SetStyle:
    """How one focal set is drawn and named in a legend."""

    mask: int
    name: str
    """The canonical name, as in the CSV columns (``Hs+Hm``)."""
    fill: str
    """Colour of the set's cells in a label map."""
    line: str
    """Colour of the set's curve in a plot of masses (F and Theta darker than their
    fill, which would vanish on a white background)."""
    meaning: str
    """What the set says, in words, for the legend."""

    @property
    def braces(self) -> str:
        """The paper's notation: ``{Hs, Hm}``, ``F``, ``Θ``."""
        if self.name == "Theta":
            return "Θ"
        parts = self.name.split("+")
        return parts[0] if len(parts) == 1 else "{" + ", ".join(parts) + "}"

    @property
    def legend(self) -> str:
        """``'{Hs, Hm}  human, static or mobile'``."""
        return f"{self.braces}  {self.meaning}"


_STYLES: Final = {
    "Hs": ("#D55E00", "#D55E00", "static human"),
    "Hm": ("#E69F00", "#E69F00", "mobile human"),
    "Hs+Hm": ("#CC79A7", "#CC79A7", "human, static or mobile"),
    "Hs+Os": ("#0072B2", "#0072B2", "static: human or object"),
    "Hm+Om": ("#56B4E9", "#56B4E9", "mobile: human or object"),
    "Hs+Hm+Os+Om": ("#009E73", "#009E73", "occupied: human or object"),
    "F": ("#F7F7F7", "#222222", "free"),
    "Theta": ("#C4C4C4", "#8C8C8C", "unknown (ignorance)"),
}

SET_STYLES: Final = tuple(
    SetStyle(mask, theta_name(mask), *_STYLES[theta_name(mask)]) for mask in FILTER_SETS
)
"""The styles of the eight focal sets, in FILTER_SETS order (the legend's order)."""

_BY_MASK: Final = {style.mask: style for style in SET_STYLES}


def style_of(mask: int) -> SetStyle:
    """The style of the focal set ``mask`` (a FILTER_SETS bitmask)."""
    return _BY_MASK[mask]
