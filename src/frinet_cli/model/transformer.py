"""The room-wise deformable transformer: encoder over multi-scale tokens, decoder over room queries.

Post-norm layers as in the official code. The decoder's queries have static 2-D reference points
(sigmoid of a learned logit) and learned content vectors; its last layer adds an intra-room attention
that lets each room's k queries attend only to each other.
"""

from __future__ import annotations

import torch
from torch import nn

from frinet_cli.model.config import ModelConfig
from frinet_cli.model.deform_attn import MSDeformAttn
from frinet_cli.model.position_encoding import sine_point_encoding


class FeedForward(nn.Module):
    def __init__(self, d_model: int, ffn_dim: int, dropout: float):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(d_model, ffn_dim), nn.ReLU(), nn.Dropout(dropout),
                                 nn.Linear(ffn_dim, d_model), nn.Dropout(dropout))
        self.norm = nn.LayerNorm(d_model)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.norm(x + self.net(x))


class EncoderLayer(nn.Module):
    def __init__(self, config: ModelConfig):
        super().__init__()
        d = config.d_model
        self.self_attn = MSDeformAttn(d, config.num_levels, config.n_heads, config.n_points)
        self.dropout = nn.Dropout(config.dropout)
        self.norm = nn.LayerNorm(d)
        self.ffn = FeedForward(d, config.ffn_dim, config.dropout)

    def forward(self, src, pos, reference_points, shapes):
        src = self.norm(src + self.dropout(self.self_attn(src + pos, reference_points, src, shapes)))
        return self.ffn(src)


class DecoderLayer(nn.Module):
    def __init__(self, config: ModelConfig, room_attention: bool):
        super().__init__()
        d = config.d_model
        self.self_attn = nn.MultiheadAttention(d, config.n_heads, dropout=config.dropout, batch_first=True)
        self.room_attn = (nn.MultiheadAttention(d, config.n_heads, dropout=config.dropout, batch_first=True)
                          if room_attention else None)
        self.dropout_self = nn.Dropout(config.dropout)
        self.dropout_room = nn.Dropout(config.dropout)
        self.norm_self = nn.LayerNorm(d)
        self.cross_attn = MSDeformAttn(d, config.num_levels, config.n_heads, config.n_points)
        self.dropout_cross = nn.Dropout(config.dropout)
        self.norm_cross = nn.LayerNorm(d)
        self.ffn = FeedForward(d, config.ffn_dim, config.dropout)

    def forward(self, tgt, query_pos, reference_points, memory, shapes, room_mask):
        # The attention over the m x k queries (56 in the cpu preset) runs in float32: it is tiny, and a
        # CPU's bfloat16 attention backward is slower than the whole float32 layer.
        with torch.autocast(tgt.device.type, enabled=False):
            tgt = tgt.float()
            q = k = tgt + query_pos.float()
            tgt = tgt + self.dropout_self(self.self_attn(q, k, tgt, need_weights=False)[0])
            if self.room_attn is not None:
                # Official order: same q/k as the global attention, value = the updated tgt.
                room = self.room_attn(q, k, tgt, attn_mask=room_mask, need_weights=False)[0]
                tgt = tgt + self.dropout_room(room)
            tgt = self.norm_self(tgt)
        cross = self.cross_attn(tgt + query_pos, reference_points, memory, shapes)
        tgt = self.norm_cross(tgt + self.dropout_cross(cross))
        return self.ffn(tgt)


def encoder_reference_points(shapes: list[tuple[int, int]], n_levels: int, like: torch.Tensor) -> torch.Tensor:
    """Pixel centres of every level in [0, 1] (x, y), repeated for each level: [1, S, levels, 2]."""
    points = []
    for h, w in shapes:
        y, x = torch.meshgrid(
            (torch.arange(h, dtype=like.dtype, device=like.device) + 0.5) / h,
            (torch.arange(w, dtype=like.dtype, device=like.device) + 0.5) / w,
            indexing="ij",
        )
        points.append(torch.stack((x.reshape(-1), y.reshape(-1)), -1))
    return torch.cat(points, 0)[None, :, None, :].expand(1, -1, n_levels, 2)


def room_block_mask(num_rooms: int, queries_per_room: int, device: torch.device) -> torch.Tensor:
    """Boolean [Q, Q] mask, True = attention forbidden: a query sees only its own room's queries."""
    room = torch.arange(num_rooms * queries_per_room, device=device) // queries_per_room
    return room[:, None] != room[None, :]


class DeformableTransformer(nn.Module):
    def __init__(self, config: ModelConfig):
        super().__init__()
        d = config.d_model
        self.config = config
        self.level_embed = nn.Parameter(torch.empty(config.num_levels, d))
        self.encoder = nn.ModuleList(EncoderLayer(config) for _ in range(config.enc_layers))
        self.decoder = nn.ModuleList(
            DecoderLayer(config, room_attention=(i == config.dec_layers - 1)) for i in range(config.dec_layers)
        )
        self.reference_logits = nn.Embedding(config.num_queries, 2)
        self.content_queries = nn.Embedding(config.num_queries, d)
        self.pos_trans = nn.Linear(d, d)
        self.pos_trans_norm = nn.LayerNorm(d)
        self._reset_parameters()

    def _reset_parameters(self) -> None:
        for p in self.parameters():
            if p.dim() > 1:
                nn.init.xavier_uniform_(p)
        for module in self.modules():
            if isinstance(module, MSDeformAttn):
                module.reset_parameters()
        nn.init.normal_(self.level_embed)
        nn.init.normal_(self.reference_logits.weight)
        nn.init.normal_(self.content_queries.weight)

    def forward(self, sources: list[torch.Tensor], positions: list[torch.Tensor]) -> torch.Tensor:
        """sources/positions: per level [B, d, H, W] -> decoder output [B, Q, d]."""
        shapes = [(s.shape[2], s.shape[3]) for s in sources]
        src = torch.cat([s.flatten(2).transpose(1, 2) for s in sources], 1)
        pos = torch.cat([(p.flatten(1).transpose(0, 1) + self.level_embed[i])[None]
                         for i, p in enumerate(positions)], 1)
        batch = src.shape[0]
        reference = encoder_reference_points(shapes, len(shapes), src)
        for layer in self.encoder:
            src = layer(src, pos, reference, shapes)
        query_reference = self.reference_logits.weight.sigmoid()  # [Q, 2], static for every layer
        query_pos = self.pos_trans_norm(self.pos_trans(sine_point_encoding(query_reference, self.config.d_model)))
        tgt = self.content_queries.weight[None].expand(batch, -1, -1)
        query_pos = query_pos[None].expand(batch, -1, -1)
        dec_reference = query_reference[None, :, None, :].expand(batch, -1, len(shapes), 2)
        mask = room_block_mask(self.config.num_rooms, self.config.queries_per_room, src.device)
        for layer in self.decoder:
            tgt = layer(tgt, query_pos, dec_reference, src, shapes, mask)
        return tgt
