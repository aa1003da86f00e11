"""Run a trained FRI-Net on one image and turn its lines and selection matrix into rooms.

The official inference evaluates every room's occupancy on the dense 256^2 grid (65,536 points x 768
lines x 20 rooms: most of its 5 s per scene on a CPU) and then traces polygons from that grid. The
polygons depend only on the lines and the binarised T, so here they are built exactly from those
(:func:`frinet_cli.core.polygonize.polygonize_room`); the occupancy is evaluated on a coarse grid only
for the valid-room test and the room score.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
import shapely
from shapely import Polygon, box

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.core.polygonize import CleanupConfig, polygonize_room
from frinet_cli.core.rooms import RoomSetConfig, resolve_rooms
from frinet_cli.data.augment import Augmentation, augment_image, restore_points
from frinet_cli.errors import ConfigError, InputError

BUNDLED_MODEL = "frinet-cpu.pt"


class PhaseSwitchWarning(UserWarning):
    """A checkpoint of a soft-union phase is decoded with the hard union, as only phase 2 is trained for."""


def bundled_checkpoint() -> Path | None:
    """The checkpoint shipped inside the package, if this build has one."""
    path = Path(str(resources.files("frinet_cli") / "models" / BUNDLED_MODEL))
    return path if path.is_file() else None


@dataclass(frozen=True)
class InferenceConfig:
    """Post-processing knobs. Areas are in pixels of the input image."""

    gamma: float | None = None          # T binarisation and inside threshold; None = the model's (0.01)
    boundary_level: float | None = None  # the line level drawn as the outline; None = the model's
    validity_grid: int = 64             # coarse grid per axis for the valid-room test and scores
    min_score: float = 0.0              # rooms scoring below are dropped
    cleanup: CleanupConfig = field(default_factory=CleanupConfig)
    rooms: RoomSetConfig = field(default_factory=RoomSetConfig)


@dataclass
class Prediction:
    """One image's result: the plan in metres and the same rooms in pixels of the input image."""

    floorplan: Floorplan
    pixel_polygons: list[np.ndarray]
    timings: dict[str, float]


@runtime_checkable
class RoomPredictor(Protocol):
    """What the pipeline asks of a network (:class:`Predictor`, or a stand-in such as a cache or a test's
    fake): its input geometry, its rooms on one image, and its rooms on turned or mirrored copies."""

    @property
    def input_channels(self) -> int: ...

    @property
    def uses_height(self) -> bool: ...

    def predict_image(self, image: np.ndarray, transform: ImageTransform | None = None) -> Prediction: ...

    def other_views(self, image: np.ndarray, transform: ImageTransform | None, views: int) -> list[list[Room]]: ...


def _label_for(index: int) -> str:
    return f"room {index + 1}"


