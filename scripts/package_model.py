"""Package a training run's checkpoint as the model shipped inside frinet.

Keeps the weights and the full config (no optimizer state), stores the weights as float16 when asked
(``load_checkpoint`` copies them into the float32 model), records where they came from, and checks
that the packaged file loads back and predicts the same lines as the original.

    .venv/bin/python scripts/package_model.py runs/cpu-shipped/best.pt src/frinet_cli/models/frinet-cpu.pt --half
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import torch

from frinet_cli.training.checkpoint import load_checkpoint, save_checkpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path)
    parser.add_argument("target", type=Path)
    parser.add_argument("--half", action="store_true", help="store float tensors as float16")
    parser.add_argument("--note", default="", help="free text recorded in the checkpoint")
    args = parser.parse_args()

    model, preset, state = load_checkpoint(args.source)
    extra = dict(state.get("extra") or {}, packaged_from=args.source.name, note=args.note,
                 source_sha256=hashlib.sha256(args.source.read_bytes()).hexdigest())
    if args.half:
        model_to_save = _half_copy(model, preset)
    else:
        model_to_save = model
    args.target.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(args.target, model_to_save, preset, extra=extra)

    reloaded, _, _ = load_checkpoint(args.target)
    image = torch.rand(1, preset.model.in_channels, preset.model.image_size, preset.model.image_size)
    with torch.inference_mode():
        a = model.room_decoder.line_params(model.room_codes(image))
        b = reloaded.room_decoder.line_params(reloaded.room_codes(image))
    drift = float((a - b).abs().max() / a.abs().max().clamp_min(1e-12))
    size_mb = args.target.stat().st_size / 2**20
    print(json.dumps({"target": str(args.target), "size_mb": round(size_mb, 2), "relative_line_drift": drift}))


def _half_copy(model, preset):
    """A copy whose state dict holds float16 floats (buffers such as BatchNorm counts stay as they are)."""
    from frinet_cli.model.frinet import FRINet

    copy = FRINet(preset.model)
    copy.set_phase(model.lines, model.union)
    copy.load_state_dict(model.state_dict())
    return copy.half()


if __name__ == "__main__":
    main()
