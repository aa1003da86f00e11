"""The one-line provenance of a room that the DXF extended data and the SVG description carry."""

from __future__ import annotations

from frinet_cli.core.floorplan import Room


def room_provenance(room: Room) -> str:
    """``source=both; support=0.97``: who proposed the room, and how much of its outline is on scanned walls
    (``support=none`` when the room was never fitted to a scan)."""
    support = "none" if room.support is None else f"{room.support:.4f}"
    return f"source={room.source}; support={support}"
