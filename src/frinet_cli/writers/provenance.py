"""What a written plan says about where it came from: each room's one-line provenance (DXF extended data,
SVG description), and the plan's provenance made fit to send to a client.

A plan names its inputs (the scan, the checkpoint) by file name and sha256 checksum, never by the path
they had on the user's machine: :func:`public_provenance` rewrites every path in the provenance at write
time, so every writer gets the same.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from frinet_cli.core.floorplan import Room

_CHUNK = 1 << 20
FILE_KEYS = ("input", "checkpoint")  # provenance members that name a file, however it was given
_checksums: dict[tuple[str, int, int], str] = {}  # (path, size, mtime) -> sha256: several writers, one read


def room_provenance(room: Room) -> str:
    """``source=both; support=0.97``: who proposed the room, and how much of its outline is on scanned walls
    (``support=none`` when the room was never fitted to a scan)."""
    support = "none" if room.support is None else f"{room.support:.4f}"
    return f"source={room.source}; support={support}"


def public_provenance(value, names_file: bool = False):
    """``value`` (JSON-able provenance) with every file path replaced by ``{"file": name, "sha256": ...}``
    (the checksum when the file is there to read): the members :data:`FILE_KEYS`, any absolute path, and
    any relative one that names a file."""
    if isinstance(value, dict):
        return {key: public_provenance(item, key in FILE_KEYS) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [public_provenance(item) for item in value]
    if isinstance(value, str) and value and (names_file or _is_path(value)):
        path = Path(value)
        checksum = _sha256(path)
        return {"file": path.name} | ({"sha256": checksum} if checksum else {})
    return value


def input_name(provenance: dict) -> str | None:
    """The scanned file's name, for a title block: the scan the preprocess read (``input_meta.input.file``),
    with the file predict was given when that was another (a ``.frinet.npz``)."""
    value = public_provenance(provenance.get("input"), names_file=True)
    given = value.get("file") if isinstance(value, dict) else (str(value) if value else None)
    meta = provenance.get("input_meta")
    scanned = meta.get("input") if isinstance(meta, dict) else None
    scan = scanned.get("file") if isinstance(scanned, dict) else None
    if scan and given and scan != given:
        return f"{scan} (via {given})"
    return scan or given


def _is_path(text: str) -> bool:
    if "\n" in text or len(text) > 4096:
        return False
    path = Path(text)
    try:
        return path.is_absolute() or ("/" in text or "\\" in text) and path.is_file()
    except OSError:
        return False


def _sha256(path: Path) -> str | None:
    try:
        stat = path.stat()
    except OSError:
        return None
    if not path.is_file():
        return None
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns)
    if key not in _checksums:
        digest = hashlib.sha256()
        with open(path, "rb") as handle:
            for chunk in iter(lambda: handle.read(_CHUNK), b""):
                digest.update(chunk)
        _checksums[key] = digest.hexdigest()
    return _checksums[key]
