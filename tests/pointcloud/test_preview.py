import numpy as np
import pytest

from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import OutputError
from frinet_cli.pointcloud.preview import preview_image, save_preview
from frinet_cli.pointcloud.result import PreprocessResult


@pytest.fixture
def result():
    density = np.zeros((8, 8), np.float32)
    density[2, 3] = 0.25
    height = np.zeros((8, 8), np.float32)
    height[5, 1], height[6, 6] = 1.0, 0.5
    return PreprocessResult(density, height, ImageTransform(8, 8, 10.0, 10.0, 0.0, 7.0))


def test_panels_show_density_walls_and_the_model_input(result):
    image = preview_image(result)
    assert image.shape == (8, 3 * 8 + 8, 3) and image.dtype == np.uint8
    density, walls, fused = image[:, :8], image[:, 12:20], image[:, 24:]
    assert density[2, 3, 0] == round(np.sqrt(0.25) * 255) and density.sum() == 3 * 128
    assert np.array_equal(walls.any(axis=2), result.height > 0)
    assert walls[5, 1].tolist() == [253, 231, 37]  # the ceiling end of the ramp
    np.testing.assert_array_equal(fused[..., 0], (result.fused() * 255).round().astype(np.uint8))


def test_save_preview_writes_a_png_atomically(result, tmp_path):
    from PIL import Image

    path = save_preview(result, tmp_path / "p.png")
    assert Image.open(path).size == (32, 8)
    with pytest.raises(OutputError):
        save_preview(result, tmp_path / "p.jpg")
    assert [p.name for p in tmp_path.iterdir()] == ["p.png"]
