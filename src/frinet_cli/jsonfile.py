"""Reading a JSON file with the one error every frinet reader gives: the file and why it failed."""

from __future__ import annotations

import json
from pathlib import Path

from frinet_cli.checks import os_reason
from frinet_cli.errors import FormatError


def read_json(path: str | Path, what: str = "file"):
    """The parsed content of ``path``; a missing, unreadable or malformed file is a FormatError naming it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FormatError(f"{what} is missing", path) from None
    except UnicodeDecodeError as exc:
        raise FormatError(f"{what} is not UTF-8 text (byte {exc.start})", path) from None
    except OSError as exc:
        raise FormatError(f"{what} {os_reason(exc)}", path) from None
    try:
        return json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as exc:
        reason = "is empty" if not text.strip() else f"is not JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
        raise FormatError(f"{what} {reason}", path) from None
    except _NonFiniteNumber as exc:
        raise FormatError(f"{what} is not JSON ({exc} is not a JSON number)", path) from None
    except RecursionError:
        raise FormatError(f"{what} is nested too deeply to be read", path) from None


class _NonFiniteNumber(ValueError):
    pass


def _refuse_constant(name: str):
    # Python's json accepts NaN and Infinity, which are not JSON and which no frinet file holds.
    raise _NonFiniteNumber(name)
