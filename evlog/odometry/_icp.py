"""The compiled parts of the scan matcher: the map's cell index, normals, one alignment.

Points ``(n, 2)`` float64 in metres, poses ``(x, y, yaw)``; the state is
:mod:`evlog.odometry.scan_matching`'s.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled, inline

__all__ = ["align", "cell_index", "scan_normals"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@compiled
def cell_index(
    points: FloatArray, origin_x: float, origin_y: float, cell: float, cols: int, rows: int
) -> tuple[IntArray, IntArray]:
    """``(starts, order)``: the points of cell ``c`` are ``order[starts[c]:starts[c + 1]]``.

    Cell ``c = row * cols + col`` covers ``origin + [col, col + 1) * cell`` in x and
    the same in y (row); every point lies inside the ``rows x cols`` cells.
    """
    n = points.shape[0]
    counts = np.zeros(rows * cols + 1, dtype=np.int64)
    cells = np.empty(n, dtype=np.int64)
    for i in range(n):
        col = int((points[i, 0] - origin_x) / cell)
        row = int((points[i, 1] - origin_y) / cell)
        cells[i] = row * cols + col
        counts[cells[i] + 1] += 1
    starts = np.cumsum(counts)
    fill = starts[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[fill[cells[i]]] = i
        fill[cells[i]] += 1
    return starts, order


@compiled
def scan_normals(points: FloatArray, half_window: int, radius: float) -> FloatArray:
    """The unit normal of the line through each point and its neighbours in beam order.

    The neighbours are the points at most ``half_window`` beams away and ``radius``
    metres from it; the normal is the eigenvector of the smaller eigenvalue of their
    scatter matrix (a total least-squares line). NaN where fewer than three points
    are near, or where they do not lie along a line (the smaller eigenvalue above a
    tenth of the larger: a corner, a leg, clutter), so that such points are left out
    of the map.
    """
    n = points.shape[0]
    normals = np.full((n, 2), np.nan)
    for i in range(n):
        sx = sy = 0.0
        k = 0
        lo, hi = max(0, i - half_window), min(n, i + half_window + 1)
        for j in range(lo, hi):
            dx, dy = points[j, 0] - points[i, 0], points[j, 1] - points[i, 1]
            if dx * dx + dy * dy <= radius * radius:
                sx += points[j, 0]
                sy += points[j, 1]
                k += 1
        if k < 3:
            continue
        mx, my = sx / k, sy / k
        cxx = cxy = cyy = 0.0
        for j in range(lo, hi):
            dx, dy = points[j, 0] - points[i, 0], points[j, 1] - points[i, 1]
            if dx * dx + dy * dy <= radius * radius:
                ex, ey = points[j, 0] - mx, points[j, 1] - my
                cxx += ex * ex
                cxy += ex * ey
                cyy += ey * ey
        # eigenvalues of [[cxx, cxy], [cxy, cyy]]
        half_trace = 0.5 * (cxx + cyy)
        spread = math.sqrt(0.25 * (cxx - cyy) ** 2 + cxy * cxy)
        small, large = half_trace - spread, half_trace + spread
        if large <= 0.0 or small > 0.1 * large:
            continue
        # the eigenvector of ``small``: (cxy, small - cxx), or (small - cyy, cxy)
        ax, ay = cxy, small - cxx
        bx, by = small - cyy, cxy
        if ax * ax + ay * ay < bx * bx + by * by:
            ax, ay = bx, by
        norm = math.sqrt(ax * ax + ay * ay)
        if norm == 0.0:  # an axis-aligned line: cxy == 0
            ax, ay, norm = (1.0, 0.0, 1.0) if cxx < cyy else (0.0, 1.0, 1.0)
        normals[i, 0], normals[i, 1] = ax / norm, ay / norm
    return normals


@inline
def _solve_symmetric(h: FloatArray, g: FloatArray) -> FloatArray:
    """``x`` with ``h x = g``, ``h`` (3, 3) symmetric positive definite, by Cholesky.

    Reads ``h``'s upper triangle (numba's ``linalg.solve`` needs scipy's LAPACK).
    """
    l00 = math.sqrt(h[0, 0])
    l10 = h[0, 1] / l00
    l20 = h[0, 2] / l00
    l11 = math.sqrt(h[1, 1] - l10 * l10)
    l21 = (h[1, 2] - l20 * l10) / l11
    l22 = math.sqrt(h[2, 2] - l20 * l20 - l21 * l21)
    z0 = g[0] / l00
    z1 = (g[1] - l10 * z0) / l11
    z2 = (g[2] - l20 * z0 - l21 * z1) / l22
    x = np.empty(3)
    x[2] = z2 / l22
    x[1] = (z1 - l21 * x[2]) / l11
    x[0] = (z0 - l10 * x[1] - l20 * x[2]) / l00
    return x


@inline
def _nearest(
    wx: float,
    wy: float,
    map_points: FloatArray,
    starts: IntArray,
    order: IntArray,
    index: FloatArray,
    cols: int,
    rows: int,
    reach: float,
) -> int:
    """The map point nearest ``(wx, wy)`` within ``sqrt(reach)``, or -1.

    ``index``: ``(origin_x, origin_y, cell side, cells around to search)``.
    """
    col = math.floor((wx - index[0]) / index[2])
    row = math.floor((wy - index[1]) / index[2])
    around = int(index[3])
    best, nearest = reach, -1
    for r in range(max(row - around, 0), min(row + around + 1, rows)):
        for q in range(max(col - around, 0), min(col + around + 1, cols)):
            cell_id = r * cols + q
            for k in range(starts[cell_id], starts[cell_id + 1]):
                j = order[k]
                dx, dy = wx - map_points[j, 0], wy - map_points[j, 1]
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best, nearest = d2, j
    return nearest


@compiled
def align(
    points: FloatArray,
    map_points: FloatArray,
    map_normals: FloatArray,
    starts: IntArray,
    order: IntArray,
    origin_x: float,
    origin_y: float,
    cell: float,
    cols: int,
    rows: int,
    guess: FloatArray,
    max_distance: float,
    scale: float,
    iterations: int,
    prior: float,
) -> tuple[FloatArray, int, float]:
    """``(pose, matched, weight)``: the pose that puts ``points`` on the map's lines.

    Point-to-line ICP (Censi 2008, PL-ICP's metric): each point, placed with the
    current pose, pairs with its nearest map point within ``max_distance`` (searched in
    the cells around its own, as many as that distance spans), and the pose minimises
    the sum of ``w * (n . (R p + t - q))**2`` over the pairs, ``n`` the map point's
    normal, plus ``prior * (sum of w) * |pose - guess|**2``. Each step is one
    Gauss-Newton step on ``(x, y, yaw)``; ``w`` is the Geman-McClure weight
    ``(s**2 / (s**2 + r**2))**2`` of the residual ``r`` with scale ``s`` (as in
    KISS-ICP), so that points on a moving person, far off every line, weigh next to
    nothing. Stops when a step moves less than 0.1 mm and 1e-5 rad. ``matched``: the
    pairs of the last step; ``weight``: the sum of their weights.
    """
    x, y, yaw = guess[0], guess[1], guess[2]
    matched = 0
    total = 0.0
    reach = max_distance * max_distance
    index = np.array([origin_x, origin_y, cell, math.ceil(max_distance / cell)])
    s2 = scale * scale
    for _ in range(iterations):
        c, s = math.cos(yaw), math.sin(yaw)
        h = np.zeros((3, 3))  # the upper triangle of J^T W J
        g = np.zeros(3)  # J^T W r
        matched = 0
        total = 0.0
        for i in range(points.shape[0]):
            # the point placed with the current pose; d(R p + t)/d yaw = (-ry, rx)
            rx = c * points[i, 0] - s * points[i, 1]
            ry = s * points[i, 0] + c * points[i, 1]
            wx, wy = rx + x, ry + y
            j = _nearest(wx, wy, map_points, starts, order, index, cols, rows, reach)
            if j < 0:
                continue
            nx, ny = map_normals[j, 0], map_normals[j, 1]
            residual = nx * (wx - map_points[j, 0]) + ny * (wy - map_points[j, 1])
            ratio = s2 / (s2 + residual * residual)
            w = ratio * ratio
            j0, j1, j2 = nx, ny, -nx * ry + ny * rx
            h[0, 0] += w * j0 * j0
            h[0, 1] += w * j0 * j1
            h[0, 2] += w * j0 * j2
            h[1, 1] += w * j1 * j1
            h[1, 2] += w * j1 * j2
            h[2, 2] += w * j2 * j2
            g[0] += w * j0 * residual
            g[1] += w * j1 * residual
            g[2] += w * j2 * residual
            matched += 1
            total += w
        if matched < 3:
            break
        # the prior (yaw in radians weighs as metres): a corridor's length is not
        # constrained by its walls, and the pose along it then stays near the guess
        weight = prior * total + 1e-9
        for d in range(3):
            h[d, d] += weight
        g[0] += weight * (x - guess[0])
        g[1] += weight * (y - guess[1])
        g[2] += weight * (yaw - guess[2])
        step = _solve_symmetric(h, g)
        x, y, yaw = x - step[0], y - step[1], yaw - step[2]
        if abs(step[0]) + abs(step[1]) < 1e-4 and abs(step[2]) < 1e-5:
            break
    pose = np.empty(3)
    pose[0], pose[1], pose[2] = x, y, yaw
    return pose, matched, total
