"""A deliberately small model config for fast CPU tests."""

from __future__ import annotations

import dataclasses

import pytest

from frinet_cli.model.config import ModelConfig, cpu_preset


def tiny_model_config(**changes) -> ModelConfig:
    base = dataclasses.replace(
        cpu_preset().model, image_size=64, feature_layers=(1, 2), extra_levels=1, d_model=64, n_heads=4,
        ffn_dim=128, enc_layers=1, dec_layers=2, num_rooms=4, queries_per_room=2, lines_per_family=8,
        convexes=4, line_mlp_hidden=32,
    )
    return dataclasses.replace(base, **changes)


@pytest.fixture
def tiny_config():
    return tiny_model_config
