"""Rewrite the scene evidence (``evidence/<split>/<id>.npz``) of a synthetic dataset from its scans.

For datasets generated before the evidence existed, or before its extraction changed: each scan is
preprocessed again with the dataset's own settings into the image frame stored beside its image (the
evidence must describe that image), and the evidence is written atomically.
Finished scenes are not skipped: the point is to replace them.

Run: ``.venv/bin/python scripts/refresh_evidence.py DATA_ROOT [--split test]``
"""

from __future__ import annotations

import argparse
import json
from dataclasses import fields
from pathlib import Path

from frinet_cli.core.evidence import write_evidence
from frinet_cli.core.transform import ImageTransform
from frinet_cli.pointcloud.config import PreprocessConfig
from frinet_cli.pointcloud.preprocess import preprocess_file


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("--split", default="test")
    args = parser.parse_args()
    settings = json.loads((args.root / "dataset.json").read_text(encoding="utf-8"))["settings"]
    known = {f.name for f in fields(PreprocessConfig)}
    params = {k: v for k, v in settings["preprocess"].items() if k in known}
    params["units"] = settings["units"] if settings["units"] in ("m", "mm") else "auto"  # "mixed": per scan
    config = PreprocessConfig(**params)
    scans = sorted((args.root / "scans" / args.split).glob("*.ply"))
    for index, scan in enumerate(scans):
        stem = scan.name.removesuffix(".ply")
        stored = args.root / "transforms" / args.split / f"{stem}.json"
        if not stored.is_file():
            continue
        result = preprocess_file(scan, config, frame=ImageTransform.from_json(stored.read_text(encoding="utf-8")))
        write_evidence(args.root / "evidence" / args.split / f"{stem}.npz", result.evidence)
        print(f"{index + 1}/{len(scans)} {stem}: {len(result.evidence.faces)} faces", flush=True)


if __name__ == "__main__":
    main()
