"""A checkpoint of a soft-union phase decodes with the hard union, and says so."""

import dataclasses

import pytest

from frinet_cli.checkpoints import save_checkpoint
from frinet_cli.inference.predictor import PhaseSwitchWarning, Predictor
from frinet_cli.model.config import cpu_preset
from frinet_cli.model.frinet import FRINet


def test_soft_phase_checkpoint_warns_and_decodes_with_the_hard_union(tmp_path):
    base = cpu_preset()
    model_config = dataclasses.replace(
        base.model, image_size=64, feature_layers=(1, 2), extra_levels=1, d_model=32, n_heads=4, ffn_dim=64,
        enc_layers=1, dec_layers=1, num_rooms=2, queries_per_room=2, lines_per_family=4, convexes=2,
        line_mlp_hidden=16)
    config = dataclasses.replace(base, model=model_config).validate()
    model = FRINet(config.model)
    model.set_phase("all", "soft")
    path = save_checkpoint(tmp_path / "phase1.pt", model, config)
    with pytest.warns(PhaseSwitchWarning, match="phase-0/1"):
        predictor = Predictor.from_checkpoint(path, device="cpu")
    assert predictor.model.phase == {"lines": "all", "union": "hard"}
