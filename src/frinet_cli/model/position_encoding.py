"""DETR sine position encodings: one for feature maps, one for 2-D reference points."""

from __future__ import annotations

import math

import torch


def _frequencies(num_feats: int, temperature: float, like: torch.Tensor) -> torch.Tensor:
    index = torch.arange(num_feats, dtype=torch.float32, device=like.device)
    return temperature ** (2 * torch.div(index, 2, rounding_mode="floor") / num_feats)


def _interleave(angles: torch.Tensor) -> torch.Tensor:
    """sin on even, cos on odd frequencies, interleaved along the last axis."""
    return torch.stack((angles[..., 0::2].sin(), angles[..., 1::2].cos()), dim=-1).flatten(-2)


def sine_map_encoding(height: int, width: int, channels: int, like: torch.Tensor,
                      temperature: float = 10000.0) -> torch.Tensor:
    """[channels, H, W] normalised sine encoding (Deformable-DETR, no padding mask): y first, then x."""
    num_feats = channels // 2
    scale = 2 * math.pi
    eps = 1e-6
    y = torch.arange(1, height + 1, dtype=torch.float32, device=like.device)
    x = torch.arange(1, width + 1, dtype=torch.float32, device=like.device)
    y = (y - 0.5) / (height + eps) * scale
    x = (x - 0.5) / (width + eps) * scale
    freqs = _frequencies(num_feats, temperature, like)
    pos_y = _interleave(y[:, None] / freqs)[:, None, :].expand(height, width, num_feats)
    pos_x = _interleave(x[:, None] / freqs)[None, :, :].expand(height, width, num_feats)
    return torch.cat((pos_y, pos_x), dim=-1).permute(2, 0, 1).to(like.dtype)


def sine_point_encoding(points: torch.Tensor, channels: int, temperature: float = 10000.0) -> torch.Tensor:
    """[..., 2] points in [0, 1] (x, y) -> [..., channels] sine encoding, x features first."""
    num_feats = channels // 2
    freqs = _frequencies(num_feats, temperature, points)
    angles = points.float()[..., None] * (2 * math.pi) / freqs  # [..., 2, num_feats]
    return _interleave(angles).flatten(-2).to(points.dtype)
