"""Multi-scale deformable attention (Deformable-DETR) in pure PyTorch, the same code on CPU and GPU.

The sampling is bilinear with ``align_corners=False`` and zero padding, the reference the official CUDA
kernel is tested against, computed one of two ways with the same result:

* ``grid_sample`` per level (:func:`ms_deform_attn`), for large feature maps;
* one matrix product per image and head (:func:`ms_deform_attn_dense`): every sampling point's four
  bilinear weights, times its attention weight, scattered into a [queries, tokens] matrix. At the
  ``cpu`` preset's 340 tokens this is several times cheaper than ``grid_sample``, whose backward
  scatters one point at a time on a CPU, and its product runs in bfloat16 under autocast.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def ms_deform_attn(value: torch.Tensor, shapes: list[tuple[int, int]], locations: torch.Tensor,
                   weights: torch.Tensor) -> torch.Tensor:
    """value [N, S, heads, dh]; locations [N, Lq, heads, levels, points, 2] in [0, 1] (x, y);
    weights [N, Lq, heads, levels, points] -> [N, Lq, heads * dh]."""
    n, _, heads, dh = value.shape
    _, lq, _, levels, points, _ = locations.shape
    per_level = value.split([h * w for h, w in shapes], dim=1)
    grids = 2 * locations - 1
    sampled = []
    for level, (h, w) in enumerate(shapes):
        v = per_level[level].flatten(2).transpose(1, 2).reshape(n * heads, dh, h, w)
        g = grids[:, :, :, level].transpose(1, 2).flatten(0, 1)  # [N*heads, Lq, points, 2]
        sampled.append(F.grid_sample(v, g, mode="bilinear", padding_mode="zeros", align_corners=False))
    stacked = torch.stack(sampled, dim=-2).flatten(-2)  # [N*heads, dh, Lq, levels*points]
    w = weights.transpose(1, 2).reshape(n * heads, 1, lq, levels * points)
    out = (stacked * w).sum(-1).view(n, heads * dh, lq)
    return out.transpose(1, 2).contiguous()


DENSE_MAX_TOKENS = 1024  # up to this many tokens (all levels) the dense sampling matrix is used


def ms_deform_attn_dense(value: torch.Tensor, shapes: list[tuple[int, int]], locations: torch.Tensor,
                         weights: torch.Tensor) -> torch.Tensor:
    """:func:`ms_deform_attn` as ``A @ value`` with A [N, heads, Lq, S] holding the bilinear weights.

    Bilinear weights are separable: each sampling point has two neighbours per axis, and its 4 corners
    are the products of the per-axis terms. The per-axis work is done in a level-major layout
    ([levels, (x, y), N * heads * Lq * points]), so every per-level size broadcasts over one long row.
    """
    n, s, heads, dh = value.shape
    _, lq, _, levels, points, _ = locations.shape
    device = value.device
    pixel = locations.permute(3, 5, 0, 2, 1, 4).reshape(levels, 2, -1)
    if pixel.element_size() < 4:  # the token indices below are computed in this dtype: keep them exact
        pixel = pixel.float()
    size = torch.tensor([[w, h] for h, w in shapes], device=device, dtype=pixel.dtype)[:, :, None]
    pixel = pixel * size - 0.5  # pixel centres at integers
    low = pixel.detach().floor()
    fraction = pixel - low  # the only differentiable part: the bilinear fractions
    neighbour = torch.stack([low, low + 1])  # [2, levels, 2, M]
    inside = (neighbour >= 0) & (neighbour <= size - 1)  # zero padding
    axis_weight = torch.stack([1 - fraction, fraction]) * inside
    neighbour = torch.minimum(neighbour.clamp(min=0), size - 1)  # outside ones have weight 0; stay in range
    starts = torch.tensor([0] + [h * w for h, w in shapes][:-1], device=device, dtype=pixel.dtype).cumsum(0)
    attention = weights.permute(3, 0, 2, 1, 4).reshape(levels, -1)
    # Corners [y neighbour, x neighbour, levels, M] -> per query [N, heads, Lq, 4 * levels * points].
    weight = axis_weight[:, None, :, 1] * axis_weight[None, :, :, 0] * attention
    index = (starts[:, None] + neighbour[:, None, :, 1] * size[:, 0] + neighbour[None, :, :, 0]).long()

    def per_query(corners: torch.Tensor) -> torch.Tensor:
        return corners.view(4, levels, n, heads, lq, points).permute(2, 3, 4, 0, 1, 5).reshape(n, heads, lq, -1)

    # Built in the product's dtype, so the [Lq, S] matrix is never cast (bfloat16 under autocast).
    weight = per_query(weight).to(value.dtype)
    sampling = weight.new_zeros(n, heads, lq, s).scatter_add_(-1, per_query(index), weight)
    out = torch.bmm(sampling.view(n * heads, lq, s), value.permute(0, 2, 1, 3).reshape(n * heads, s, dh))
    return out.view(n, heads, lq, dh).transpose(1, 2).reshape(n, lq, heads * dh)


class MSDeformAttn(nn.Module):
    def __init__(self, d_model: int, n_levels: int, n_heads: int, n_points: int):
        super().__init__()
        self.d_model, self.n_levels, self.n_heads, self.n_points = d_model, n_levels, n_heads, n_points
        self.sampling_offsets = nn.Linear(d_model, n_heads * n_levels * n_points * 2)
        self.attention_weights = nn.Linear(d_model, n_heads * n_levels * n_points)
        self.value_proj = nn.Linear(d_model, d_model)
        self.output_proj = nn.Linear(d_model, d_model)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Deformable-DETR's init: offsets start on a circle whose radius grows with the point index."""
        nn.init.constant_(self.sampling_offsets.weight, 0.0)
        angles = torch.arange(self.n_heads, dtype=torch.float32) * (2.0 * math.pi / self.n_heads)
        grid = torch.stack([angles.cos(), angles.sin()], -1)
        grid = grid / grid.abs().max(-1, keepdim=True)[0]
        grid = grid.view(self.n_heads, 1, 1, 2).repeat(1, self.n_levels, self.n_points, 1)
        grid = grid * torch.arange(1, self.n_points + 1, dtype=torch.float32).view(1, 1, -1, 1)
        with torch.no_grad():
            self.sampling_offsets.bias.copy_(grid.view(-1))
        nn.init.constant_(self.attention_weights.weight, 0.0)
        nn.init.constant_(self.attention_weights.bias, 0.0)
        nn.init.xavier_uniform_(self.value_proj.weight)
        nn.init.constant_(self.value_proj.bias, 0.0)
        nn.init.xavier_uniform_(self.output_proj.weight)
        nn.init.constant_(self.output_proj.bias, 0.0)

    def forward(self, query: torch.Tensor, reference_points: torch.Tensor, memory: torch.Tensor,
                shapes: list[tuple[int, int]]) -> torch.Tensor:
        """query [N, Lq, d]; reference_points [N, Lq, levels, 2] in [0, 1]; memory [N, S, d]."""
        n, lq, _ = query.shape
        value = self.value_proj(memory).view(n, memory.shape[1], self.n_heads, self.d_model // self.n_heads)
        offsets = self.sampling_offsets(query).view(n, lq, self.n_heads, self.n_levels, self.n_points, 2)
        weights = self.attention_weights(query).view(n, lq, self.n_heads, self.n_levels * self.n_points)
        weights = weights.softmax(-1).view(n, lq, self.n_heads, self.n_levels, self.n_points)
        normaliser = torch.tensor([[w, h] for h, w in shapes], dtype=query.dtype, device=query.device)
        locations = reference_points[:, :, None, :, None, :] + offsets / normaliser[None, None, None, :, None, :]
        sample = ms_deform_attn_dense if memory.shape[1] <= DENSE_MAX_TOKENS else ms_deform_attn
        return self.output_proj(sample(value, shapes, locations, weights))
