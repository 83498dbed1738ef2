"""Sensor grids on a 400 x 400 grid (and a 2000 x 2000 one), per frame.

The scene: cells of 5 cm, the robot at the grid's centre, a 720-beam 270 degree
laser scan of range_max 10 m in a room whose walls lie 3 to 9 m away (a tenth of
the beams without return), two detected people, and sound cones of 20 degrees
to the grid's edge. The robot turns a little every frame. Figures, in milliseconds
per frame (median):

- the video + depth grid with evenly spaced beams (index arithmetic) and with
  uneven ones (binary search);
- the same scan seen by a 45 degree depth camera (640 columns, 10 m): a small window;
- the audio grid with one and with two sources;
- the floor: ``hypot`` and ``arctan2`` over every cell of the sensor's reach, the
  least a per-cell model must compute;
- the references, timed interleaved with the model in CPU time (``time.thread_time``,
  best of the repeats: the host is shared): the numpy form of the depth verdict the
  compiled kernels replaced (``depth_verdict`` over numpy's ``hypot`` and ``arctan2``),
  the per-cell kernel the even-beam one replaced (``depth_window`` over numpy's
  ``hypot`` and ``arctan2``, as the model ran before), those two functions alone
  (the floor of the per-cell kernel), and a copy of the window's output (a ``uint8``
  and a ``float32`` window, what filling it costs at the least); the model again
  with the sensor standing still (a fixed laser);
- the same on the frames of ``sample_data/corridor.mcap`` (541 beams, 10 m, its
  400 x 400 grid), a moving robot;
- the video grid on a 2000 x 2000 grid (100 m): the window keeps the cost that of
  the 10 m reach, plus filling the full-size output arrays; the audio grid there,
  whose cones run 50 m to the grid's edge.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from evlog.config import load_config
from evlog.evidence.focal_sets import OMEGA
from evlog.measurements import DepthScan, GridGeometry, HumanDetections, Pose2D, SoundSources
from evlog.recording.frames import frames
from evlog.recording.reader import open_recording
from evlog.sensors import AudioModel, AudioParams, VideoDepthModel
from evlog.sensors._depth_kernel import depth_window
from evlog.sensors.geometry import (
    ANGLE_TOLERANCE,
    LENGTH_TOLERANCE,
    CellCentres,
    angle_from,
    sector_bounds,
)
from evlog.sensors.inverse_sensor_model import beam_table, depth_verdict

RESOLUTION = 0.05
BEAMS = 720
FOV = math.radians(270.0)
RANGE_MAX = 10.0
CORRIDOR = Path(__file__).resolve().parents[1] / "sample_data" / "corridor.mcap"


def _median_ms(run: Callable[[int], object], repeats: int) -> float:
    times = []
    for t in range(repeats):
        start = time.perf_counter()
        run(t)
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def centred_geometry(cells: int) -> GridGeometry:
    half = cells * RESOLUTION / 2
    return GridGeometry(cells, cells, RESOLUTION, -half, -half)


def room_scan(t: int, beams: int = BEAMS, fov: float = FOV, *, uneven: bool = False) -> DepthScan:
    """The scan of frame ``t``: a wavy room, a tenth of the beams without return."""
    angles = np.linspace(-fov / 2, fov / 2, beams)
    if uneven:
        rng = np.random.default_rng(t)
        angles = angles + rng.uniform(-0.2, 0.2, beams) * fov / beams
    ranges = 6.0 + 3.0 * np.cos(3.0 * angles + 0.1 * t)
    ranges[::10] = np.inf
    pose = Pose2D(0.0, 0.0, math.radians(2.0 * t))
    return DepthScan(pose, angles, ranges, 0.05, RANGE_MAX, float(angles[0]), float(angles[-1]))


def _best_cpu_ms(runs: dict[str, Callable[[int], object]], repeats: int) -> dict[str, float]:
    """Each run's best CPU time of ``repeats``, the runs interleaved frame by frame."""
    best = dict.fromkeys(runs, math.inf)
    for t in range(repeats):
        for name, run in runs.items():
            start = time.thread_time()
            run(t)
            best[name] = min(best[name], time.thread_time() - start)
    return {name: 1e3 * seconds for name, seconds in best.items()}


