"""Cheap checks of the files a command is given, made before any model is loaded or large file read.

Each failure is an :class:`InputError` (or :class:`FormatError`) whose reason is short and in frinet's
words, so that ``error: <path>: <reason>`` fits on one line whatever the operating system said.
"""

from __future__ import annotations

import errno
import os
import stat
import zipfile
from pathlib import Path

from frinet_cli.errors import FormatError, InputError

ZIP_MAGIC = b"PK\x03\x04"


def readable_file(path: str | Path, what: str = "file") -> Path:
    """``path`` as a Path once it is known to be a regular, readable, non-empty file."""
    path = Path(path)
    try:
        info = path.stat()
        if stat.S_ISDIR(info.st_mode):
            raise InputError(f"{what} is a folder, not a file", path)
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"{what} is not a regular file", path)
        with open(path, "rb"):
            pass
    except OSError as exc:
        raise InputError(f"{what} {os_reason(exc)}", path) from None
    if info.st_size == 0:
        raise FormatError(f"{what} is empty", path)
    return path


def readable_folder(path: str | Path, what: str = "folder") -> Path:
    """``path`` as a Path once it is known to be a folder whose entries can be listed."""
    path = Path(path)
    try:
        info = path.stat()
        if not stat.S_ISDIR(info.st_mode):
            raise InputError(f"{what} is a file, not a folder", path)
        os.listdir(path)
    except OSError as exc:
        raise InputError(f"{what} {os_reason(exc)}", path) from None
    return path


def torch_archive(path: str | Path, what: str = "checkpoint") -> Path:
    """A readable file in ``torch.save``'s zip format; anything else (a bare pickle, random bytes, a
    truncated download) is refused here, before torch's unpickler ever sees it."""
    path = readable_file(path, what)
    with open(path, "rb") as handle:
        magic = handle.read(len(ZIP_MAGIC))
    if magic != ZIP_MAGIC:
        raise FormatError(f"{what} is not a PyTorch file (torch.save writes a zip archive)", path)
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
    except (zipfile.BadZipFile, OSError, EOFError):
        raise FormatError(f"{what} is a damaged or truncated zip archive", path) from None
    if not any(name.endswith("data.pkl") for name in names):
        raise FormatError(f"{what} is a zip archive but not one written by torch.save", path)
    return path


def os_reason(exc: OSError) -> str:
    """What an OSError means for the file it was about, in a few words."""
    if isinstance(exc, FileNotFoundError):
        return "does not exist"
    if isinstance(exc, NotADirectoryError):
        return "does not exist (a folder in its path is a file)"
    if isinstance(exc, PermissionError):
        return "is not readable (permission denied)"
    if isinstance(exc, IsADirectoryError):
        return "is a folder, not a file"
    if exc.errno == errno.ENAMETOOLONG:
        return "has a name that is too long"
    if exc.errno == errno.ELOOP:
        return "is a symbolic link loop"
    return f"cannot be read ({os.strerror(exc.errno) if exc.errno else exc.__class__.__name__})"
