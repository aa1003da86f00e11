"""Checkpoints: plain tensors + JSON strings, written atomically, read with ``weights_only=True``.

Training writes them and inference reads them, so they live above both. A checkpoint is a dict::

    format: "frinet-checkpoint", version: 1
    config: JSON of the full Preset (model + training), so nothing else is needed to rebuild the model
    phase:  JSON {"lines", "union"} the weights belong to (decides T's and W's shapes)
    model:  state_dict
    training (optional): optimizer / scaler state dicts, RNG states, JSON train state

Loading never runs pickled code: a hostile or foreign file, or weights that do not fit the stored
architecture, are refused with a one-line ConfigError naming the file (torch's own text is not shown).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from frinet_cli.atomic import atomic_path
from frinet_cli.errors import ConfigError
from frinet_cli.model.config import Preset
from frinet_cli.model.frinet import FRINet
from frinet_cli.model.tensor_file import load_tensors

FORMAT = "frinet-checkpoint"
VERSION = 1


def save_checkpoint(path: str | Path, model: FRINet, config: Preset, training: dict | None = None,
                    extra: dict | None = None) -> Path:
    """Write ``model`` (unwrapped, not DDP) with its config; ``training`` holds resumable state."""
    payload = {
        "format": FORMAT,
        "version": VERSION,
        "config": json.dumps(config.to_dict()),
        "phase": json.dumps(model.phase),
        "model": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        "extra": json.dumps(extra or {}),
    }
    if training is not None:
        payload["training"] = training
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    return Path(path)


def read_checkpoint(path: str | Path) -> dict:
    """The raw checkpoint dict, validated for format; tensors stay on the CPU."""
    payload = load_tensors(path, "torch checkpoint")
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ConfigError("not a frinet checkpoint (no 'format: frinet-checkpoint' entry)", path)
    if payload.get("version") != VERSION:
        raise ConfigError(f"checkpoint version {payload.get('version')!r} is not supported (need {VERSION})", path)
    for key in ("config", "phase", "model"):
        if key not in payload:
            raise ConfigError(f"checkpoint has no {key!r} entry", path)
    return payload


def checkpoint_config(payload: dict, path: str | Path) -> tuple[Preset, dict]:
    try:
        config = Preset.from_dict(json.loads(payload["config"]))
        phase = json.loads(payload["phase"])
    except (json.JSONDecodeError, TypeError) as exc:
        raise ConfigError(f"checkpoint config is not valid JSON ({exc})", path) from None
    except ConfigError as exc:
        raise ConfigError(f"checkpoint config is invalid: {exc.reason}", path) from None
    if not isinstance(phase, dict) or set(phase) != {"lines", "union"}:
        raise ConfigError(f"checkpoint phase entry is invalid: {phase!r}", path)
    return config, phase


def run_config(path: str | Path) -> Preset:
    """The full config a checkpoint was trained with."""
    return checkpoint_config(read_checkpoint(path), path)[0]


def model_from_payload(payload: dict, path: str | Path, device: str | torch.device = "cpu"
                       ) -> tuple[FRINet, Preset]:
    config, phase = checkpoint_config(payload, path)
    model = FRINet(config.model)
    model.set_phase(phase["lines"], phase["union"])
    state = payload["model"]
    if not isinstance(state, dict):
        raise ConfigError("checkpoint model entry is not a state dict", path)
    expected = model.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    misshapen = sorted(k for k in set(expected) & set(state) if tuple(expected[k].shape) != tuple(state[k].shape))
    if missing or unexpected or misshapen:
        kinds = (("missing tensors", missing), ("unknown tensors", unexpected), ("tensors of another shape", misshapen))
        problems = [f"{len(names)} {what} (first: {names[0]})" for what, names in kinds if names]
        raise ConfigError(f"weights do not fit the checkpoint's architecture: {'; '.join(problems)}", path)
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError:
        raise ConfigError("weights do not fit the checkpoint's architecture", path) from None
    return model.to(device), config


def load_checkpoint(path: str | Path, device: str | torch.device = "cpu") -> tuple[FRINet, Preset, dict]:
    """Rebuild the model from the checkpoint alone. Returns (model in eval mode, config, state).

    ``state`` has ``phase`` ({"lines", "union"}), ``extra`` (e.g. metrics, epoch) and, for a training
    checkpoint, ``training``.
    """
    payload = read_checkpoint(path)
    model, config = model_from_payload(payload, path, device)
    model.eval()
    try:
        extra = json.loads(payload.get("extra", "{}"))
    except (json.JSONDecodeError, TypeError):
        raise ConfigError("checkpoint extra entry is not valid JSON", path) from None
    state = {"phase": json.loads(payload["phase"]), "extra": extra}
    if "training" in payload:
        state["training"] = payload["training"]
    return model, config, state
