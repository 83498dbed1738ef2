"""The paper's own statements about its figures 4 and 5, on the ``paper`` sample.

Labourey et al., section 5.2, describe the max-mass labels of the filtered grid at
t = 0, 5, 9, 14 and 25 of their scenario; ``sample_data/paper.yaml`` reproduces the
scenario (its comments say which frame shows what) and this test runs it with the
paper's parameters (gamma 0.4, delta_t 6, delta 0.5: the defaults) and checks each
statement. The robot stands in cell (25, 25) facing north (+y, increasing rows); the
person walks along row 36; the wall lies on row 40, columns 22 to 31 in view.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from evlog.config import load_config
from evlog.evidence import theta_name
from evlog.pipeline import process_recording
from tests.foreign_grid import whole_cells, whole_grid

WALL_IN_VIEW = [(40, c) for c in range(22, 32)]
HALF_VIEW_DEG = 22.5
HALF_CONE_DEG = 10.0


def person(t: int) -> tuple[float, float]:
    """The person's position in the scenario at frame t (metres, map frame)."""
    return (-1.8 + 0.2 * min(t, 12), 2.2)


def bearing_left(x: float, y: float) -> float:
    """Degrees left of north, seen from the robot at (0, 0)."""
    return math.degrees(math.atan2(-x, y))


def centre(row: int, col: int) -> tuple[float, float]:
    return (-5.0 + 0.2 * col, -5.0 + 0.2 * row)


@pytest.fixture(scope="module", params=["laser+vision", "cloud+people", "cloud+legs"])
def variant(request: pytest.FixtureRequest) -> str:
    """The input: the bundled sample, or the scene recorded by a PointCloud2 lidar."""
    return str(request.param)


@pytest.fixture(scope="module")
def labels(
    variant: str,
    recordings: dict[str, Path],
    paper_variants: dict[str, dict[str, Path]],
    tmp_path_factory: pytest.TempPathFactory,
) -> np.ndarray:
    """``(frames, rows, cols)`` max-mass label names of the run.

    On the bundled sample (LaserScan, vision_msgs detections) and on the same scene
    recorded as a PointCloud2 lidar with people_msgs detections (People from a
    tracker, PositionMeasurementArray from leg_detector): the statements hold for each,
    but where the lidar sees less than the laser (:func:`test_t5`).
    """
    source = recordings["mcap"] if variant == "laser+vision" else paper_variants[variant]["mcap"]
    out = tmp_path_factory.mktemp("golden") / "paper.run.mcap"
    process_recording(source, out, load_config())
    frames = []
    whole = whole_grid(out)  # each message a window of it, pasted as a foreign reader does
    with out.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, _, _, grid in reader.iter_decoded_messages(topics=["/evlog/grid"]):
            data = whole_cells(grid, whole)
            frames.append(data[:, 32].reshape(whole["rows"], whole["cols"]))
    names = np.vectorize(lambda mask: theta_name(int(mask)))
    return np.asarray(names(np.array(frames)))


def test_t0(labels: np.ndarray) -> None:
    t0 = labels[0]
    # "As there is no previous fused map, the sensor grid is the final map. The human
    # is not inside the field of vision, and the audio cone is filled with belief
    # functions on {Hs, Hm}."
    assert abs(bearing_left(*person(0))) > HALF_VIEW_DEG
    assert t0[36, 16] == "Hs+Hm"
    # "the obstacle in the field of vision receives belief functions with belief on
    # {Hs, Hm, Os, Om}."
    assert {t0[c] for c in WALL_IN_VIEW} == {"Hs+Hm+Os+Om"}
    # "The rest of the space is accurately separated between free space in the rest
    # of the field of vision and ignorance on non-perceived zones."
    assert t0[30, 25] == "F"
    assert t0[33, 28] == "F"
    assert t0[10, 10] == "Theta"  # behind the robot
    assert t0[45, 25] == "Theta"  # behind the wall


