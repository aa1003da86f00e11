"""Structured3D's room categories, as RoomFormer numbers them in its COCO files.

Ids 0-15 are room types (Structured3D's ``metadata/room_types.txt`` in RoomFormer's ``type2id`` order),
16 is a door and 17 a window; doors and windows are stored as 2-point segments.
"""

from __future__ import annotations

ROOM_TYPES: tuple[str, ...] = (
    "living room",
    "kitchen",
    "bedroom",
    "bathroom",
    "balcony",
    "corridor",
    "dining room",
    "study",
    "studio",
    "store room",
    "garden",
    "laundry room",
    "office",
    "basement",
    "garage",
    "undefined",
)
DOOR_ID = 16
WINDOW_ID = 17
UNDEFINED_ID = ROOM_TYPES.index("undefined")

CATEGORY_IDS: dict[str, int] = {name: i for i, name in enumerate(ROOM_TYPES)} | {"door": DOOR_ID, "window": WINDOW_ID}

STRUCTURED3D_CATEGORIES: list[dict] = [
    {"supercategory": "room", "id": i, "name": name} for name, i in CATEGORY_IDS.items()
]
SCENECAD_CATEGORIES: list[dict] = [{"supercategory": "room", "id": 0, "name": "room"}]


def room_category_id(label: str) -> int:
    """The Structured3D id of a room label; labels outside the 16 types map to ``undefined``."""
    return CATEGORY_IDS.get(label, UNDEFINED_ID) if label not in ("door", "window") else UNDEFINED_ID
