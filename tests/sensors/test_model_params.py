"""Sensor parameters: defaults from spec section 2 and range checks naming the key."""

from __future__ import annotations

import math

import pytest

from evlog.errors import ConfigError
from evlog.sensors import AudioParams, MapParams, VideoParams


def test_defaults_are_the_specs() -> None:
    assert VideoParams() == VideoParams(human=0.9, occupied=0.9, free=0.9, max_range=None)
    assert AudioParams() == AudioParams(human=0.6, cone=20.0, max_range=None, min_energy=0.1)
    assert MapParams().walls_exclude_humans is False
    assert AudioParams().half_cone == pytest.approx(math.radians(10.0))


@pytest.mark.parametrize(
    ("make", "key"),
    [
        (lambda: VideoParams(human=1.5), "video.human"),
        (lambda: VideoParams(occupied=-0.1), "video.occupied"),
        (lambda: VideoParams(free=math.nan), "video.free"),
        (lambda: VideoParams(max_range=0.0), "video.max_range"),
        (lambda: VideoParams(max_range=math.inf), "video.max_range"),
        (lambda: VideoParams(human="0.9"), "video.human"),  # type: ignore[arg-type]
        (lambda: VideoParams(free=True), "video.free"),
        (lambda: AudioParams(human=2), "audio.human"),
        (lambda: AudioParams(cone=0.0), "audio.cone"),
        (lambda: AudioParams(cone=361.0), "audio.cone"),
        (lambda: AudioParams(max_range=-1.0), "audio.max_range"),
        (lambda: AudioParams(min_energy=1.1), "audio.min_energy"),
        (lambda: MapParams(walls_exclude_humans=1), "map.walls_exclude_humans"),  # type: ignore[arg-type]
    ],
)
def test_out_of_range_values_name_the_key_and_the_value(make: object, key: str) -> None:
    with pytest.raises(ConfigError, match=key) as error:
        make()  # type: ignore[operator]
    assert "got" in str(error.value)


def test_edges_of_the_allowed_ranges_are_accepted() -> None:
    VideoParams(human=0.0, occupied=1.0, free=1, max_range=0.01)
    AudioParams(human=1.0, cone=360.0, max_range=100, min_energy=0.0)
