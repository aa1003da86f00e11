import pytest
import torch
import torchvision

from frinet_cli.errors import ConfigError
from frinet_cli.model.backbone import Backbone, load_backbone_weights


def test_multiscale_strides(tiny_config):
    cfg = tiny_config(feature_layers=(2, 3, 4), image_size=64)
    features = Backbone(cfg)(torch.rand(1, 1, 64, 64))
    assert [f.shape[-1] for f in features] == [8, 4, 2]


def test_torchvision_weights_load_with_the_stem_summed_over_rgb(tmp_path, tiny_config):
    reference = torchvision.models.resnet18(weights=None)
    path = tmp_path / "resnet18.pth"
    torch.save(reference.state_dict(), path)
    for channels in (1, 2):
        backbone = Backbone(tiny_config(in_channels=channels, feature_layers=(1, 2, 3)))
        load_backbone_weights(backbone, path)
        summed = reference.conv1.weight.sum(1, keepdim=True) / channels
        torch.testing.assert_close(backbone.conv1.weight, summed.repeat(1, channels, 1, 1))
        torch.testing.assert_close(backbone.stages[2][0].conv1.weight, reference.layer3[0].conv1.weight)


def test_wrong_architecture_and_non_weights_are_refused(tmp_path, tiny_config):
    path = tmp_path / "resnet50.pth"
    torch.save(torchvision.models.resnet50(weights=None).state_dict(), path)
    with pytest.raises(ConfigError, match="do not fit"):
        load_backbone_weights(Backbone(tiny_config()), path)
    junk = tmp_path / "junk.pth"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ConfigError, match="junk.pth"):
        load_backbone_weights(Backbone(tiny_config()), junk)
