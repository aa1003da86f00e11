import dataclasses
import json

import pytest

from frinet_cli.errors import ConfigError
from frinet_cli.model.config import Preset, cpu_preset, get_preset, paper_preset


def test_paper_preset_holds_the_official_numbers():
    p = paper_preset()
    m, t = p.model, p.train
    assert (m.backbone, m.d_model, m.enc_layers, m.dec_layers) == ("resnet50", 256, 6, 7)
    assert (m.num_rooms, m.queries_per_room, m.lines_per_family, m.convexes) == (20, 40, 256, 64)
    assert m.room_code_dim == 10240 and m.num_levels == 4 and m.image_size == 256
    assert t.grid_size**2 == 4096
    assert [ph.epochs for ph in t.phases] == [600, 600, 600]
    assert all(ph.lr_drop_at == 0.7 and ph.lr_drop_factor == 0.1 for ph in t.phases)
    assert [(ph.lines, ph.union) for ph in t.phases] == [("axis", "soft"), ("all", "soft"), ("all", "hard")]
    assert (t.lr.decoder, t.lr.encoder, t.lr.backbone, t.lr.sampling_offsets) == (2e-4, 2e-5, 2e-6, 2e-6)
    assert t.weight_decay == 1e-4


@pytest.mark.parametrize("preset", [paper_preset, cpu_preset])
def test_preset_json_round_trip(preset):
    p = preset()
    again = Preset.from_dict(json.loads(json.dumps(p.to_dict())))
    assert again == p


def test_unknown_keys_and_presets_are_refused():
    data = cpu_preset().to_dict()
    data["model"]["wings"] = 2
    with pytest.raises(ConfigError, match="unknown keys"):
        Preset.from_dict(data)
    with pytest.raises(ConfigError, match="unknown preset"):
        get_preset("gpu-xl")


def test_bad_values_are_refused():
    p = cpu_preset()
    with pytest.raises(ConfigError, match="backbone"):
        dataclasses.replace(p.model, backbone="vgg16").validate()
    with pytest.raises(ConfigError, match="height"):
        dataclasses.replace(p.model, in_channels=2, use_height=False).validate()
    with pytest.raises(ConfigError, match="boundary_level"):
        dataclasses.replace(p.model, boundary_level=1.5).validate()
    with pytest.raises(ConfigError, match="query"):
        dataclasses.replace(p.train, query="spiral").validate()
    bad_phase = dataclasses.replace(p.train.phases[0], union="fuzzy")
    with pytest.raises(ConfigError, match="union"):
        dataclasses.replace(p.train, phases=(bad_phase,)).validate()
    data = p.to_dict()
    data["model"]["d_model"] = "wide"
    with pytest.raises(ConfigError, match="d_model"):
        Preset.from_dict(data)


def test_checkpoint_configs_without_newer_fields_load_with_defaults():
    data = cpu_preset().to_dict()
    del data["model"]["use_height"], data["model"]["boundary_level"], data["train"]["query"]
    old = Preset.from_dict(data)
    assert (old.model.use_height, old.model.boundary_level, old.train.query) == (True, 0.0, "grid")
