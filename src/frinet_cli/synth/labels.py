"""Room labels from a cell's size, shape and neighbours, roughly as flats are laid out.

The largest room is the living room, corridor and balcony strips are what they are, small rooms are bathrooms and
store rooms, a long narrow room on the facade is a balcony, one medium room next to the living room is
the kitchen, and the rest are mostly bedrooms. Labels are Structured3D's room types.
"""

from __future__ import annotations

import numpy as np
from shapely import Polygon

_SINGLE_ROOM = ("living room", "bedroom", "office", "study", "kitchen", "studio", "bathroom", "store room")
_SINGLE_WEIGHTS = (0.24, 0.24, 0.14, 0.08, 0.08, 0.08, 0.08, 0.06)


def assign_labels(
    rng: np.random.Generator,
    polygons: list[Polygon],
    kinds: list[str],
    neighbours: list[set[int]],
    facade_length: list[float],
) -> list[str]:
    n = len(polygons)
    labels: list[str | None] = [k if k in ("corridor", "balcony") else None for k in kinds]
    if n == 1 and kinds[0] == "room":
        weights = np.array(_SINGLE_WEIGHTS)
        if polygons[0].area < 8:  # a small single room is rarely a living room
            weights = weights * np.array([0.2, 1, 1, 1, 1, 0.5, 3, 3])
        elif polygons[0].area > 18:  # nor is a large one a bathroom or a store room
            weights = weights * np.array([1.5, 1, 1, 1, 1, 1, 0, 0])
        return [str(rng.choice(_SINGLE_ROOM, p=weights / weights.sum()))]
    free = sorted((i for i in range(n) if labels[i] is None), key=lambda i: -polygons[i].area)
    if not free:
        return [str(label) for label in labels]
    living = free.pop(0)
    labels[living] = "living room" if rng.random() < 0.92 else str(rng.choice(["studio", "office"]))

    for i in list(free):
        if _is_balcony_shaped(polygons[i]) and facade_length[i] > 2.0 and rng.random() < 0.7:
            labels[i] = "balcony"
            free.remove(i)

    small = [i for i in free if polygons[i].area < 7.5]
    n_bath = 0
    for i in sorted(small, key=lambda i: polygons[i].area):
        if n_bath < (1 if n < 6 else 2) and rng.random() < 0.85:
            labels[i] = "bathroom"
            n_bath += 1
        else:
            labels[i] = str(rng.choice(["store room", "laundry room", "bathroom"], p=[0.5, 0.3, 0.2]))
        free.remove(i)
    if n_bath == 0 and len(free) >= 3:  # every flat of some size has a bathroom
        i = min(free, key=lambda i: polygons[i].area)
        labels[i] = "bathroom"
        free.remove(i)

    if free and n >= 3:
        near_living = [i for i in free if i in neighbours[living] and polygons[i].area < 16]
        pool = near_living or [i for i in free if polygons[i].area < 16] or free
        kitchen = pool[rng.integers(len(pool))]
        labels[kitchen] = "kitchen"
        free.remove(kitchen)

    if len(free) >= 3 and rng.random() < 0.35:
        near_living = [i for i in free if i in neighbours[living]]
        if near_living:
            dining = near_living[rng.integers(len(near_living))]
            labels[dining] = "dining room"
            free.remove(dining)

    for i in free:
        labels[i] = str(rng.choice(["bedroom", "study", "office", "undefined"], p=[0.78, 0.13, 0.05, 0.04]))
    return [str(label) for label in labels]


def _is_balcony_shaped(polygon: Polygon) -> bool:
    rect = polygon.minimum_rotated_rectangle
    coords = np.asarray(rect.exterior.coords)
    sides = sorted(np.linalg.norm(np.diff(coords[:3], axis=0), axis=1))
    return sides[0] < 2.6 and sides[1] > 2.2 * sides[0] and polygon.area < 14
