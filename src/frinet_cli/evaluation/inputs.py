"""What ``evaluate`` is given, checked: the data root before anything runs, and the model inputs (density
and wall-height images) of a dataset scene for the checkpoint path."""

from __future__ import annotations

from pathlib import Path

from frinet_cli.checks import readable_folder
from frinet_cli.core.evidence import read_evidence
from frinet_cli.core.transform import ImageTransform
from frinet_cli.data.folders import read_gray
from frinet_cli.errors import FormatError, InputError, UsageError
from frinet_cli.inference.scene import SceneInput


def dataset_scene(
    density_path: str | Path, height_path: str | Path | None, transform: ImageTransform | None, split: str,
    needs_height: bool = False, with_evidence: bool = True,
) -> SceneInput:
    """A dataset scene as the pipeline's input: its density and wall-height images, its transform, and
    (``with_evidence``) the scan's evidence saved beside the images (``<root>/evidence/<split>/<id>.npz``,
    as ``frinet synth`` writes it), where there is one."""
    if needs_height and height_path is None:
        raise InputError("the model needs a wall-height map (2 channels) and this scene has none", density_path)
    density = read_gray(density_path)
    height = read_gray(height_path) if height_path is not None else None
    if height is not None and height.shape != density.shape:
        raise FormatError(f"height map is {height.shape}, the density map is {density.shape}", height_path)
    evidence = None
    path = Path(density_path).parent.parent / "evidence" / split / f"{Path(density_path).stem}.npz"
    if with_evidence and transform is not None and path.is_file():
        evidence = read_evidence(path, (transform.height, transform.width))
    return SceneInput(density, height, transform, evidence)


def scene_image_paths(
    scene_id: int, file_name: str, split: str, default_image: Path | None, default_height: Path | None,
    images_root: str | Path | None,
) -> tuple[Path, Path | None]:
    """Density and optional height image of a scene: ``images_root`` in the COCO layout when given
    (``<root>/<split>/<name>``, ``<root>/height/<split>/<name>``), else the dataset's own images."""
    if images_root is not None:
        root = Path(images_root)
        density = root / split / file_name
        height = root / "height" / split / file_name
        if not density.is_file():
            raise InputError(f"no input image for scene {scene_id}", density)
        return density, height if height.is_file() else None
    if default_image is None:
        raise InputError(f"scene {scene_id} has no input image in the dataset; pass --images")
    return default_image, default_height


DATA_LAYOUTS = {
    "structured3d": "MonteFloor's montefloor_data: <split>/scene_NNNNN/annotation_3d.json",
    "scenecad": "RoomFormer's SceneCAD folder: annotations/<split>.json, <split>/<id>.png",
    "synthetic": "a folder from 'frinet synth': annotations/<split>.json, <split>/<id>.png",
}


def check_data_root(dataset: str, data_root: str | Path | None, split: str | None = None) -> None:
    """Fail in one short line, before any model is loaded, unless ``data_root`` holds ``dataset``'s ground
    truth for ``split`` and its first scored scene reads (so a folder of garbage is not run scene by scene)."""
    from frinet_cli.evaluation.groundtruth import CocoGroundTruth
    from frinet_cli.evaluation.protocol import get_protocol
    from frinet_cli.evaluation.structured3d import MonteFloorGroundTruth

    protocol = get_protocol(dataset)
    split = split or protocol.default_split
    layout = DATA_LAYOUTS[dataset]
    if data_root is None:
        raise UsageError(f"--dataset {dataset} needs --data-root DIR ({layout})")
    root = readable_folder(data_root, "data root")
    kind = MonteFloorGroundTruth if dataset == "structured3d" else CocoGroundTruth
    try:
        source = kind(root, split, protocol)
    except FormatError:
        raise
    except InputError:  # the layout is not there at all; the reader's own message explains too much
        raise InputError(f"no ground truth for split {split!r} here; expected {layout}", root) from None
    scored = [i for i in source.scene_ids if i not in protocol.excluded_scenes]
    if not scored:
        raise InputError(f"split {split!r} has no scene to score", root)
    source.load(scored[0])
