"""Reading a JSON file with the one error every frinet reader gives: the file and why it failed."""

from __future__ import annotations

import json
from pathlib import Path

from frinet_cli.errors import FormatError


def read_json(path: str | Path, what: str = "file"):
    """The parsed content of ``path``; a missing or unreadable file is a FormatError naming it."""
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FormatError(f"{what} is missing", path) from None
    except json.JSONDecodeError as exc:
        raise FormatError(f"{what} is not JSON ({exc})", path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"{what} is not readable ({exc})", path) from None
