import json
import os

import pytest
import torch

from frinet_cli.checkpoints import load_checkpoint, save_checkpoint
from frinet_cli.errors import ConfigError
from frinet_cli.model.frinet import FRINet


def trained_looking_model(config):
    torch.manual_seed(1)
    model = FRINet(config.model)
    model.set_phase("all", "hard")
    with torch.no_grad():
        model.room_decoder.selection.uniform_(0, 1)
    return model.eval()


def test_round_trip_restores_architecture_phase_and_outputs(tmp_path, toy):
    config = toy.preset()
    model = trained_looking_model(config)
    path = save_checkpoint(tmp_path / "m.pt", model, config, extra={"note": "x"})
    loaded, loaded_config, state = load_checkpoint(path)
    assert loaded_config == config and state["phase"] == {"lines": "all", "union": "hard"}
    assert state["extra"] == {"note": "x"} and not loaded.training
    images, query = torch.rand(1, 1, 64, 64), torch.rand(10, 2) * 63
    with torch.no_grad():
        a, b = model(images, query), loaded(images, query)
    torch.testing.assert_close(a["occupancy"], b["occupancy"])
    torch.testing.assert_close(a["line_params"], b["line_params"])


class _Hostile:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def test_hostile_pickle_is_refused_without_running_it(tmp_path):
    marker = str(tmp_path / "pwned")
    path = tmp_path / "evil.pt"
    torch.save({"format": "frinet-checkpoint", "payload": _Hostile(marker)}, path)
    with pytest.raises(ConfigError, match="refused"):
        load_checkpoint(path)
    assert not os.path.exists(marker)


def test_wrong_architecture_is_refused(tmp_path, toy):
    config = toy.preset()
    path = save_checkpoint(tmp_path / "m.pt", trained_looking_model(config), config)
    payload = torch.load(path, weights_only=True)
    data = json.loads(payload["config"])
    data["model"]["lines_per_family"] = 12
    payload["config"] = json.dumps(data)
    torch.save(payload, path)
    with pytest.raises(ConfigError, match="do not fit"):
        load_checkpoint(path)


def test_foreign_and_missing_files_are_refused(tmp_path):
    plain = tmp_path / "plain.pt"
    torch.save({"weight": torch.zeros(2)}, plain)
    with pytest.raises(ConfigError, match="not a frinet checkpoint"):
        load_checkpoint(plain)
    text = tmp_path / "text.pt"
    text.write_text("hello")
    with pytest.raises(ConfigError, match="text.pt"):
        load_checkpoint(text)
    with pytest.raises(ConfigError, match="does not exist"):
        load_checkpoint(tmp_path / "none.pt")


def test_random_bytes_and_code_are_refused_in_one_short_line(tmp_path):
    noise = tmp_path / "noise.pt"
    noise.write_bytes(bytes(range(256)) * 20)
    for path in (noise, tmp_path / "evil.pt"):
        if path.name == "evil.pt":
            torch.save({"payload": _Hostile(str(tmp_path / "pwned"))}, path)
        with pytest.raises(ConfigError) as info:
            load_checkpoint(path)
        message = str(info.value)
        assert "\n" not in message and len(message) < 200 and "torch.load" not in message


def test_bundled_checkpoint_still_loads():
    from frinet_cli.inference import bundled_checkpoint

    model, config, state = load_checkpoint(bundled_checkpoint())
    assert config.name == "cpu" and state["phase"] == {"lines": "all", "union": "hard"}
    assert model.phase == state["phase"]
