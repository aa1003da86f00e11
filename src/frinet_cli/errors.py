"""The one error hierarchy every command maps to a one-line message and an exit code.

Library code raises these; the CLI prints ``error: <file>: <reason>`` and exits with ``exit_code``.
"""

from __future__ import annotations

from pathlib import Path


class FrinetError(Exception):
    """Base class: a failure the user can act on, reported without a traceback."""

    exit_code = 1

    def __init__(self, reason: str, path: str | Path | None = None):
        super().__init__(reason)
        self.reason = reason
        self.path = None if path is None else str(path)

    def __str__(self) -> str:
        return f"{printable_path(self.path)}: {self.reason}" if self.path else self.reason


def printable_path(path: str | Path) -> str:
    """``path`` as text any terminal can show: bytes that are not UTF-8 (kept by Python as surrogates)
    become ``\\xNN`` escapes instead of failing the print."""
    return str(path).encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


class InputError(FrinetError):
    """A file or value given to frinet cannot be used (missing, malformed, out of range)."""


class FormatError(InputError):
    """A file exists but is not in the format its name or the option says."""


class ConfigError(FrinetError):
    """A configuration, preset or checkpoint does not fit what was asked of it."""


class OutputError(FrinetError):
    """An output cannot be written (missing folder, permissions, unknown extension)."""


class UsageError(FrinetError):
    """The command line itself is wrong (conflicting or missing options)."""

    exit_code = 2
