"""What every subcommand shares: the console, global flags, and the error-to-exit-code mapping."""

from __future__ import annotations

import sys
import traceback
from dataclasses import dataclass

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from frinet_cli.errors import FrinetError

console = Console(stderr=True, highlight=False)
stdout = Console(highlight=False)


@dataclass
class Settings:
    verbose: bool = False
    quiet: bool = False


settings = Settings()


def info(message: str) -> None:
    if not settings.quiet:
        console.print(message, soft_wrap=True)  # one line, however long its path: greppable


def detail(message: str) -> None:
    if settings.verbose:
        console.print(f"[dim]{message}[/dim]")


def warn(message: str) -> None:
    console.print(f"[yellow]warning:[/yellow] {message}", soft_wrap=True)


def progress() -> Progress:
    """A Rich progress bar on stderr; silent under ``--quiet``."""
    return Progress(
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.fields[status]}"),
        console=console,
        disable=settings.quiet,
        transient=False,
    )


def run_guarded(app: typer.Typer) -> int:
    """Run the Typer app and turn every failure into one line on stderr and an exit code.

    1 = bad input or failed processing, 2 = usage; a traceback only with ``--verbose``.
    """
    verbose = "-v" in sys.argv[1:] or "--verbose" in sys.argv[1:]
    try:
        result = app(standalone_mode=False)
        return result if isinstance(result, int) else 0
    except FrinetError as exc:
        if verbose:
            traceback.print_exc()
        console.print(f"[red]error:[/red] {exc}", soft_wrap=True)
        return exc.exit_code
    except typer.Exit as exc:
        return exc.exit_code
    except KeyboardInterrupt:
        console.print("[red]error:[/red] interrupted")
        return 130
    except Exception as exc:
        if _is_click_exception(exc):
            return _report_click_exception(exc)
        if verbose:  # a bug: still one line unless --verbose asks for the traceback
            traceback.print_exc()
        console.print(
            f"[red]error:[/red] internal error: {exc.__class__.__name__}: {exc} (run with -v for details)",
            soft_wrap=True,
        )
        return 1


def _is_click_exception(exc: Exception) -> bool:
    # Typer >= 0.20 vendors click under typer._click; older releases raise click's own classes.
    # Both share this shape, so match on it rather than on one module's class.
    return type(exc).__name__ in {"Exit", "Abort"} or (
        hasattr(exc, "exit_code") and hasattr(exc, "format_message")
    )


def _report_click_exception(exc: Exception) -> int:
    name = type(exc).__name__
    if name == "Exit":
        return int(getattr(exc, "exit_code", 0) or 0)
    if name == "Abort":
        console.print("[red]error:[/red] aborted")
        return 130
    if name == "NoArgsIsHelpError":
        exc.show()  # typer prints the help text for a bare group
        return 2
    console.print(f"[red]error:[/red] {exc.format_message()}", soft_wrap=True)
    ctx = getattr(exc, "ctx", None)
    if ctx is not None:
        console.print(f"see '{ctx.command_path} --help'")
    return int(exc.exit_code)
