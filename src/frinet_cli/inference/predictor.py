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

import numpy as np
import shapely
from shapely import Polygon, box

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.core.polygonize import CleanupConfig, polygonize_room
from frinet_cli.core.rooms import RoomSetConfig, resolve_rooms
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
        import torch

        from frinet_cli.model.union import HardUnion

        image = np.asarray(image, dtype=np.float32)
        if image.ndim != 3 or image.shape[0] != self.input_channels:
            raise InputError(f"model expects a [{self.input_channels}, H, W] image, got shape {image.shape}")
        _, height, width = image.shape
        if height != width:
            raise InputError(f"model expects a square image, got {width}x{height}")
        if not np.isfinite(image).all():
            raise InputError("image has non-finite values")
        provenance = {"checkpoint": self.source, "preset": self.preset.name}
        if transform is None:
            transform = ImageTransform(width, height, 1.0, 1.0, 0.0, height - 1.0)
            provenance["units_note"] = "no transform was given: 1 unit = 1 image pixel"

        timings: dict[str, float] = {}
        clock = time.perf_counter()
        decoder = self.model.room_decoder
        with torch.inference_mode():
            tensor = torch.from_numpy(image)[None].to(self.device)
            codes = self.model.room_codes(tensor)
            lines = decoder.line_params(codes.float())
            timings["network"] = time.perf_counter() - clock

            clock = time.perf_counter()
            selection_t = decoder.selection_matrix() > self.gamma
            # The hard union's inside test over the convexes that select at least one line: a column
            # of T below gamma everywhere has no polygon, and would otherwise be inside everywhere.
            used = selection_t.any(dim=0)
            query = _grid(self.config.validity_grid, width, self.device)
            convex = decoder.convex_distances(lines, query)[0][..., used]  # [R, n, used convexes]
            if used.any():
                union = HardUnion(self.gamma)
                inside = union.inside(union.occupancy(convex))
            else:
                inside = convex.new_zeros(convex.shape[:2], dtype=torch.bool)
            selection = selection_t.cpu().numpy()
            lines_np = lines[0].double().cpu().numpy()
            inside_np = inside.cpu().numpy()
            query_px = _grid_pixels(self.config.validity_grid, width)
            timings["validity"] = time.perf_counter() - clock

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
