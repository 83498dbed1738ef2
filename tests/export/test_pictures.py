"""What the pictures show: colours where the cells are, walls, palette, cell plots."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgb

from evlog.evidence import FILTER_SETS, theta_set
from evlog.export.cell_plot import cell_plot
from evlog.export.label_map import LabelMapFigure, wall_outline
from evlog.export.palette import SET_STYLES, style_of
from evlog.measurements import GridGeometry, Pose2D
from evlog.runs.run_reader import read_run_info, run_frames, run_static_map

GEOMETRY = GridGeometry(10, 20, 0.5, -1.0, 2.0)


def pixel_at(figure: LabelMapFigure, x: float, y: float) -> tuple[float, float, float]:
    """The RGB (0..1) the figure shows at world point ``(x, y)``."""
    canvas = figure.figure.canvas
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]
    px, py = figure.axes.transData.transform((x, y))
    value = rgba[rgba.shape[0] - 1 - round(py), round(px), :3] / 255.0
    return (float(value[0]), float(value[1]), float(value[2]))


def test_each_cell_shows_its_sets_colour() -> None:
    label = np.full(GEOMETRY.shape, theta_set("Theta"), np.uint8)
    label[3, 5] = theta_set("Hs")
    label[7, 12] = theta_set("Hm+Om")
    figure = LabelMapFigure(GEOMETRY, "test", None)
    figure.show(4, 1.5, 10**9, label, None, None)
    for (row, col), name in (((3, 5), "Hs"), ((7, 12), "Hm+Om"), ((0, 0), "Theta")):
        x, y = GEOMETRY.centre_of(row, col)
        expected = to_rgb(style_of(theta_set(name)).fill)
        assert pixel_at(figure, x, y) == pytest.approx(expected, abs=2 / 255)
    assert figure.axes.get_title(loc="left").startswith("test: frame 4, t = 1.50 s")


def test_the_sensor_and_its_field_of_view_are_drawn() -> None:
    label = np.full(GEOMETRY.shape, theta_set("F"), np.uint8)
    figure = LabelMapFigure(GEOMETRY, "test", None)
    sensor = Pose2D(4.0, 4.5, math.pi / 2)
    view = np.array([[4.0, 4.5], [3.0, 6.5], [5.0, 6.5]])
    figure.show(0, 0.0, 0, label, sensor, view)
    # the triangle's face is white, its edge black; the view's outline is dashed black
    assert pixel_at(figure, 4.0, 4.6) == pytest.approx((1.0, 1.0, 1.0), abs=2 / 255)
    figure.show(1, 0.1, 0, label, None, None)
    assert pixel_at(figure, 4.0, 4.6) == pytest.approx(to_rgb(style_of(16).fill), abs=2 / 255)


def test_wall_outline_goes_round_the_walls() -> None:
    walls = np.zeros(GEOMETRY.shape, bool)
    walls[2, 3] = True
    segments = wall_outline(GEOMETRY, walls)
    x0, y0 = -1.0 + 3 * 0.5, 2.0 + 2 * 0.5
    corners = {tuple(p) for s in segments for p in s}
    assert len(segments) == 4
    assert corners == {(x0, y0), (x0 + 0.5, y0), (x0, y0 + 0.5), (x0 + 0.5, y0 + 0.5)}
    walls[2, 4] = True  # a wall of two cells: the shared edge is not drawn
    assert len(wall_outline(GEOMETRY, walls)) == 6


def test_palette_tells_every_set_apart() -> None:
    fills = [to_rgb(s.fill) for s in SET_STYLES]
    assert len(set(fills)) == len(FILTER_SETS)
    assert [s.mask for s in SET_STYLES] == list(FILTER_SETS)

    def lightness(name: str) -> float:
        r, g, b = to_rgb(style_of(theta_set(name)).fill)
        return 0.2126 * r + 0.7152 * g + 0.0722 * b

    # static darker than mobile, so the pair differs in grey too; Theta grey, F white-ish
    assert lightness("Hm") - lightness("Hs") > 0.1
    assert lightness("Hm+Om") - lightness("Hs+Os") > 0.2
    assert lightness("F") > 0.95
    assert 0.6 < lightness("Theta") < 0.85
    assert style_of(theta_set("Hs+Hm")).legend == "{Hs, Hm}  human, static or mobile"
    assert style_of(theta_set("Theta")).braces == "Θ"


def test_cell_plot_size_and_legend() -> None:
    times = np.arange(5, dtype=np.float64)
    masses = np.zeros((5, 8), np.float32)
    masses[:, 7] = np.linspace(1, 0, 5)
    masses[:, 1] = np.linspace(0, 1, 5)
    labels = np.where(masses[:, 1] > masses[:, 7], 2, 31).astype(np.uint8)
    figure = cell_plot("cell", times, masses, labels)
    legend = figure.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == [
        "m(Hm)  mobile human",
        "m(Θ)  unknown (ignorance)",
    ]
    texts = " ".join(t.get_text() for t in figure.texts)
    assert texts.startswith("0 at every frame: Hs,")
    marked = cell_plot("cell", times, masses, labels, marked=(1.0, 2.0, 3.0)).legends[0]
    assert marked.get_texts()[-1].get_text() == "t = 1.00 .. 3.00 s: the label maps exported"


def test_frames_exported_with_others_between_are_lines_not_a_span() -> None:
    """Frames 0, 2 and 4 of five: no shading over frames 1 and 3, which were not drawn."""
    times = np.arange(5, dtype=np.float64)
    masses = np.zeros((5, 8), np.float32)
    masses[:, 7] = 1.0
    labels = np.full(5, 31, np.uint8)
    figure = cell_plot("cell", times, masses, labels, marked=(0.0, 2.0, 4.0))
    legend = figure.legends[0].get_texts()[-1].get_text()
    assert legend == "t = 0.00, 2.00, 4.00 s: the label maps exported"
    curves = figure.axes[0]
    assert not curves.patches  # no span
    one = cell_plot("cell", times, masses, labels, marked=(2.0,)).legends[0]
    assert one.get_texts()[-1].get_text() == "t = 2.00 s: the label map exported"


def test_the_run_stores_what_the_pictures_draw(paper_run: Path) -> None:
    info = read_run_info(paper_run)
    static_map = run_static_map(info)
    assert static_map is not None
    assert static_map.geometry == info.geometry
    assert static_map.occupied[40, 22:45].all()
    assert static_map.occupied.sum() == 23
    frame = next(run_frames(info))
    assert frame.sensor is not None
    assert frame.field_of_view is not None
    assert (frame.sensor.x, frame.sensor.y) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert frame.sensor.yaw == pytest.approx(math.pi / 2)
    # apex at the sensor, an arc at 8 m (the scan's range_max) over the 45 degrees of
    # its 181 beams and half an increment (0.125 degrees) past each end (spec 1.1)
    apex, arc = frame.field_of_view[0], frame.field_of_view[1:]
    assert apex == pytest.approx((0.0, 0.0))
    assert np.hypot(arc[:, 0], arc[:, 1]) == pytest.approx(8.0)
    bearings = np.degrees(np.arctan2(arc[:, 1], arc[:, 0]))
    assert bearings.min() == pytest.approx(67.375, abs=0.001)
    assert bearings.max() == pytest.approx(112.625, abs=0.001)
