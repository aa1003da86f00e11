"""Write-then-rename, so that a failure never leaves a half-written output file behind."""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from frinet_cli.errors import OutputError


def check_writable(path: str | Path) -> Path:
    """Fail early, with a clear message, when ``path`` cannot be created."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        missing = next((p for p in [parent, *parent.parents] if p.exists()), None)
        if missing is not None and not missing.is_dir():
            raise OutputError(f"cannot be written: {missing} is a file, not a folder", path)
        raise OutputError(f"output folder {parent} does not exist", path)
    if not os.access(parent, os.W_OK):
        raise OutputError(f"output folder {parent} is not writable", path)
    if path.is_dir():
        raise OutputError("output path is a folder", path)
    return path


def check_output_folder(path: str | Path) -> Path:
    """Fail early, with a clear message, unless ``path`` is a folder or can be made one."""
    path = Path(path)
    existing = next(p for p in [path, *path.parents] if p.exists())
    if not existing.is_dir():
        if existing == path:
            raise OutputError("output path exists and is not a folder", path)
        raise OutputError(f"output folder cannot be created: {existing} is a file", path)
    if not os.access(existing, os.W_OK):
        raise OutputError(f"output folder {existing} is not writable", path)
    return path


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only if the block succeeds.

    The temporary name keeps the final suffix, so libraries that pick a format by extension (numpy's
    ``.npz``, PIL's ``.png``) behave as they would on the real name.
    An OSError while writing (a full disk, a read-only file system) becomes an OutputError naming
    ``path``; the temporary file is removed whatever the failure.
    """
    path = check_writable(path)
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    except OSError as exc:
        raise OutputError(f"cannot be written ({_write_reason(exc)})", path) from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot be written ({_write_reason(exc)})", path) from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _write_reason(exc: OSError) -> str:
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return "no space left on the device"
    if exc.errno == errno.EROFS:
        return "read-only file system"
    if exc.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    return os.strerror(exc.errno).lower() if exc.errno else exc.__class__.__name__


def write_text(path: str | Path, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