def test_t5(labels: np.ndarray, variant: str) -> None:
    t5 = labels[5]
    # "the human has entered the cone of vision ... filling cells that were
    # previously considered free, thus the presence of belief functions with maximal
    # belief on Hm."
    assert abs(bearing_left(*person(5))) <= HALF_VIEW_DEG
    if variant == "laser+vision":
        assert labels[4][36, 21] == "F"
        assert t5[36, 21] == "Hm"
    else:
        # The lidar's layers see nothing at that bearing within range (no wall there):
        # its bins hold only a floor point 1.5 m out, below the height band, which
        # proves the view clear to 1.5 m and says nothing past it. The person's cell,
        # 2.3 m out, was never seen free: the person's H meets the cones' {Hs,Hm}.
        assert labels[4][36, 21] != "F"
        assert t5[36, 21] == "Hs+Hm"
    # "The temporal discounting leaves a part of previous audio cones on the left
    # (hypothesis {Hs, Hm})": cells out of view and out of the current cone.
    cone = bearing_left(*person(5))
    left_over = [
        (r, c)
        for r in range(50)
        for c in range(50)
        if (r, c) != (25, 25)
        and abs(bearing_left(*centre(r, c)) - cone) > HALF_CONE_DEG + 0.5
        and bearing_left(*centre(r, c)) > HALF_VIEW_DEG + 0.5
        and t5[r, c] == "Hs+Hm"
    ]
    assert len(left_over) >= 10
    # "the case of conflict between video putting belief on F and audio putting
    # belief on H ... is not appearing": where the current cone meets the view the
    # cells are free (eq 2 moves the conflict onto F).
    assert t5[32, 23] == "F"
    assert t5[33, 22] == "F"


def test_t9(labels: np.ndarray) -> None:
    t9 = labels[9]
    # "in the visually perceived zone, the hypothesis Hm is dominant in cells that are
    # becoming occupied from previously free."
    assert t9[36, 25] == "Hm"
    # "on the zone behind the obstacle, it is fused with ignorance, hence the
    # dominance of hypothesis {Hs, Hm}"
    assert t9[45, 25] == "Hs+Hm"
    assert t9[46, 24] == "Hs+Hm"
    # "the part of the obstacle that is inside the audio cone will receive a belief
    # function on {Hs, Hm} ... as those cells have been occupied for longer than 6
    # consecutive observations, the belief is transferred on {Hs}."
    assert [t9[40, c] for c in (24, 25, 26)] == ["Hs", "Hs", "Hs"]
    # "The staticity check also happens on the rest of the obstacle, which transfers
    # the belief from {Hs, Os, Hm, Om} to {Hs, Os}."
    assert [t9[40, c] for c in (30, 31)] == ["Hs+Os", "Hs+Os"]


def test_t14(labels: np.ndarray) -> None:
    t14 = labels[14]
    # "the person has stopped talking and stops moving. Not enough time has passed
    # for the staticity check to enter into effect."
    assert t14[36, 28] in {"Hm", "Hs+Hm"}
    # "the temporal discounting, linked with the video observation of the obstacle has
    # not allowed yet to go back to the dominance of {H,O} on the totality of the
    # obstacle": part of the wall in view still holds {Hs}, left by the sound.
    wall = [t14[c] for c in WALL_IN_VIEW]
    assert "Hs" in wall
    assert "Hs+Os" in wall


def test_t25(labels: np.ndarray) -> None:
    t25 = labels[25]
    # "the staticity has had effect on the human detection and the cell containing
    # the person is accurately dominated by a belief on Hs."
    assert t25[36, 28] == "Hs"
    # "The obstacle is detected as such again": the wall in view is {Hs, Os} but for
    # the cell hidden by the person.
    shadow = {(40, 29)}
    assert {t25[c] for c in WALL_IN_VIEW if c not in shadow} == {"Hs+Os"}
    # "the temporal discounting created a zone of ignorance behind the human."
    assert [t25[c] for c in [(37, 28), (39, 29), (40, 29)]] == ["Theta"] * 3
