"""Shared fixtures. Heavy imports stay inside the fixtures so that collecting light tests stays fast.

A hand-set FRI-Net whose decoder ignores the image and always predicts one known rectangle.

Zero weights and chosen biases in the line MLPs fix the lines; a selection matrix with one column
picking the four rectangle lines fixes the convex. That gives known answers for the whole predict path
(model -> lines + T -> polygons -> metres -> files) in milliseconds, without training.
"""

import dataclasses
import os

import numpy as np
import pytest

IMAGE = 256
# Keep the two cores for the test processes themselves; torch's default spawns one thread per core.
os.environ.setdefault("OMP_NUM_THREADS", "1")

RECT_PX = (40.0, 60.0, 180.0, 150.0)  # x0, y0, x1, y1 in pixels of the 256^2 input


def tiny_preset():
    from frinet_cli.model.config import ModelConfig, get_preset

    model = ModelConfig(image_size=128, backbone="resnet18", backbone_norm="batch_norm", freeze_stem=False,
                        d_model=32, n_heads=4, ffn_dim=64, dropout=0.0, enc_layers=1, dec_layers=1,
                        num_rooms=4, queries_per_room=2, lines_per_family=8, convexes=4, line_mlp_hidden=16)
    return dataclasses.replace(get_preset("cpu"), model=model).validate()


def rectangle_model(rect_px=RECT_PX):
    import torch

    from frinet_cli.model.frinet import FRINet

    preset = tiny_preset()
    torch.manual_seed(0)
    model = FRINet(preset.model)
    model.set_phase("all", "hard")
    decoder = model.room_decoder
    nl = preset.model.lines_per_family
    q = lambda p: (p + 0.5) / IMAGE - 0.5  # noqa: E731
    x0, y0, x1, y1 = map(q, rect_px)
    with torch.no_grad():
        for mlp, (low, high) in ((decoder.x_line_mlp, (x0, x1)), (decoder.y_line_mlp, (y0, y1))):
            last = mlp[-1]
            last.weight.zero_()
            coef, offset = torch.zeros(nl), torch.full((nl,), -1.0)  # 0 x - 1 <= 0: always true
            coef[0], offset[0] = -1.0, low   # coordinate >= low
            coef[1], offset[1] = 1.0, -high  # coordinate <= high
            last.bias.copy_(torch.cat([coef, offset]))
        diagonal = decoder.diagonal_line_mlp[-1]
        diagonal.weight.zero_()
        diagonal.bias.copy_(torch.cat([torch.zeros(2 * nl), torch.full((nl,), -1.0)]))
        decoder.selection.zero_()
        for row in (0, 1, nl, nl + 1):
            decoder.selection[row, 0] = 1.0
    return model, preset


@pytest.fixture(scope="session")
def rectangle_checkpoint(tmp_path_factory):
    from frinet_cli.checkpoints import save_checkpoint

    model, preset = rectangle_model()
    return save_checkpoint(tmp_path_factory.mktemp("ckpt") / "rect.pt", model, preset)


@pytest.fixture
def rect_px():
    return RECT_PX


@pytest.fixture
def transform():
    from frinet_cli.core import ImageTransform

    return ImageTransform.fit((100.0, -50.0), (112.0, -40.0), IMAGE, yaw=0.3)


@pytest.fixture
def image():
    return np.random.default_rng(0).random((1, IMAGE, IMAGE)).astype(np.float32)
