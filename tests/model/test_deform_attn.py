import torch

from frinet_cli.model.deform_attn import MSDeformAttn, ms_deform_attn


def bilinear(value_map: torch.Tensor, x: float, y: float) -> torch.Tensor:
    """Reference sampling of [C, H, W] at normalised (x, y) in [0, 1], zero outside (pixel centres at (i+0.5)/W)."""
    c, h, w = value_map.shape
    px, py = x * w - 0.5, y * h - 0.5
    x0, y0 = int(torch.floor(torch.tensor(px))), int(torch.floor(torch.tensor(py)))
    out = torch.zeros(c)
    for dx in (0, 1):
        for dy in (0, 1):
            xi, yi = x0 + dx, y0 + dy
            weight = (1 - abs(px - xi)) * (1 - abs(py - yi))
            if 0 <= xi < w and 0 <= yi < h:
                out += weight * value_map[:, yi, xi]
    return out


def test_sampling_matches_a_hand_written_bilinear_reference():
    torch.manual_seed(0)
    shapes = [(4, 6), (2, 3)]
    heads, dh, points = 2, 3, 2
    value = torch.randn(1, sum(h * w for h, w in shapes), heads, dh)
    locations = torch.rand(1, 1, heads, len(shapes), points, 2) * 1.2 - 0.1  # some fall outside
    weights = torch.rand(1, 1, heads, len(shapes), points)
    out = ms_deform_attn(value, shapes, locations, weights).view(heads, dh)
    starts = [0, shapes[0][0] * shapes[0][1]]
    for head in range(heads):
        expected = torch.zeros(dh)
        for level, (h, w) in enumerate(shapes):
            level_map = value[0, starts[level]: starts[level] + h * w, head].T.reshape(dh, h, w)
            for p in range(points):
                x, y = locations[0, 0, head, level, p].tolist()
                expected += weights[0, 0, head, level, p] * bilinear(level_map, x, y)
        torch.testing.assert_close(out[head], expected, atol=1e-5, rtol=1e-5)


def test_module_shapes_and_initial_offsets():
    attn = MSDeformAttn(d_model=32, n_levels=2, n_heads=4, n_points=3)
    query = torch.randn(2, 5, 32)
    memory = torch.randn(2, 4 * 4 + 2 * 2, 32)
    ref = torch.rand(2, 5, 2, 2)
    assert attn(query, ref, memory, [(4, 4), (2, 2)]).shape == (2, 5, 32)
    # Deformable-DETR init: point k of every head starts k steps out along that head's direction.
    offsets = attn.sampling_offsets.bias.view(4, 2, 3, 2)
    assert torch.allclose(offsets[:, :, 2].abs().amax(-1), torch.full((4, 2), 3.0))


def test_dense_sampling_matrix_gives_grid_samples_result_and_gradients():
    from frinet_cli.model.deform_attn import ms_deform_attn_dense

    torch.manual_seed(1)
    shapes = [(8, 8), (4, 4), (2, 2), (1, 1)]
    n, heads, dh, lq, points = 2, 4, 8, 7, 4
    value = torch.randn(n, sum(h * w for h, w in shapes), heads, dh, dtype=torch.float64, requires_grad=True)
    locations = (torch.rand(n, lq, heads, len(shapes), points, 2, dtype=torch.float64) * 1.4 - 0.2)
    locations.requires_grad_()
    weights = torch.rand(n, lq, heads, len(shapes), points, dtype=torch.float64, requires_grad=True)
    grads = []
    for sample in (ms_deform_attn, ms_deform_attn_dense):
        out = sample(value, shapes, locations, weights)
        (out * torch.linspace(-1, 1, out.numel(), dtype=torch.float64).view_as(out)).sum().backward()
        grads.append((out.detach(), value.grad.clone(), locations.grad.clone(), weights.grad.clone()))
        value.grad = locations.grad = weights.grad = None
    for reference, dense in zip(*grads):
        torch.testing.assert_close(dense, reference, atol=1e-10, rtol=1e-8)


def test_dense_sampling_in_bfloat16_samples_the_same_tokens():
    """Under autocast value and locations may come in bfloat16; token indices past 256 must stay exact."""
    from frinet_cli.model.deform_attn import ms_deform_attn_dense

    torch.manual_seed(2)
    shapes = [(24, 24), (12, 12)]
    n, heads, dh, lq, points = 1, 2, 4, 9, 2
    value = torch.randn(n, sum(h * w for h, w in shapes), heads, dh)
    locations = torch.rand(n, lq, heads, len(shapes), points, 2).bfloat16()
    weights = torch.rand(n, lq, heads, len(shapes), points)
    reference = ms_deform_attn(value, shapes, locations.float(), weights)
    low_precision = ms_deform_attn_dense(value.bfloat16(), shapes, locations, weights)
    assert low_precision.dtype == torch.bfloat16
    torch.testing.assert_close(low_precision.float(), reference, atol=0.05, rtol=0.02)
