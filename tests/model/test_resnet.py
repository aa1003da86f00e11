import pytest
import torch
import torchvision
from torchvision.ops import FrozenBatchNorm2d as TorchvisionFrozen

from frinet_cli.model.resnet import FrozenBatchNorm2d, ResNet


@pytest.mark.parametrize("architecture", ["resnet18", "resnet50"])
@pytest.mark.parametrize("frozen", [False, True])
def test_a_seeded_resnet_has_torchvisions_weights_and_outputs(architecture, frozen):
    torch.manual_seed(7)
    reference = getattr(torchvision.models, architecture)(
        weights=None, norm_layer=TorchvisionFrozen if frozen else torch.nn.BatchNorm2d
    )
    torch.manual_seed(7)
    ours = ResNet(architecture, FrozenBatchNorm2d if frozen else torch.nn.BatchNorm2d)
    theirs, mine = reference.state_dict(), ours.state_dict()
    assert list(mine) == list(theirs)
    assert all(torch.equal(mine[key], theirs[key]) for key in theirs)
    image = torch.rand(2, 3, 64, 64)
    reference.eval(), ours.eval()
    with torch.no_grad():
        assert torch.equal(ours(image), reference(image))


def test_frozen_batch_norm_loads_a_batch_norm_state_dict():
    norm = torch.nn.BatchNorm2d(4)
    norm.running_mean += 0.5
    frozen = FrozenBatchNorm2d(4)
    frozen.load_state_dict(norm.state_dict())  # num_batches_tracked is dropped
    x = torch.rand(1, 4, 3, 3)
    assert torch.allclose(frozen(x), norm.eval()(x), atol=1e-6)
