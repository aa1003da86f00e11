"""Package a training run's checkpoint as the model shipped inside frinet.

Keeps the weights and the full config (no optimizer state), stores the weights as float16 when asked
(``load_checkpoint`` copies them into the float32 model), records where they came from, and checks
that the packaged file loads back and predicts the same lines as the original.

    .venv/bin/python scripts/package_model.py runs/cpu-3k/best.pt src/frinet_cli/models/frinet-cpu.pt \
        --tune-on /path/to/synth

``--tune-on DATA`` (repeatable) picks two post-processing settings on the *validation* split of each
DATA, one after the other, by the mean of room, corner and angle F1 over all the datasets: the
selection-matrix threshold (FRI-Net's gamma, ``--gammas``) and the line level drawn as a room's outline
(``--boundary-levels``, see ``ModelConfig.boundary_level``). The scores are those of the fitted plans,
the product's default output. The chosen values are stored in the packaged config, which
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
    parser.add_argument("--tune-on", type=Path, action="append", default=None,
                        help="dataset root whose val split picks the settings (repeat for several)")
    parser.add_argument("--gammas", default="0.01", help="gamma values to try (the paper's 0.01 alone: no sweep)")
    parser.add_argument("--boundary-levels", default="0,0.25,0.5,0.75")
    args = parser.parse_args()

    model, preset, state = load_checkpoint(args.source)
    sweeps = None
    if args.tune_on is not None:
        sweeps = {}
        for name, values in (("gamma", args.gammas), ("boundary_level", args.boundary_levels)):
            values = [float(v) for v in values.split(",")]
            if len(values) == 1:  # nothing to choose: set it without scoring it
                rows, chosen = [], values[0]
            else:
                rows = sweep(model, preset, args.tune_on, name, values)
                chosen = max(rows, key=lambda row: row["mean_f1"])[name]
            preset = dataclasses.replace(preset, model=dataclasses.replace(preset.model, **{name: chosen}))
            sweeps[name] = {"on_val": rows, "chosen": chosen}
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


def sweep(model, preset, data_roots: list[Path], name: str, values: list[float]) -> list[dict]:
    """Room / corner / angle F1 on each val split for each value of the model setting ``name`` (every
    scene counted, as ``benchmarks/accuracy.py`` counts them), and their mean over all the splits."""
    from frinet_cli.evaluation.runner import evaluate_predictor
    from frinet_cli.inference import Predictor

    rows = []
    for value in values:
        trial = dataclasses.replace(preset, model=dataclasses.replace(preset.model, **{name: value}))
        predictor = Predictor(model, trial, torch.device("cpu"))
        row = {name: value, "per_dataset": {}}
        for root in data_roots:
            summary = evaluate_predictor(predictor, "synthetic", root, split="val").all_scenes
            f1 = {"room_f1": summary.room.f1, "corner_f1": summary.corner.f1, "angle_f1": summary.angle.f1}
            row["per_dataset"][str(root)] = f1
        scores = [f for f1 in row["per_dataset"].values() for f in f1.values()]
        row["mean_f1"] = sum(scores) / len(scores)
        rows.append(row)
        print(json.dumps(row), flush=True)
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
