"""The floorplan core: rooms and plans in world metres, the pixel/world transform, polygon extraction."""

from frinet_cli.core.floorplan import Floorplan, Room
from frinet_cli.core.transform import ImageTransform

__all__ = ["Floorplan", "ImageTransform", "Room"]
