"""The masses of one cell over time: one curve per focal set, the label beneath.

How to read it: docs/export_check.md#worked-example-the-papers-figure-4f.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from typing import Final, cast

import numpy as np
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.legend_handler import HandlerTuple
from matplotlib.patches import Patch
from numpy.typing import NDArray

from evlog.export.palette import SET_STYLES, style_of

__all__ = ["CELL_PLOT_PIXELS", "cell_plot"]

CELL_PLOT_PIXELS: Final = (1000, 520)
_DPI: Final = 100


def _edges(times: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(k + 1,)`` boundaries halfway between the ``(k,)`` sample times."""
    if len(times) == 1:
        return np.array([times[0] - 0.5, times[0] + 0.5])
    middle = (times[1:] + times[:-1]) / 2
    return np.concatenate(
        ([times[0] - (middle[0] - times[0])], middle, [times[-1] + (times[-1] - middle[-1])])
    )


def cell_plot(
    title: str,
    times: NDArray[np.float64],
    masses: NDArray[np.float32],
    labels: NDArray[np.uint8],
    marked: Sequence[float] = (),
) -> Figure:
    """The figure of one cell over time.

    ``times``: ``(k,)`` seconds; ``masses``: ``(k, 8)`` float32 in FILTER_SETS order;
    ``labels``: ``(k,)`` uint8 max-mass bitmasks. ``marked``: the times of the frames
    drawn as label maps: shaded from the first to the last when they are every frame
    between, else a line at each.
    """
    figure = Figure(figsize=(CELL_PLOT_PIXELS[0] / _DPI, CELL_PLOT_PIXELS[1] / _DPI), dpi=_DPI)
    FigureCanvasAgg(figure)
    figure.subplots_adjust(left=0.07, right=0.56, bottom=0.11, top=0.9, hspace=0.08)
    grid = figure.add_gridspec(2, 1, height_ratios=(8, 1))
    curves = figure.add_subplot(grid[0])
    strip = figure.add_subplot(grid[1], sharex=curves)
    marker = "o" if len(times) <= 60 else ""
    handles: list[Artist | tuple[Artist, ...]] = []  # (patch, line) pairs, and the mark
    names: list[str] = []
    silent: list[str] = []
    for i, style in enumerate(SET_STYLES):
        quiet = not bool((masses[:, i] > 1e-3).any())
        (line,) = curves.plot(
            times, masses[:, i], color=style.line, marker=marker, markersize=3,
            linewidth=1.0 if quiet else 1.8, zorder=1 if quiet else 2,
        )  # fmt: skip
        if quiet:
            silent.append(style.braces.replace(" ", "\u00a0"))  # keep a set on one line
            continue
        # the legend's key: the set's label colour (as in the strip) under its curve
        handles.append((Patch(facecolor=style.fill, edgecolor="#777777", linewidth=0.5), line))
        names.append(f"m({style.braces})  {style.meaning}")
    if len(marked):
        first, last = min(marked), max(marked)
        between = int(np.count_nonzero((times >= first) & (times <= last)))
        mark: Artist
        if len(marked) > 1 and between == len(marked):  # a stretch of frames: shaded
            mark = curves.axvspan(first, last, color="#FFF1B8", zorder=0)
            text = f"t = {first:.2f} .. {last:.2f} s: the label maps exported"
        else:  # one frame, or frames with others between them: a line at each
            for at in marked:
                mark = curves.axvline(at, color="#000000", linestyle=":", linewidth=1.2, zorder=0)
                strip.axvline(at, color="#000000", linestyle=":", linewidth=1.2)
            shown = ", ".join(f"{at:.2f}" for at in marked)
            text = f"t = {shown} s: the label map{'s' if len(marked) > 1 else ''} exported"
        handles.append(mark)
        names.append(text)
    curves.set_ylim(-0.03, 1.03)
    curves.set_ylabel("mass")
    curves.grid(visible=True, color="#E4E4E4", linewidth=0.6)
    curves.tick_params(labelbottom=False)
    curves.set_title(title, fontsize=11, loc="left")
    edges = _edges(times)
    strip.bar(
        edges[:-1], 1.0, width=np.diff(edges), align="edge", linewidth=0,
        color=[style_of(int(mask)).fill for mask in labels],
    )  # fmt: skip
    strip.set_ylim(0.0, 1.0)
    strip.set_yticks([0.5], ["label"])
    strip.set_xlabel("time since the run's first frame (s)")
    strip.set_xlim(edges[0], edges[-1])
    legend = figure.legend(
        # Figure.legend's stub says artists; Legend takes tuples too (HandlerTuple)
        cast("list[Artist]", handles),
        names,
        handler_map={tuple: HandlerTuple(ndivide=1)},
        loc="upper left",
        bbox_to_anchor=(0.58, 0.9),
        title="mass of each focal set, and its colour\nin the label strip below",
        alignment="left",
        fontsize=9,
        title_fontsize=9,
        frameon=False,
    )
    if silent:
        text = "0 at every frame: " + ", ".join(silent)
        legend_box = figure.transFigure.inverted().transform(
            legend.get_window_extent(figure.canvas.get_renderer())  # type: ignore[attr-defined]
        )
        figure.text(
            0.585, legend_box[0][1] - 0.03, textwrap.fill(text, 48), fontsize=9,
            va="top", color="#444444",
        )  # fmt: skip
    return figure
