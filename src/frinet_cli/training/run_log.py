"""Training records: one JSON object per line in ``metrics.jsonl`` (+ TensorBoard when installed).

The file is flushed after every record, and its line count is saved in each checkpoint, so a resumed
run first cuts the file back to the checkpoint and then appends exactly what the uninterrupted run
would have written.
"""

from __future__ import annotations

import json
import math
from pathlib import Path


class RunLog:
    def __init__(self, path: Path, keep_lines: int | None = None, tensorboard: bool = True):
        self.path = Path(path)
        lines = self.path.read_text(encoding="utf-8").splitlines() if self.path.exists() else []
        if keep_lines is not None:
            lines = lines[:keep_lines]
        self.path.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
        self.lines = len(lines)
        self._file = self.path.open("a", encoding="utf-8")
        self._writer = _tensorboard_writer(self.path.parent / "tensorboard") if tensorboard else None

    def write(self, record: dict) -> None:
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in record.items()}
        self._file.write(json.dumps(clean) + "\n")
        self._file.flush()
        self.lines += 1
        if self._writer is not None:
            kind, step = record.get("type", "train"), record.get("step", 0)
            for key, value in record.items():
                if isinstance(value, (int, float)) and not isinstance(value, bool) and key != "step":
                    self._writer.add_scalar(f"{kind}/{key}", value, step)

    def close(self) -> None:
        self._file.close()
        if self._writer is not None:
            self._writer.close()


def _tensorboard_writer(folder: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # tensorboard is optional
        return None
    return SummaryWriter(str(folder))


def read_records(path: str | Path) -> list[dict]:
    return [json.loads(line) for line in Path(path).read_text(encoding="utf-8").splitlines() if line.strip()]
