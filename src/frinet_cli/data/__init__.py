"""Floorplan datasets: Structured3D, SceneCAD and frinet's synthetic data, and the training samples.

The file formats (:mod:`~frinet_cli.data.coco`, :mod:`~frinet_cli.data.structured3d`,
:mod:`~frinet_cli.data.scenecad`) need only numpy; :class:`FloorplanDataset` and :func:`collate_rooms`
(:mod:`~frinet_cli.data.dataset`) need torch and are imported on first use.
"""

from __future__ import annotations

__all__ = ["FloorplanDataset", "collate_rooms"]


def __getattr__(name: str):
    if name in __all__:
        from frinet_cli.data import dataset

        return getattr(dataset, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
