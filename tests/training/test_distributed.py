"""A 2-process DDP run on CPU (gloo) through torchrun: the same code path as a GPU cluster run."""

import json
import os
import subprocess
import sys
from pathlib import Path

SCRIPT = """
import importlib.util, json, pathlib, sys
import torch, torch.distributed as dist
spec = importlib.util.spec_from_file_location("toy", sys.argv[1])
toy = importlib.util.module_from_spec(spec)
spec.loader.exec_module(toy)
from frinet_cli.training.distributed import init_distributed, shutdown
from frinet_cli.training.trainer import Trainer, TrainOptions
ctx = init_distributed("cpu")
scenes = toy.ToyScenes(count=4, size=64, grid=16)
config = toy.tiny_preset(epochs=1)
trainer = Trainer(config, toy.Repeated(scenes, 2), scenes, toy.collate, TrainOptions(out=sys.argv[2]), ctx)
state = trainer.run()
mine = torch.cat([p.detach().double().flatten() for p in trainer.model.parameters()])
gathered = [torch.zeros_like(mine) for _ in range(ctx.world_size)]
dist.all_gather(gathered, mine)
same = all(torch.equal(gathered[0], g) for g in gathered)
shutdown(ctx)
report = {"rank": ctx.rank, "steps": state.step, "phases": state.phases_done, "same_weights": same}
# a file per rank: two processes printing to one pipe can interleave their lines
pathlib.Path(sys.argv[3], f"report-{ctx.rank}.json").write_text(json.dumps(report))
"""


def test_two_process_gloo_run(tmp_path):
    script = tmp_path / "ddp_run.py"
    script.write_text(SCRIPT)
    out = tmp_path / "run"
    torchrun = Path(sys.executable).with_name("torchrun")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    result = subprocess.run(
        [str(torchrun), "--standalone", "--nproc_per_node", "2", str(script),
         str(Path(__file__).with_name("conftest.py")), str(out), str(tmp_path)],
        capture_output=True, text=True, timeout=240, env=env,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    reports = [json.loads(f.read_text()) for f in sorted(tmp_path.glob("report-*.json"))]
    assert sorted(r["rank"] for r in reports) == [0, 1]
    # 8 samples, batch 2 per process -> 2 steps per epoch and phase on every rank.
    assert all(r["steps"] == 6 and r["phases"] == [0, 1, 2] for r in reports)
    assert all(r["same_weights"] for r in reports)  # DDP kept the replicas identical
    assert (out / "best.pt").is_file() and (out / "phase2.pt").is_file()
