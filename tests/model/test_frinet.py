import pytest
import torch

from frinet_cli.core.transform import pixel_to_query
from frinet_cli.errors import ConfigError
from frinet_cli.model.config import cpu_preset, paper_preset
from frinet_cli.model.frinet import FRINet


def grid(size: int, n: int) -> torch.Tensor:
    values = torch.arange(n, dtype=torch.float32) * (size // n) + 1
    return torch.stack(torch.meshgrid(values, values, indexing="xy"), -1).reshape(-1, 2)


@pytest.mark.parametrize("lines,union", [("axis", "soft"), ("all", "soft"), ("all", "hard")])
def test_cpu_preset_shapes_per_phase(lines, union):
    cfg = cpu_preset().model
    torch.manual_seed(0)
    model = FRINet(cfg)
    model.set_phase(lines, union)
    images = torch.rand(2, 1, cfg.image_size, cfg.image_size)
    out = model(images, grid(cfg.image_size, 16))
    n_lines = (2 if lines == "axis" else 3) * cfg.lines_per_family
    n_convex = (1 if lines == "axis" else 2) * cfg.convexes
    assert out["line_params"].shape == (2, cfg.num_rooms, n_lines, 3)
    assert out["selection"].shape == (n_lines, n_convex)
    assert out["occupancy"].shape == (2, cfg.num_rooms, 256)
    assert out["room_score"].shape == (2, cfg.num_rooms)
    assert (out["merge"] is None) == (union == "hard")
    assert out["phase"] == {"lines": lines, "union": union}
    covered = torch.zeros(n_lines, n_convex, dtype=torch.bool)
    for rows, cols in out["convex_blocks"]:
        covered[rows, cols] = True
    assert torch.all(out["selection"][~covered] == 0)


def test_paper_preset_forward_at_batch_one():
    cfg = paper_preset().model
    model = FRINet(cfg).eval()
    model.set_phase("all", "hard")
    with torch.no_grad():
        out = model(torch.rand(1, 1, 256, 256), grid(256, 64))
    assert out["line_params"].shape == (1, 20, 768, 3)
    assert out["selection"].shape == (768, 128)
    assert out["occupancy"].shape == (1, 20, 4096)
    decoder_params = sum(p.numel() for p in model.room_decoder.parameters())
    assert decoder_params == 5_768_704 * 2 + 5_900_032 + 768 * 64 + 128  # the official counts
    transformer = model.transformer
    queries = transformer.reference_logits.weight.numel() + transformer.content_queries.weight.numel()
    assert sum(p.numel() for p in transformer.parameters()) - queries == 12_015_488


def test_line_families_and_inside_convention(tiny_config):
    model = FRINet(tiny_config())
    model.set_phase("all", "soft")
    codes = torch.randn(2, model.config.num_rooms, model.config.room_code_dim)
    lines = model.room_decoder.line_params(codes)
    nl = model.config.lines_per_family
    assert torch.all(lines[:, :, :nl, 1] == 0)          # x-lines: b = 0
    assert torch.all(lines[:, :, nl:2 * nl, 0] == 0)     # y-lines: a = 0
    query = torch.rand(5, 2) - 0.5
    convex = model.room_decoder.convex_distances(lines, query)
    h1 = torch.relu(query[:, 0, None] * lines[..., None, :, 0] + query[:, 1, None] * lines[..., None, :, 1]
                    + lines[..., None, :, 2])
    expected = h1 @ model.room_decoder.selection_matrix()
    torch.testing.assert_close(convex, expected)


def test_gradients_reach_selection_merge_and_every_line_mlp(tiny_config):
    torch.manual_seed(0)
    model = FRINet(tiny_config())
    model.set_phase("all", "soft")
    with torch.no_grad():  # make every convex non-trivially active so all paths carry gradient
        model.room_decoder.selection.uniform_(0.001, 0.01)
        model.room_decoder.merge.fill_(0.1)
    out = model(torch.rand(2, 1, 64, 64), grid(64, 8))
    ((out["occupancy"] - 0.5) ** 2).mean().backward()
    decoder = model.room_decoder
    for name, module in (("x", decoder.x_line_mlp), ("y", decoder.y_line_mlp), ("diag", decoder.diagonal_line_mlp)):
        grads = [p.grad for p in module.parameters()]
        assert all(g is not None and torch.isfinite(g).all() and g.abs().sum() > 0 for g in grads), name
    assert decoder.selection.grad.abs().sum() > 0 and decoder.merge.grad.abs().sum() > 0
    assert model.transformer.content_queries.weight.grad.abs().sum() > 0


def test_phase_transition_keeps_learned_weights(tiny_config):
    model = FRINet(tiny_config()).to(torch.float64)
    decoder = model.room_decoder
    with torch.no_grad():
        decoder.selection.add_(1.0)  # stands for learned values
    before_t, before_w = decoder.selection.detach().clone(), decoder.merge.detach().clone()
    mlp_before = decoder.x_line_mlp[0].weight.detach().clone()
    model.set_phase("all", "soft")
    nl, u = model.config.lines_per_family, model.config.convexes
    assert decoder.selection.shape == (3 * nl, u) and decoder.merge.shape == (2 * u, 1)
    assert decoder.selection.dtype == torch.float64 and decoder.merge.dtype == torch.float64
    torch.testing.assert_close(decoder.selection[: 2 * nl], before_t)
    torch.testing.assert_close(decoder.merge[:u], before_w)
    torch.testing.assert_close(decoder.x_line_mlp[0].weight, mlp_before)
    assert decoder.selection[2 * nl:].abs().max() < 0.2  # new rows ~ N(0, 0.02)
    model.set_phase("all", "hard")  # growing again is a no-op
    assert decoder.selection.shape == (3 * nl, u)
    assert not decoder.merge.requires_grad
    with pytest.raises(ConfigError):
        model.set_phase("axis", "soft")


def test_query_space_is_resolution_independent(tiny_config):
    """The same scene at 128^2 and 64^2: query points at the same physical spot map to the same value."""
    px_128 = torch.tensor([[1.0, 5.0], [126.5, 0.0]])
    px_64 = (px_128 + 0.5) / 2 - 0.5  # the exact pixel-centre map between the resolutions
    torch.testing.assert_close(pixel_to_query(px_128, 128), pixel_to_query(px_64, (64, 64)))
    torch.testing.assert_close(pixel_to_query(torch.tensor([[-0.5, 127.5]]), 128),
                               torch.tensor([[-0.5, 0.5]]))
    model = FRINet(tiny_config()).eval()
    image = torch.rand(1, 1, 64, 64)
    big = torch.nn.functional.interpolate(image, scale_factor=2, mode="nearest")
    with torch.no_grad():
        small_codes = model.room_codes(image)
        # The model resizes the 128^2 input back to its 64^2: box-downsampling recovers the image.
        big_codes = model.room_codes(big)
    torch.testing.assert_close(small_codes, big_codes, atol=1e-4, rtol=1e-4)


def test_a_model_taken_to_space_to_depth_starts_where_it_was_and_then_sees_detail(tiny_config):
    """From 64² to 128² input cut into 2 x 2 blocks: the same grid for the backbone, the same room codes
    as the 64² model on the averaged image; yet two images with the same block means now differ."""
    model = FRINet(tiny_config()).eval()
    model.set_phase("all", "hard")
    finer = model.with_input(tiny_config(image_size=128, space_to_depth=2)).eval()
    assert finer.config.backbone_size == 64 and finer.backbone.conv1.in_channels == 4
    assert finer.phase == model.phase
    image = torch.rand(1, 1, 128, 128)
    # Within every 2 x 2 block the top and bottom rows swap: the block means stay, the detail changes.
    swapped = image.reshape(1, 1, 64, 2, 64, 2).flip(3).reshape(1, 1, 128, 128)
    with torch.no_grad():
        torch.testing.assert_close(finer.room_codes(image), model.room_codes(image), atol=1e-4, rtol=1e-4)
        finer.backbone.conv1.weight.add_(torch.randn_like(finer.backbone.conv1.weight) * 0.1)  # as if trained
        assert not torch.allclose(finer.room_codes(image), finer.room_codes(swapped), atol=1e-4)
        assert torch.allclose(model.room_codes(image), model.room_codes(swapped), atol=1e-5)
    with pytest.raises(ConfigError):
        model.with_input(tiny_config(image_size=128, d_model=32))
    with pytest.raises(ConfigError):
        tiny_config(image_size=96, space_to_depth=5).validate()
