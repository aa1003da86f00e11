"""The pipeline's input: one floor's images, their pixel <-> metre transform and the scan's evidence.

Every command that predicts builds a :class:`SceneInput` (``predict`` from a scan, a ``.frinet.npz`` or a
density PNG; ``evaluate`` and the benchmarks from a dataset scene) and hands it to
:class:`frinet_cli.inference.pipeline.Pipeline`, so the stages after the input are the same for all.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from frinet_cli.core.evidence import SceneEvidence
from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting.config import ImageEvidenceConfig
from frinet_cli.fitting.image_evidence import image_evidence
from frinet_cli.inference.plan_config import EvidenceSource
from frinet_cli.pointcloud.result import PreprocessResult, model_channels


@dataclass
class SceneInput:
    """Density and wall-height images (H, W) in [0, 1]; ``height`` None where the input has no wall-height
    map (a dataset scene without one); ``evidence``: the scan's, None for an image input."""

    density: np.ndarray
    height: np.ndarray | None
    transform: ImageTransform | None
    evidence: SceneEvidence | None = None
    meta: dict = field(default_factory=dict)
    _image_evidence: SceneEvidence | None = field(default=None, init=False, repr=False, compare=False)

    @classmethod
    def from_preprocess(cls, result: PreprocessResult) -> SceneInput:
        return cls(result.density, result.height, result.transform, result.evidence, result.meta)

    @property
    def storey(self) -> int | None:
        """The storey of its scan this input is (0 = the lowest); None for an input that names none."""
        record = self.meta.get("storey")
        return int(record["index"]) if isinstance(record, dict) and "index" in record else None

    def model_image(self, channels: int, uses_height: bool) -> np.ndarray:
        """The network's ``[channels, H, W]`` input (:func:`frinet_cli.pointcloud.result.model_channels`)."""
        return model_channels(self.density, self.height, channels, uses_height)

    def fused(self) -> np.ndarray:
        """max(density, height): what the previews draw under the rooms."""
        return self.density if self.height is None else np.maximum(self.density, self.height)

    def fitting_evidence(
        self, source: EvidenceSource, config: ImageEvidenceConfig = ImageEvidenceConfig()
    ) -> SceneEvidence | None:
        """What the fitting fits to: the scan's evidence where there is one and ``source`` is ``auto``,
        else the walls the images show. None without a transform (nothing relates pixels to metres)."""
        if self.transform is None:
            return None
        if source is EvidenceSource.auto and self.evidence is not None:
            return self.evidence
        if self._image_evidence is None:  # asked for by the fitting and the plan check: made once
            self._image_evidence = image_evidence(self.density, self.height, self.transform, config=config)
        return self._image_evidence