class Predictor:
    """A loaded model plus the post-processing; reusable across images."""

    def __init__(self, model, preset, device, config: InferenceConfig = InferenceConfig(), source: str = ""):
        self.model = model.eval()
        self.preset = preset
        self.device = device
        self.config = config
        self.source = source
        self.gamma = config.gamma if config.gamma is not None else preset.model.gamma
        level = config.boundary_level
        self.boundary_level = level if level is not None else preset.model.boundary_level

    @classmethod
    def from_checkpoint(
        cls, path: str | Path | None = None, device: str = "auto", config: InferenceConfig = InferenceConfig()
    ) -> Predictor:
        from frinet_cli.checkpoints import load_checkpoint
        from frinet_cli.devices import resolve_device
        from frinet_cli.model.union import HardUnion

        if path is None:
            path = bundled_checkpoint()
            if path is None:
                raise ConfigError("this build has no bundled model; pass --checkpoint (train one with 'frinet train')")
        device = resolve_device(device)
        model, preset, _state = load_checkpoint(path, device=device)
        if not isinstance(model.union, HardUnion):
            # Phase 0/1 checkpoints still decode (the hard union is the same lines and T), but say so.
            warnings.warn(f"{path}: a phase-0/1 checkpoint (the {model.union.name} union); "
                          "decoding it with the hard union of phase 2", PhaseSwitchWarning, stacklevel=2)
            model.set_phase(model.lines, HardUnion.name)
        return cls(model, preset, device, config, source=str(path))

    @property
    def input_channels(self) -> int:
        return self.preset.model.in_channels

    @property
    def uses_height(self) -> bool:
        """False for a model trained on density alone: its input must not contain the height map."""
        return self.preset.model.use_height

    def predict_image(self, image: np.ndarray, transform: ImageTransform | None = None) -> Prediction:
        """``image`` [C, H, W] float in [0, 1] with C = ``input_channels``; ``transform`` maps its
        pixels to metres (without one, 1 pixel = 1 m and the plan says so in its provenance)."""
        image = self._checked(image)
        _, height, width = image.shape
        provenance = {"checkpoint": self.source, "preset": self.preset.name}
        if transform is None:
            transform = _pixel_frame(width)
            provenance["units_note"] = "no transform was given: 1 unit = 1 image pixel"
        timings: dict[str, float] = {}
        decoded = self._decode(image[None], timings)
        return self._prediction(decoded, 0, width, height, transform, provenance, timings)

    def other_views(self, image: np.ndarray, transform: ImageTransform | None, views: int) -> list[list[Room]]:
        """The network's rooms (world metres) on the first ``views - 1`` turned or mirrored copies of
        ``image`` (:data:`SYMMETRIES`), mapped back onto the image: more proposals for the fitting, which
        counts how many views draw each room. The image itself (``predict_image``) is not repeated; the
        copies go through the network as one batch. ``transform`` as for ``predict_image``."""
        if not 1 <= views <= len(SYMMETRIES):
            raise ConfigError(f"views must be 1 to {len(SYMMETRIES)}, got {views}")
        if views == 1:
            return []
        image = self._checked(image)
        size = image.shape[-1]
        batch = np.stack([augment_image(symmetry, image) for symmetry in SYMMETRIES[1:views]])
        decoded = self._decode(batch, {})
        pixel_frame = _pixel_frame(size)
        transform = transform if transform is not None else pixel_frame
        out = []
        for index, symmetry in enumerate(SYMMETRIES[1:views]):
            turned = self._prediction(decoded, index, size, size, pixel_frame, {}, {})
            rooms = []
            for ring, room in zip(turned.pixel_polygons, turned.floorplan.rooms):
                world = Polygon(transform.pixel_to_world(restore_points(symmetry, ring, size, size)))
                rooms.append(Room(world, id=len(rooms), label=_label_for(len(rooms)), score=room.score))
            out.append(rooms)
        return out

    def _checked(self, image: np.ndarray) -> np.ndarray:
        image = np.asarray(image, dtype=np.float32)
        if image.ndim != 3 or image.shape[0] != self.input_channels:
            raise InputError(f"model expects a [{self.input_channels}, H, W] image, got shape {image.shape}")
        _, height, width = image.shape
        if height != width:
            raise InputError(f"model expects a square image, got {width}x{height}")
        if not np.isfinite(image).all():
            raise InputError("image has non-finite values")
        return image

    def _decode(self, images: np.ndarray, timings: dict[str, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """[B, C, H, W] -> each image's lines [B, R, lines, 3], T binarised, and each room's inside test
        on the coarse grid [B, R, n]."""
        import torch

        from frinet_cli.model.union import HardUnion

        clock = time.perf_counter()
        decoder = self.model.room_decoder
        width = images.shape[-1]
        with torch.inference_mode():
            tensor = torch.from_numpy(np.ascontiguousarray(images)).to(self.device)
            codes = self.model.room_codes(tensor)
            lines = decoder.line_params(codes.float())
            timings["network"] = time.perf_counter() - clock

            clock = time.perf_counter()
            selection_t = decoder.selection_matrix() > self.gamma
            # The hard union's inside test over the convexes that select at least one line: a column
            # of T below gamma everywhere has no polygon, and would otherwise be inside everywhere.
            used = selection_t.any(dim=0)
            query = _grid(self.config.validity_grid, width, self.device)
            union = HardUnion(self.gamma)
            inside = []
            for one in lines.split(1):  # one image at a time: the batch's distance tensor outgrows the caches
                convex = decoder.convex_distances(one, query)[..., used]  # [1, R, n, used convexes]
                if used.any():
                    inside.append(union.inside(union.occupancy(convex)))
                else:
                    inside.append(convex.new_zeros(convex.shape[:3], dtype=torch.bool))
            decoded = (lines.double().cpu().numpy(), selection_t.cpu().numpy(), torch.cat(inside).cpu().numpy())
            timings["validity"] = time.perf_counter() - clock
        return decoded

    def _prediction(self, decoded, index: int, width: int, height: int, transform: ImageTransform,
                    provenance: dict, timings: dict[str, float]) -> Prediction:  # fmt: skip
        """Image ``index`` of a decoded batch as exact polygons, made disjoint, in pixels and metres."""
        lines_all, selection, inside_all = decoded
        lines_np, inside_np = lines_all[index], inside_all[index]
        query_px = _grid_pixels(self.config.validity_grid, width)
        clock = time.perf_counter()
        frame = box(-0.5, -0.5, width - 0.5, height - 0.5)
        candidates, scores = [], []
        for slot in np.flatnonzero(inside_np.any(axis=1)):
            room = polygonize_room(lines_np[slot], selection, width, cleanup=self.config.cleanup,
                                   level=self.boundary_level)
            if room is None:
                continue
            polygon = room.pixel.intersection(frame)
            if polygon.geom_type != "Polygon" or polygon.area < self.config.rooms.min_room_area_px:
                continue
            score = _agreement(polygon, query_px, inside_np[slot])
            if score < self.config.min_score:
                continue
            candidates.append(polygon)
            scores.append(score)
        timings["polygons"] = time.perf_counter() - clock

        clock = time.perf_counter()
        kept = resolve_rooms(candidates, scores, self.config.rooms, self.config.cleanup)
        rooms, pixel_polygons = [], []
        for new_id, (index, polygon) in enumerate(kept):
            ring = np.asarray(polygon.exterior.coords)[:-1]
            pixel_polygons.append(ring)
            world = Polygon(transform.pixel_to_world(ring))
            rooms.append(Room(world, id=new_id, label=_label_for(new_id), score=round(scores[index], 4)))
        timings["rooms"] = time.perf_counter() - clock
        plan = Floorplan(rooms=rooms, transform=transform, provenance=provenance)
        return Prediction(floorplan=plan, pixel_polygons=pixel_polygons, timings=timings)


# The square's eight symmetries, in the order ``views`` takes them: the image itself, its mirrors left to
# right, top to bottom and both (a half turn), then the transposes of those four.
SYMMETRIES = (
    Augmentation(), Augmentation(hflip=True), Augmentation(vflip=True), Augmentation(hflip=True, vflip=True),
    Augmentation(hflip=True, quarter_turns=1), Augmentation(hflip=True, vflip=True, quarter_turns=1),
    Augmentation(quarter_turns=1), Augmentation(vflip=True, quarter_turns=1),
)  # fmt: skip


def _pixel_frame(size: int) -> ImageTransform:
    """1 unit = 1 pixel of a ``size`` x ``size`` image, y up."""
    return ImageTransform(size, size, 1.0, 1.0, 0.0, size - 1.0)


def _grid_pixels(n: int, size: int) -> np.ndarray:
    """Pixel centres of an n x n sub-grid of a size x size image, (x, y) with x fastest."""
    stride = size / n
    coords = (np.arange(n) + 0.5) * stride - 0.5
    xs, ys = np.meshgrid(coords, coords)
    return np.stack([xs.ravel(), ys.ravel()], axis=1)


def _grid(n: int, size: int, device):
    import torch

    from frinet_cli.core.transform import pixel_to_query

    return torch.from_numpy(pixel_to_query(_grid_pixels(n, size), size)).float().to(device)


def _agreement(polygon: Polygon, query_px: np.ndarray, inside: np.ndarray) -> float:
    """How well the exact polygon agrees with the network's own occupancy on the coarse grid (IoU)."""
    in_polygon = shapely.contains_xy(polygon, query_px[:, 0], query_px[:, 1])
    union = np.count_nonzero(in_polygon | inside)
    return float(np.count_nonzero(in_polygon & inside) / union) if union else 0.0
