"""Small synthetic scans built by the tests themselves."""

from __future__ import annotations

import numpy as np
import pytest

# Two rooms side by side (8 x 6 m, 2.6 m high), split at x = 4 by a wall with a 0.9 m door gap.
ROOM_W, ROOM_D, ROOM_H = 8.0, 6.0, 2.6
WALL_XS = (0.0, ROOM_W / 2, ROOM_W)  # walls of constant x, in the room's own frame
WALL_YS = (0.0, ROOM_D)


def box_rooms(
    n: int = 60_000,
    seed: int = 0,
    yaw: float = 0.0,
    offset=(0.0, 0.0, 0.0),
    noise: float = 0.004,
    walls: bool = True,
    clutter: bool = False,
) -> np.ndarray:
    """Points on the floor, ceiling and walls; rotated by ``yaw`` about z, then shifted by ``offset``."""
    rng = np.random.default_rng(seed)
    w, d, h = ROOM_W, ROOM_D, ROOM_H
    quads = [((0, 0, 0), (w, 0, 0), (0, d, 0)), ((0, 0, h), (w, 0, 0), (0, d, 0))]
    if walls:
        quads += [
            ((0, 0, 0), (w, 0, 0), (0, 0, h)), ((0, d, 0), (w, 0, 0), (0, 0, h)),
            ((0, 0, 0), (0, d, 0), (0, 0, h)), ((w, 0, 0), (0, d, 0), (0, 0, h)),
            ((w / 2, 0, 0), (0, d / 2 - 0.45, 0), (0, 0, h)),
            ((w / 2, d / 2 + 0.45, 0), (0, d / 2 - 0.45, 0), (0, 0, h)),
        ]  # fmt: skip
    if clutter:  # a low table: its top and two of its sides
        quads += [
            ((1, 1, 0.75), (1.2, 0, 0), (0, 0.8, 0)), ((1, 1, 0), (1.2, 0, 0), (0, 0, 0.75)),
            ((1, 1.8, 0), (1.2, 0, 0), (0, 0, 0.75)),
        ]  # fmt: skip
    quads = [tuple(np.asarray(v, dtype=np.float64) for v in quad) for quad in quads]
    areas = np.array([np.linalg.norm(np.cross(a, b)) for _, a, b in quads])
    counts = rng.multinomial(n, areas / areas.sum())
    points = np.concatenate(
        [o + rng.random((m, 1)) * a + rng.random((m, 1)) * b for (o, a, b), m in zip(quads, counts, strict=True)]
    )
    points += rng.normal(0.0, noise, points.shape)
    c, s = np.cos(yaw), np.sin(yaw)
    points[:, :2] = points[:, :2] @ np.array([[c, s], [-s, c]])
    return points + np.asarray(offset, dtype=np.float64)


@pytest.fixture(name="box_rooms", scope="session")
def box_rooms_fixture():
    """The scene factory above, with its geometry as attributes (fixtures are how tests share helpers)."""
    box_rooms.wall_xs, box_rooms.wall_ys, box_rooms.height = WALL_XS, WALL_YS, ROOM_H
    return box_rooms


@pytest.fixture(scope="session")
def rooms() -> np.ndarray:
    return box_rooms()
