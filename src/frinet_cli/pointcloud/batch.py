"""Preprocess a folder of scans: one output per scan, finished ones skipped, failures reported, not fatal.

A scan counts as finished when its output exists, is newer than the scan, and records the same input
size and the same parameters. Work runs in ``workers`` processes (spawned, so Open3D's thread pools are
never forked); outcomes come back in completion order for a progress bar.
"""

from __future__ import annotations

import json
import time
import zipfile
from collections import Counter
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from frinet_cli.errors import FrinetError, InputError
from frinet_cli.pointcloud.config import PreprocessConfig
from frinet_cli.pointcloud.io import SUPPORTED_EXTENSIONS
from frinet_cli.pointcloud.preprocess import preprocess_file
from frinet_cli.pointcloud.result import OUTPUT_SUFFIX


@dataclass(frozen=True)
class BatchItem:
    source: Path
    output: Path
    preview: Path | None = None


@dataclass(frozen=True)
class BatchOutcome:
    item: BatchItem
    status: str  # "done" | "skipped" | "failed"
    message: str
    seconds: float


def find_scans(folder: str | Path, recursive: bool = False) -> list[Path]:
    """Scan files in ``folder`` (sorted), by extension."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError("not a folder", folder)
    candidates = folder.rglob("*") if recursive else folder.iterdir()
    return sorted(p for p in candidates if p.is_file() and p.suffix.lower() in SUPPORTED_EXTENSIONS)


def plan_batch(scans: list[Path], root: Path, out_dir: Path, preview_dir: Path | None = None) -> list[BatchItem]:
    """One item per scan; sub-folders of ``root`` are mirrored under ``out_dir`` (and ``preview_dir``)."""
    items = []
    for scan in scans:
        relative = scan.relative_to(root)
        output = out_dir / relative.with_name(scan.stem + OUTPUT_SUFFIX)
        preview = None if preview_dir is None else preview_dir / relative.with_name(scan.stem + ".png")
        items.append(BatchItem(scan, output, preview))
    clashes = sorted(str(output) for output, n in Counter(item.output for item in items).items() if n > 1)
    if clashes:
        raise InputError(f"several scans would write the same output (same name, other extension): {clashes[0]}", root)
    return items


def is_finished(item: BatchItem, config: PreprocessConfig) -> bool:
    if not item.output.is_file() or item.output.stat().st_mtime < item.source.stat().st_mtime:
        return False
    if item.preview is not None and not item.preview.is_file():
        return False
    try:
        with np.load(item.output, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError):
        return False
    return meta.get("params") == config.to_dict() and meta.get("input", {}).get("bytes") == item.source.stat().st_size


def run_batch(
    items: list[BatchItem], config: PreprocessConfig, workers: int = 1, redo: bool = False
) -> Iterator[BatchOutcome]:
    """Yield one outcome per item as it completes."""
    todo = []
    for item in items:
        if not redo and is_finished(item, config):
            yield BatchOutcome(item, "skipped", "already done", 0.0)
        else:
            todo.append(item)
    if workers <= 1 or len(todo) <= 1:
        for item in todo:
            yield process_item(item, config)
        return
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(process_item, item, config) for item in todo]
        for future in as_completed(futures):
            yield future.result()


def process_item(item: BatchItem, config: PreprocessConfig) -> BatchOutcome:
    """Preprocess one scan; a failure becomes a ``failed`` outcome so the batch goes on."""
    from frinet_cli.pointcloud.preview import save_preview

    start = time.perf_counter()
    try:
        item.output.parent.mkdir(parents=True, exist_ok=True)
        result = preprocess_file(item.source, config)
        result.save(item.output)
        if item.preview is not None:
            item.preview.parent.mkdir(parents=True, exist_ok=True)
            save_preview(result, item.preview)
    except FrinetError as exc:
        return BatchOutcome(item, "failed", exc.reason, time.perf_counter() - start)
    except OSError as exc:
        return BatchOutcome(item, "failed", f"cannot write: {exc}", time.perf_counter() - start)
    except Exception as exc:  # a bug on one scan must not end a batch of thousands; it is reported
        return BatchOutcome(
            item, "failed", f"internal error: {exc.__class__.__name__}: {exc}", time.perf_counter() - start
        )
    walls = len(result.meta["wall_planes"])
    return BatchOutcome(item, "done", f"{walls} wall planes", time.perf_counter() - start)
