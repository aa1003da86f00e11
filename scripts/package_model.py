"""Package a training run's checkpoint as the model shipped inside frinet.

Keeps the weights and the full config (no optimizer state), stores the weights as float16 when asked
(``load_checkpoint`` copies them into the float32 model), records where they came from, and checks
that the packaged file loads back and predicts the same lines as the original.

    .venv/bin/python scripts/package_model.py runs/cpu-3k/best.pt src/frinet_cli/models/frinet-cpu.pt \
        --tune-on /path/to/synth

``--tune-on DATA`` picks two post-processing settings on the *validation* split of DATA, one after
the other, by the mean of room, corner and angle F1: the selection-matrix threshold (FRI-Net's
gamma, ``--gammas``) and the line level drawn as a room's outline (``--boundary-levels``, see
``ModelConfig.boundary_level``). The chosen values are stored in the packaged config, which
``frinet predict`` reads.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
from pathlib import Path

import torch

from frinet_cli.checkpoints import load_checkpoint, save_checkpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path)
    parser.add_argument("target", type=Path)
    parser.add_argument("--half", action="store_true", help="store float tensors as float16")
    parser.add_argument("--note", default="", help="free text recorded in the checkpoint")
    parser.add_argument("--tune-on", type=Path, default=None, help="dataset root whose val split picks the settings")
    parser.add_argument("--gammas", default="0.01", help="gamma values to try (the paper's 0.01 alone: no sweep)")
    parser.add_argument("--boundary-levels", default="0,0.25,0.5,0.75")
    args = parser.parse_args()

    model, preset, state = load_checkpoint(args.source)
    sweeps = None
    if args.tune_on is not None:
        sweeps = {}
        for name, values in (("gamma", args.gammas), ("boundary_level", args.boundary_levels)):
            rows = sweep(model, preset, args.tune_on, name, [float(v) for v in values.split(",")])
            best = max(rows, key=lambda row: row["mean_f1"])
            preset = dataclasses.replace(preset, model=dataclasses.replace(preset.model, **{name: best[name]}))
            sweeps[name] = {"on_val": rows, "chosen": best[name]}
        print(json.dumps(sweeps))
    extra = dict(state.get("extra") or {}, packaged_from=args.source.name, note=args.note,
                 source_sha256=hashlib.sha256(args.source.read_bytes()).hexdigest(), sweeps_on_val=sweeps)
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


def sweep(model, preset, data_root: Path, name: str, values: list[float]) -> list[dict]:
    """Room / corner / angle F1 on the val split for each value of the model setting ``name``
    (every scene counted, as ``benchmarks/accuracy.py`` counts them)."""
    from frinet_cli.evaluation.runner import evaluate_predictor
    from frinet_cli.inference import Predictor

    rows = []
    for value in values:
        trial = dataclasses.replace(preset, model=dataclasses.replace(preset.model, **{name: value}))
        predictor = Predictor(model, trial, torch.device("cpu"))
        summary = evaluate_predictor(predictor, "synthetic", data_root, split="val").all_scenes
        f1 = (summary.room.f1, summary.corner.f1, summary.angle.f1)
        rows.append({name: value, "room_f1": f1[0], "corner_f1": f1[1], "angle_f1": f1[2], "mean_f1": sum(f1) / 3})
        print(json.dumps(rows[-1]), flush=True)
    return rows


def _half_copy(model, preset):
    """A copy whose state dict holds float16 floats (buffers such as BatchNorm counts stay as they are)."""
    from frinet_cli.model.frinet import FRINet

    copy = FRINet(preset.model)
    copy.set_phase(**model.phase)
    copy.load_state_dict(model.state_dict())
    return copy.half()


if __name__ == "__main__":
    main()