def numpy_form(geometry: GridGeometry) -> Callable[[DepthScan], object]:
    """The depth grid as numpy computed it before the compiled kernel (no detections)."""
    centres = CellCentres(geometry)
    mass_of = np.zeros(8, dtype=np.float32)
    mass_of[3] = mass_of[4] = 0.9

    def grid(scan: DepthScan) -> object:
        table, _ = beam_table(scan, scan.range_max)
        pose = scan.pose
        first = pose.yaw + float(scan.angles[0])
        window = centres.window(
            sector_bounds(pose.x, pose.y, first - table.lead, table.width, scan.range_max)
        )
        dx, dy = centres.offsets(window, pose.x, pose.y)
        phi = angle_from(np.arctan2(dy, dx), first, table.lead)
        seen, _ = depth_verdict(table, np.hypot(dx, dy), phi, geometry.resolution)
        focal = np.full(geometry.shape, OMEGA, dtype=np.uint8)
        focal[window] = seen
        mass = np.zeros(geometry.shape, dtype=np.float32)
        mass[window] = mass_of[seen]
        return focal, mass

    return grid


def per_cell_kernel(
    geometry: GridGeometry, *, trigonometry_only: bool = False
) -> Callable[[DepthScan], object]:
    """The depth grid as the model made it before the even-beam kernel (no detections).

    Each window cell's ``np.hypot`` and ``np.arctan2`` into kept scratch, then
    ``depth_window``; with ``trigonometry_only``, the two numpy calls alone.
    """
    centres = CellCentres(geometry)
    mass_of = np.zeros(8, dtype=np.float32)
    mass_of[3] = mass_of[4] = 0.9
    r_buffer = np.empty(geometry.rows * geometry.cols)
    bearing_buffer = np.empty_like(r_buffer)

    def grid(scan: DepthScan) -> object:
        table, _ = beam_table(scan, scan.range_max)
        pose = scan.pose
        first = pose.yaw + float(scan.angles[0])
        window = centres.window(
            sector_bounds(pose.x, pose.y, first - table.lead, table.width, scan.range_max)
        )
        dx, dy = centres.offsets(window, pose.x, pose.y)
        h, w = dy.shape[0], dx.shape[1]
        r = r_buffer[: h * w].reshape(h, w)
        bearing = bearing_buffer[: h * w].reshape(h, w)
        np.hypot(dx, dy, out=r)
        np.arctan2(dy, dx, out=bearing)
        if trigonometry_only:
            return r, bearing
        focal = np.full(geometry.shape, OMEGA, dtype=np.uint8)
        mass = np.zeros(geometry.shape, dtype=np.float32)
        depth_window(
            r,
            bearing,
            table.z,
            table.free_limit,
            math.remainder(first, math.tau),
            -table.lead - ANGLE_TOLERANCE,
            float(table.step or 0.0),
            table.full_circle,
            table.reach - ANGLE_TOLERANCE,
            False,  # noqa: FBT003 - a single beam? (numba: positional only)
            table.max_range + LENGTH_TOLERANCE,
            geometry.resolution / 2.0 + LENGTH_TOLERANCE,
            mass_of,
            focal[window],
            mass[window],
            np.empty((h, w), dtype=np.bool_),
        )
        return focal, mass

    return grid


def corridor_scans(count: int) -> list[DepthScan]:
    """The first ``count`` depth scans of ``sample_data/corridor.mcap``, as evlog reads them."""
    with open_recording(CORRIDOR) as source:
        scans = []
        for frame in frames(source, load_config().recording):
            scans.append(frame.depth)
            if len(scans) == count:
                break
    return scans


def compared(geometry: GridGeometry, scans: list[DepthScan], repeats: int) -> dict[str, float]:
    """The model, the forms it replaced, a copy of its output, and the model standing still."""
    video = VideoDepthModel(geometry)
    still = VideoDepthModel(geometry)
    old = numpy_form(geometry)
    before = per_cell_kernel(geometry)
    floor = per_cell_kernel(geometry, trigonometry_only=True)
    nobody = HumanDetections()
    focal = np.full(geometry.shape, OMEGA, dtype=np.uint8)
    mass = np.zeros(geometry.shape, dtype=np.float32)
    focal_to, mass_to = np.empty_like(focal), np.empty_like(mass)
    fixed = [
        DepthScan(
            Pose2D(0.3, 0.2, 0.1), s.angles, s.ranges, 0.05, RANGE_MAX, s.angle_min, s.angle_max
        )
        for s in scans
    ]
    video.grid(scans[0], nobody)
    still.grid(fixed[0], nobody)

    def copy(_: int) -> None:
        np.copyto(focal_to, focal)
        np.copyto(mass_to, mass)

    return _best_cpu_ms(
        {
            "model": lambda t: video.grid(scans[t], nobody),
            "numpy form": lambda t: old(scans[t]),
            "per-cell kernel (before)": lambda t: before(scans[t]),
            "its hypot + arctan2 alone": lambda t: floor(scans[t]),
            "copy of the output": copy,
            "model, sensor standing still": lambda t: still.grid(fixed[t], nobody),
        },
        repeats,
    )


