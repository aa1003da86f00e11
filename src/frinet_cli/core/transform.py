"""The exact map between world metres and image pixels.

Frames, fixed once for the whole project:

* **World**: metres, right-handed, z up, in the scan's own frame (after unit conversion and, for y-up
  scans, the axis swap the reader records). Only x and y matter for a floorplan.
* **Image**: H rows x W columns. A pixel coordinate is ``(x, y)`` with x = column and y = row, origin at
  the top-left, y pointing down (so world y flips). Integer coordinates are pixel *centres*: pixel
  ``(i, j)`` covers ``[i - 0.5, i + 0.5] x [j - 0.5, j + 0.5]`` and the image spans
  ``[-0.5, W - 0.5] x [-0.5, H - 0.5]``.
* **Decoder query space** (inside the model only): ``p -> (p + 0.5) / W - 0.5`` per axis, so the image
  spans ``[-0.5, 0.5]``; see :func:`pixel_to_query` and :func:`query_to_pixel`.

World -> pixel is: rotate by ``yaw`` about the world origin (this is what makes the main walls
axis-aligned), then scale and offset per axis with the y flip::

    u, v = R(yaw) @ (X, Y)
    x = scale_x * u + offset_x
    y = -scale_y * v + offset_y

``scale_x == scale_y`` for the default aspect-preserving projection; they differ only in the
``--stretch`` mode that reproduces RoomFormer's per-axis scaling.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass

import numpy as np

from frinet_cli.errors import FormatError


@dataclass(frozen=True)
class ImageTransform:
    """World metres <-> image pixels. ``scale_*`` are pixels per metre, ``yaw`` radians."""

    width: int
    height: int
    scale_x: float
    scale_y: float
    offset_x: float
    offset_y: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        values = (self.scale_x, self.scale_y, self.offset_x, self.offset_y, self.yaw)
        if self.width <= 0 or self.height <= 0:
            raise FormatError(f"image transform needs a positive size, got {self.width}x{self.height}")
        if not all(math.isfinite(v) for v in values) or self.scale_x <= 0 or self.scale_y <= 0:
            raise FormatError(f"image transform has non-finite or non-positive values: {values}")

    @property
    def metres_per_pixel(self) -> float:
        """Mean pixel size in metres (exact when the scale is isotropic)."""
        return 2.0 / (self.scale_x + self.scale_y)

    @classmethod
    def fit(
        cls,
        xy_min: tuple[float, float],
        xy_max: tuple[float, float],
        size: int | tuple[int, int] = 256,
        margin: float = 0.1,
        yaw: float = 0.0,
        stretch: bool = False,
    ) -> ImageTransform:
        """Fit a box given in the *rotated* frame (u, v) into the image.

        ``margin`` is the fraction of the box's extent added on every side (RoomFormer uses 0.1). With
        ``stretch`` each axis is scaled independently to fill the image, as RoomFormer does; otherwise
        the larger extent decides one isotropic scale and the box is centred.
        """
        width, height = (size, size) if isinstance(size, int) else size
        (u0, v0), (u1, v1) = xy_min, xy_max
        du, dv = max(u1 - u0, 1e-9), max(v1 - v0, 1e-9)
        u0, u1 = u0 - margin * du, u1 + margin * du
        v0, v1 = v0 - margin * dv, v1 + margin * dv
        sx, sy = width / (u1 - u0), height / (v1 - v0)
        if not stretch:
            sx = sy = min(sx, sy)
        cu, cv = (u0 + u1) / 2, (v0 + v1) / 2
        # Centre of the box lands on the image centre, (W - 1) / 2 in pixel-centre coordinates.
        offset_x = (width - 1) / 2 - sx * cu
        offset_y = (height - 1) / 2 + sy * cv
        return cls(width, height, sx, sy, offset_x, offset_y, yaw)

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=np.float64)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        u = c * xy[..., 0] - s * xy[..., 1]
        v = s * xy[..., 0] + c * xy[..., 1]
        return np.stack([self.scale_x * u + self.offset_x, -self.scale_y * v + self.offset_y], axis=-1)

    def pixel_to_world(self, px: np.ndarray) -> np.ndarray:
        px = np.asarray(px, dtype=np.float64)
        u = (px[..., 0] - self.offset_x) / self.scale_x
        v = (self.offset_y - px[..., 1]) / self.scale_y
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.stack([c * u + s * v, -s * u + c * v], axis=-1)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> ImageTransform:
        try:
            return cls(
                width=int(data["width"]),
                height=int(data["height"]),
                scale_x=float(data["scale_x"]),
                scale_y=float(data["scale_y"]),
                offset_x=float(data["offset_x"]),
                offset_y=float(data["offset_y"]),
                yaw=float(data.get("yaw", 0.0)),
            )
        except KeyError as exc:
            raise FormatError(f"not an image transform (no {exc.args[0]!r})") from None
        except (TypeError, ValueError, OverflowError):
            raise FormatError("not an image transform (its members must be numbers)") from None

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> ImageTransform:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FormatError(
                f"image transform is not JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
            ) from None
        if not isinstance(data, dict):
            raise FormatError("image transform must be a JSON object")
        return cls.from_dict(data)


def pixel_to_query(px, size: int | tuple[int, int]):
    """Pixel coordinates -> the decoder's normalised query coordinates ``(p + 0.5) / size - 0.5``.

    ``size`` is the image's width (square) or ``(width, height)``. A torch tensor (the model's queries)
    is mapped in its own dtype and device, anything else as a float64 numpy array.
    """
    if hasattr(px, "new_tensor"):  # torch, without importing it here
        return (px + 0.5) / px.new_tensor(size) - 0.5
    return (np.asarray(px, dtype=np.float64) + 0.5) / np.asarray(size, dtype=np.float64) - 0.5


def query_to_pixel(q: np.ndarray, size: int) -> np.ndarray:
    """Exact inverse of :func:`pixel_to_query`."""
    return (np.asarray(q, dtype=np.float64) + 0.5) * size - 0.5
