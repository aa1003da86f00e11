"""The room-wise decoder: room code -> lines -> convex primitives -> room occupancy (BSP-Net style).

Lines live in query space (pixel p -> (p + 0.5) / W - 0.5, the image spans [-0.5, 0.5]); a point is
inside a line's half-plane iff a x + b y + c <= 0. Three MLPs predict three families of l lines each, in
this row order of the line matrix:

* x-lines, b = 0 (constant x: vertical in the image; the official code calls them "horizontal"),
* y-lines, a = 0 (constant y: horizontal in the image),
* diagonal lines, a, b, c free (used from the phase that switches to ``lines="all"``).

The selection matrix T and the merge weights W are global parameters shared by all rooms. As in the
official code, T is used block-wise: the 2l axis lines feed u "axis convexes" and the l diagonal lines
feed another u "diagonal convexes", so with diagonals there are 2u convexes and W has 2u entries.
"""

from __future__ import annotations

import torch
from torch import nn

SELECTION_INIT_STD = 0.02
MERGE_INIT_MEAN = 1e-5
MERGE_INIT_STD = 0.02


def _line_mlp(in_dim: int, hidden: int, out_dim: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(in_dim, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                         nn.Linear(hidden, out_dim))


class RoomDecoder(nn.Module):
    def __init__(self, code_dim: int, hidden: int, lines_per_family: int, convexes: int):
        super().__init__()
        self.lines_per_family = lines_per_family
        self.convexes = convexes
        self.x_line_mlp = _line_mlp(code_dim, hidden, 2 * lines_per_family)
        self.y_line_mlp = _line_mlp(code_dim, hidden, 2 * lines_per_family)
        self.diagonal_line_mlp = _line_mlp(code_dim, hidden, 3 * lines_per_family)
        self.selection = nn.Parameter(torch.randn(2 * lines_per_family, convexes) * SELECTION_INIT_STD)
        self.merge = nn.Parameter(torch.randn(convexes, 1) * MERGE_INIT_STD + MERGE_INIT_MEAN)

    @property
    def uses_diagonals(self) -> bool:
        return self.selection.shape[0] == 3 * self.lines_per_family

    @property
    def num_lines(self) -> int:
        return self.selection.shape[0]

    @property
    def num_convexes(self) -> int:
        return self.convexes * (2 if self.uses_diagonals else 1)

    def add_diagonal_lines(self) -> None:
        """Phase 0 -> 1: append l rows ~N(0, 0.02) to T and u entries ~N(0, 0.02) to W.

        The learned axis rows and weights are kept as they are; the new tensors take the existing
        parameters' device and dtype. The optimizer must be rebuilt afterwards (new Parameter objects).
        """
        if self.uses_diagonals:
            return
        t, w = self.selection.data, self.merge.data
        new_rows = torch.randn(self.lines_per_family, self.convexes, device=t.device, dtype=t.dtype)
        new_weights = torch.randn(self.convexes, 1, device=w.device, dtype=w.dtype)
        self.selection = nn.Parameter(torch.cat([t, new_rows * SELECTION_INIT_STD], 0))
        self.merge = nn.Parameter(torch.cat([w, new_weights * MERGE_INIT_STD], 0))

    def convex_blocks(self) -> list[tuple[slice, slice]]:
        """Which line rows feed which convex columns: [(axis lines, axis convexes), (diagonals, ...)]."""
        axis_lines, u = 2 * self.lines_per_family, self.convexes
        blocks = [(slice(0, axis_lines), slice(0, u))]
        if self.uses_diagonals:
            blocks.append((slice(axis_lines, axis_lines + self.lines_per_family), slice(u, 2 * u)))
        return blocks

    def selection_matrix(self) -> torch.Tensor:
        """T as a [lines, convexes] matrix: the blocks of the parameter on the diagonal, zero elsewhere."""
        full = self.selection.new_zeros(self.num_lines, self.num_convexes)
        for lines, convexes in self.convex_blocks():
            full[lines, convexes] = self.selection[lines]
        return full

    def line_params(self, room_codes: torch.Tensor) -> torch.Tensor:
        """[B, R, code] -> [B, R, lines, 3] (a, b, c) in query space; no query point is evaluated."""
        b, r, _ = room_codes.shape
        n = self.lines_per_family
        x_lines = self.x_line_mlp(room_codes).view(b, r, 2, n)
        y_lines = self.y_line_mlp(room_codes).view(b, r, 2, n)
        zeros = torch.zeros_like(x_lines[:, :, 0])
        families = [
            torch.stack([x_lines[:, :, 0], zeros, x_lines[:, :, 1]], -1),
            torch.stack([zeros, y_lines[:, :, 0], y_lines[:, :, 1]], -1),
        ]
        if self.uses_diagonals:
            families.append(self.diagonal_line_mlp(room_codes).view(b, r, 3, n).transpose(2, 3))
        return torch.cat(families, 2)

    def convex_distances(self, lines: torch.Tensor, query: torch.Tensor) -> torch.Tensor:
        """C = ReLU(X L^T) T per block: [B, R, n, convexes], 0 inside a convex and > 0 outside.

        ``query`` is [B, n, 2] or [n, 2] in query space.
        """
        if query.dim() == 2:
            query = query[None].expand(lines.shape[0], -1, -1)
        homogeneous = torch.cat([query, torch.ones_like(query[..., :1])], -1)[:, None]  # [B, 1, n, 3]
        blocks = []
        for rows, _ in self.convex_blocks():
            # h1 = ReLU(X L^T) per block, [B, R, n, block lines]: never sliced from one big tensor.
            h1 = torch.relu(homogeneous @ lines[:, :, rows].transpose(-1, -2))
            blocks.append(h1 @ self.selection[rows])
        return torch.cat(blocks, -1)