def main(repeats: int = 30) -> dict[str, float]:
    """Measure and print; return the figures (milliseconds per frame)."""
    geometry = centred_geometry(400)
    video = VideoDepthModel(geometry)
    humans = HumanDetections(np.array([[1.5, 0.3], [-2.0, 2.5]]))
    audio = AudioModel(geometry, AudioParams(cone=20.0))

    def sound(t: int, k: int) -> SoundSources:
        bearings = np.radians([40.0 + t, -100.0])[:k]
        return SoundSources(Pose2D(0.0, 0.0, math.radians(2.0 * t)), bearings, np.ones(k))

    scans = [room_scan(t) for t in range(repeats)]
    uneven = [room_scan(t, uneven=True) for t in range(repeats)]
    camera = [room_scan(t, beams=640, fov=math.radians(45.0)) for t in range(repeats)]
    sounds1 = [sound(t, 1) for t in range(repeats)]
    sounds2 = [sound(t, 2) for t in range(repeats)]
    for scan in scans[:3]:  # warm up
        video.grid(scan, humans)

    xs, ys = geometry.cell_centres()

    def floor(_: int) -> object:
        return np.hypot(xs[np.newaxis, :], ys[:, np.newaxis]), np.arctan2(
            ys[:, np.newaxis], xs[np.newaxis, :]
        )

    big = VideoDepthModel(centred_geometry(2000))
    big_audio = AudioModel(centred_geometry(2000), AudioParams(cone=20.0))
    figures = {
        "video_even_ms": _median_ms(lambda t: video.grid(scans[t], humans), repeats),
        "video_uneven_ms": _median_ms(lambda t: video.grid(uneven[t], humans), repeats),
        "video_camera45_ms": _median_ms(lambda t: video.grid(camera[t], humans), repeats),
        "audio_1_source_ms": _median_ms(lambda t: audio.grid(sounds1[t]), repeats),
        "audio_2_sources_ms": _median_ms(lambda t: audio.grid(sounds2[t]), repeats),
        "floor_hypot_arctan2_ms": _median_ms(floor, repeats),
        "video_2000x2000_ms": _median_ms(lambda t: big.grid(scans[t], humans), 10),
        "audio_2000x2000_ms": _median_ms(lambda t: big_audio.grid(sounds2[t]), 10),
    }
    labels = {
        "video_even_ms": f"video + depth, {BEAMS} beams over 270 deg, 10 m, even",
        "video_uneven_ms": "video + depth, same, uneven beams (search)",
        "video_camera45_ms": "video + depth, 45 deg camera, 640 columns, 10 m",
        "audio_1_source_ms": "audio, one 20 deg cone to the grid's edge",
        "audio_2_sources_ms": "audio, two cones",
        "floor_hypot_arctan2_ms": "floor: hypot + arctan2 over the 400 x 400 cells",
        "video_2000x2000_ms": "video + depth on 2000 x 2000 cells (same 10 m scan)",
        "audio_2000x2000_ms": "audio on 2000 x 2000 cells, two cones to the edge (50 m)",
    }
    print(f"sensor grids, {geometry.rows} x {geometry.cols} cells of {RESOLUTION} m:")
    for key, label in labels.items():
        print(f"  {label:<54} {figures[key]:7.2f} ms/frame")
    # a Hokuyo UTM-30LX as in ../shared/real/corridor_odom_hokuyo.bag: 726 beams over
    # 255 degrees, 30 m, on 800 x 800 cells of 5 cm (the view covers nearly all of it)
    hokuyo = [room_scan(t, beams=726, fov=math.radians(255.0)) for t in range(repeats)]
    corridor = GridGeometry(400, 400, 0.05, 0.0, 0.0)
    for name, grid, laser in (
        ("720 beams over 270 deg, 10 m, 400 x 400 cells", geometry, scans),
        ("726 beams over 255 deg, 10 m, 800 x 800 cells", centred_geometry(800), hokuyo),
        ("corridor's frames, 541 beams, 10 m, 400 x 400", corridor, corridor_scans(repeats)),
    ):
        cpu = compared(grid, laser, repeats)
        print(f"  depth grid, {name} (best CPU ms, interleaved):")
        for key, ms in cpu.items():
            ratio = ms / cpu["copy of the output"]
            print(f"    {key:<34} {ms:7.2f} ms  {ratio:5.1f}x the copy")
            figures[f"{name}: {key}"] = ms
        speedup = cpu["per-cell kernel (before)"] / cpu["model"]
        print(f"    {'model against the kernel before':<34} {speedup:7.2f}x faster")
    return figures


if __name__ == "__main__":
    main()
