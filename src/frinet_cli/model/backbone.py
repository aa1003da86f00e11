"""The CNN backbone: a torchvision ResNet with a 1- or 2-channel stem, returning multi-scale features.

No weights are downloaded: the network starts from torchvision's random initialisation, and
:func:`load_backbone_weights` loads a torchvision-format ImageNet state dict a user already has.
"""

from __future__ import annotations

from pathlib import Path

import torch
import torch.nn.functional as F
import torchvision
from torch import nn
from torchvision.ops import FrozenBatchNorm2d

from frinet_cli.errors import ConfigError
from frinet_cli.model.config import ModelConfig
from frinet_cli.model.tensor_file import load_tensors

_STAGE_CHANNELS = {
    "resnet18": (64, 128, 256, 512),
    "resnet34": (64, 128, 256, 512),
    "resnet50": (256, 512, 1024, 2048),
    "resnet101": (256, 512, 1024, 2048),
}


class Backbone(nn.Module):
    """ResNet stages ``config.feature_layers`` (stage s has stride 2^(s+1)); ``out_channels`` per level."""

    def __init__(self, config: ModelConfig):
        super().__init__()
        norm = FrozenBatchNorm2d if config.backbone_norm == "frozen_bn" else nn.BatchNorm2d
        net = getattr(torchvision.models, config.backbone)(weights=None, norm_layer=norm)
        # The official stem is a fresh bias-free 7x7 conv with the input's channel count.
        net.conv1 = nn.Conv2d(config.backbone_channels, 64, kernel_size=7, stride=2, padding=3, bias=False)
        self.space_to_depth = config.space_to_depth
        self.conv1, self.bn1, self.relu, self.maxpool = net.conv1, net.bn1, net.relu, net.maxpool
        self.stages = nn.ModuleList(getattr(net, f"layer{s}") for s in range(1, max(config.feature_layers) + 1))
        self.feature_layers = tuple(config.feature_layers)
        self.out_channels = tuple(_STAGE_CHANNELS[config.backbone][s - 1] for s in self.feature_layers)
        if config.freeze_stem:
            for module in (self.conv1, self.bn1, self.stages[0]):
                module.requires_grad_(False)
        # Channels-last weights and activations: oneDNN and cuDNN convolutions skip a layout reorder per
        # layer (a fifth of the backbone's time on a CPU). The values and the state dict are the same.
        self.to(memory_format=torch.channels_last)

    def forward(self, images: torch.Tensor) -> list[torch.Tensor]:
        if self.space_to_depth > 1:
            images = F.pixel_unshuffle(images, self.space_to_depth)
        images = images.contiguous(memory_format=torch.channels_last)
        x = self.maxpool(self.relu(self.bn1(self.conv1(images))))
        features = []
        for index, stage in enumerate(self.stages, start=1):
            x = stage(x)
            if index in self.feature_layers:
                features.append(x)
        return features


def stem_for_space_to_depth(weight: torch.Tensor, factor: int) -> torch.Tensor:
    """The first conv's weight [64, C, k, k] for input unshuffled by ``factor``: each channel's kernel
    shared evenly by the ``factor``² channels its pixels become (channels c·factor² to
    (c + 1)·factor² - 1), so that the response is the one to the image averaged down by ``factor``."""
    return weight.repeat_interleave(factor**2, dim=1) / factor**2


def load_backbone_weights(backbone: Backbone, path: str | Path) -> None:
    """Load a torchvision ResNet state dict (``resnet50-*.pth`` etc.) into ``backbone``.

    The RGB stem is summed over its colour channels, so a grey image gives the response the network
    had to a grey RGB image; for 2-channel input that sum is split evenly over both channels. The
    fully connected head is ignored. A file of another architecture is refused with a ConfigError.
    """
    path = Path(path)
    state = load_tensors(path, "backbone weights file")
    if isinstance(state, dict) and "state_dict" in state and isinstance(state["state_dict"], dict):
        state = state["state_dict"]
    if not isinstance(state, dict) or "conv1.weight" not in state:
        raise ConfigError("not a torchvision ResNet state dict (no conv1.weight)", path)
    rgb_stem = state["conv1.weight"]
    in_channels = backbone.conv1.in_channels
    if rgb_stem.ndim != 4 or rgb_stem.shape[1] != 3:
        raise ConfigError(f"conv1.weight has shape {tuple(rgb_stem.shape)}, expected (64, 3, 7, 7)", path)
    stem = rgb_stem.sum(dim=1, keepdim=True) / in_channels
    mapped = {"conv1.weight": stem.repeat(1, in_channels, 1, 1)}
    for key, value in state.items():
        if key.startswith("bn1."):
            mapped[key] = value
        elif key.startswith("layer"):
            stage, rest = key.split(".", 1)
            index = int(stage[len("layer"):]) - 1
            if index < len(backbone.stages):
                mapped[f"stages.{index}.{rest}"] = value
    own = backbone.state_dict()
    expected = {k for k in own if not k.endswith("num_batches_tracked")}
    missing = sorted(expected - set(mapped))
    wrong = sorted(k for k in mapped if k in own and own[k].shape != mapped[k].shape)
    if missing or wrong:
        detail = f"missing {missing[:3]}" if missing else f"shape mismatch at {wrong[:3]}"
        raise ConfigError(f"weights do not fit the configured backbone: {detail}", path)
    backbone.load_state_dict({k: v for k, v in mapped.items() if k in own}, strict=False)
