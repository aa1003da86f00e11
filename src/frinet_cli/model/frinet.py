"""FRI-Net: backbone + deformable transformer -> m room codes -> room-wise implicit decoder.

Resolution: the model always takes ``config.image_size`` (the backbone sees it, or with ``space_to_depth``
f an image_size / f grid of f² channels per input channel). A larger input is reduced by area averaging
(box filter: exact block means for integer factors such as 256 -> 128), a smaller one enlarged
bilinearly with ``align_corners=False``; both keep the image extent [-0.5, W - 0.5] fixed, so pixel
centres stay where the project's frame convention puts them. Query points are given in pixel coordinates of the *input*
image and mapped to query space with that image's own width/height, ``q = (p + 0.5) / W - 0.5``, so
the decoder's lines are the same whatever resolution the image came in at.
"""

from __future__ import annotations

import dataclasses

import torch
import torch.nn.functional as F
from torch import nn

from frinet_cli.core.transform import pixel_to_query
from frinet_cli.errors import ConfigError
from frinet_cli.model.backbone import Backbone, stem_for_space_to_depth
from frinet_cli.model.config import LINE_SETS, ModelConfig
from frinet_cli.model.position_encoding import sine_map_encoding
from frinet_cli.model.room_decoder import RoomDecoder
from frinet_cli.model.transformer import DeformableTransformer
from frinet_cli.model.union import RoomUnion, SoftUnion, get_union


def resize_images(images: torch.Tensor, size: int) -> torch.Tensor:
    """[B, C, H, W] -> [B, C, size, size]: area averaging to shrink, bilinear to enlarge."""
    if images.shape[-1] >= size and images.shape[-2] >= size:
        return F.interpolate(images, size=(size, size), mode="area")
    return F.interpolate(images, size=(size, size), mode="bilinear", align_corners=False)


def _projection(in_channels: int, d: int, stride: int) -> nn.Sequential:
    kernel = 1 if stride == 1 else 3
    conv = nn.Conv2d(in_channels, d, kernel_size=kernel, stride=stride, padding=kernel // 2)
    nn.init.xavier_uniform_(conv.weight, gain=1)
    nn.init.constant_(conv.bias, 0)
    return nn.Sequential(conv, nn.GroupNorm(32, d))


class FRINet(nn.Module):
    def __init__(self, config: ModelConfig):
        super().__init__()
        config.validate()
        self.config = config
        d = config.d_model
        self.backbone = Backbone(config)
        channels = self.backbone.out_channels
        projections = [_projection(c, d, 1) for c in channels]
        # Extra levels: the first on the raw last-stage output (official), the next ones on the previous.
        projections += [_projection(channels[-1] if i == 0 else d, d, 2) for i in range(config.extra_levels)]
        self.input_proj = nn.ModuleList(projections)
        self.transformer = DeformableTransformer(config)
        self.room_decoder = RoomDecoder(config.room_code_dim, config.line_mlp_hidden,
                                        config.lines_per_family, config.convexes)
        self.lines = "axis"
        self.union: RoomUnion = SoftUnion()
        self.set_phase("axis", SoftUnion.name)

    def set_phase(self, lines: str, union: str) -> None:
        """Switch the line set and union; ``lines="all"`` grows T and W once (never shrinks them).

        Parameters a phase does not use stop requiring gradients, so DDP and the optimizer skip them:
        the diagonal MLP until diagonals are on, W under the hard union.
        """
        if lines not in LINE_SETS:
            raise ConfigError(f"unknown phase lines={lines!r}")
        union = get_union(union, self.config.gamma)
        decoder = self.room_decoder
        if lines == "axis" and decoder.uses_diagonals:
            raise ConfigError("this model already uses diagonal lines; it cannot go back to axis lines only")
        if lines == "all":
            decoder.add_diagonal_lines()
        self.lines, self.union = lines, union
        decoder.diagonal_line_mlp.requires_grad_(lines == "all")
        decoder.merge.requires_grad_(union.uses_merge)

    def with_input(self, config: ModelConfig) -> FRINet:
        """This network, weights and phase, for another input geometry (``image_size``,
        ``space_to_depth``; nothing else may differ). Every stage after the backbone's first conv works
        in normalised coordinates, so the weights carry over; the first conv is spread over the new
        input channels so that, at the same backbone grid, the network computes what it did on the
        image averaged down to that grid."""
        geometry = {"image_size": config.image_size, "space_to_depth": config.space_to_depth}
        if dataclasses.replace(self.config, **geometry) != config:
            raise ConfigError("only the input geometry (image_size, space_to_depth) can change with_input")
        if self.config.space_to_depth not in (1, config.space_to_depth):
            raise ConfigError("only a model without space_to_depth can take it up")
        model = FRINet(config)
        model.set_phase(self.lines, self.union.name)
        state = self.state_dict()
        if config.space_to_depth != self.config.space_to_depth:
            state["backbone.conv1.weight"] = stem_for_space_to_depth(state["backbone.conv1.weight"],
                                                                     config.space_to_depth)
        model.load_state_dict(state)
        return model.to(next(self.parameters()).device)

    @property
    def phase(self) -> dict:
        """The phase as plain data (what a checkpoint stores): ``{"lines": ..., "union": <name>}``."""
        return {"lines": self.lines, "union": self.union.name}

    def room_codes(self, images: torch.Tensor) -> torch.Tensor:
        """[B, C, H, W] in [0, 1] -> room codes [B, m, k * d]."""
        size = self.config.image_size
        if images.shape[-2:] != (size, size):
            images = resize_images(images, size)
        features = self.backbone(images)
        sources = [proj(f) for proj, f in zip(self.input_proj, features)]
        for proj in self.input_proj[len(features):]:
            sources.append(proj(features[-1] if len(sources) == len(features) else sources[-1]))
        positions = [sine_map_encoding(s.shape[2], s.shape[3], self.config.d_model, s) for s in sources]
        decoded = self.transformer(sources, positions)  # [B, Q, d], rooms are consecutive blocks of k
        return decoded.reshape(decoded.shape[0], self.config.num_rooms, self.config.room_code_dim)

    def forward(self, images: torch.Tensor, query_px: torch.Tensor) -> dict:
        """images [B, C, H, W]; query_px [B, n, 2] or [n, 2] pixel coordinates of ``images``.

        Returns ``line_params`` [B, m, L, 3] (query space), ``selection`` [L, C] (block T),
        ``merge`` [C, 1] (None under the hard union), ``convex_blocks``, ``occupancy`` [B, m, n]
        (the union's: soft 1 = inside, hard 0 = inside; ``self.union.inside`` tells), ``room_score``
        [B, m] in [0, 1] (how inside the most inside query point is) and ``phase``.
        """
        height, width = images.shape[-2:]
        codes = self.room_codes(images)
        query = pixel_to_query(query_px.float(), (width, height))
        decoder, union = self.room_decoder, self.union
        with torch.autocast(device_type=images.device.type, enabled=False):
            # The implicit decoder stays in float32: h1 sums many line distances. (Its product with T in
            # bfloat16 was measured on this project's AMX CPU: no faster, the casts cost what AMX saves.)
            lines = decoder.line_params(codes.float())
            convex = decoder.convex_distances(lines, query)
            occupancy = union.occupancy(convex, decoder.merge)
        return {
            "line_params": lines,
            "selection": decoder.selection_matrix(),
            "merge": decoder.merge if union.uses_merge else None,
            "convex_blocks": decoder.convex_blocks(),
            "occupancy": occupancy,
            "room_score": union.room_score(occupancy),
            "phase": self.phase,
        }
