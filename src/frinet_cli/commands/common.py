"""What every subcommand shares: the console, the -v/-q flags, and the error-to-exit-code mapping."""

from __future__ import annotations

import traceback
from dataclasses import dataclass
from enum import Enum

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from frinet_cli.errors import FrinetError, printable_path

console = Console(stderr=True, highlight=False)
stdout = Console(highlight=False)
MAX_REASON = 160  # characters of an error's reason; with its path the line stays about 200


@dataclass
class Settings:
    verbose: bool = False
    quiet: bool = False


settings = Settings()


class ScanUnits(str, Enum):
    """What ``--units`` accepts: the unit of an input scan (pointcloud.units.UNIT_SCALES, or auto)."""

    auto = "auto"
    m = "m"
    cm = "cm"
    mm = "mm"


class UpAxis(str, Enum):
    z = "z"
    y = "y"
    minus_z = "-z"  # upside down
    minus_y = "-y"


def _set_verbose(value: bool) -> None:
    if value:
        settings.verbose, settings.quiet = True, False


def _set_quiet(value: bool) -> None:
    if value and not settings.verbose:
        settings.quiet = True


def verbose_option():
    """``-v/--verbose``, accepted before the command (``frinet -v predict``) and after it (``frinet predict -v``)."""
    return typer.Option(False, "--verbose", "-v", help="More detail (stage times), and a traceback on errors.",
                        callback=_set_verbose, is_eager=True, expose_value=False)


def quiet_option():
    """``-q/--quiet``, accepted before or after the command; ``-v`` wins over it."""
    return typer.Option(False, "--quiet", "-q", help="Only errors and warnings.",
                        callback=_set_quiet, is_eager=True, expose_value=False)


def out_units_option():
    """``--out-units``: the unit of every written plan; checked by the writers' own table."""
    return typer.Option("m", "--out-units", help="Units of the written plan: m, cm, mm, ft or in.")


DEFAULT_VIEWS = 8  # frinet_cli.fitting.FIT_VIEWS, which takes the fitting's imports to read (a test keeps them equal)


def views_option():
    """``--views``: how many of the image's symmetric copies the network proposes rooms on for the fitting."""
    return typer.Option(
        DEFAULT_VIEWS, "--views", min=1, max=8,
        help="With --fit evidence: the network also proposes rooms on this many turned and mirrored copies of "
        "the image (the image itself included), and the fitting counts each room's votes. 1: the image alone "
        "(about 8x less network time; advised for a paper-preset model on a CPU).",
    )


def scale_option():
    return typer.Option(
        None, "--scale", help="PDF only: the drawing scale 1:N, N one of 50, 100, 200. Default: the most detailed fit."
    )


def paper_option():
    return typer.Option(None, "--paper", help="PDF only: A4 or A3. Default: the smaller that fits.")


def orientation_option():
    return typer.Option(None, "--orientation", help="PDF only: landscape or portrait. Default: the one that fits.")


def storey_option():
    """``--storey N|all``: one storey of a building scan (0 = the lowest), or every storey."""
    return typer.Option(
        "all", "--storey", callback=_storey_choice, metavar="N|all",
        help="Which storey of a building scan: its index (0 = the lowest) or all. Each storey is found from the "
        "scan's floor and ceiling slabs and predicted on its own; a scan of one storey is storey 0.",
    )


def _storey_choice(value: str) -> int | None:
    if value is None or value.strip().lower() == "all":
        return None
    try:
        index = int(value)
    except ValueError:
        raise typer.BadParameter(f"must be a storey index (0, 1, ...) or 'all', got {value!r}") from None
    if index < 0:
        raise typer.BadParameter(f"must be 0 or more (0 = the lowest storey), got {index}")
    return index


def info(message: str) -> None:
    if not settings.quiet:
        console.print(_plain(message), soft_wrap=True)  # one line, however long its path: greppable


def detail(message: str) -> None:
    if settings.verbose:
        console.print(f"[dim]{_plain(message)}[/dim]", soft_wrap=True)


def warn(message: str) -> None:
    console.print(f"[yellow]warning:[/yellow] {_plain(message)}", soft_wrap=True)


def _plain(message: str) -> str:
    """A message as plain text: brackets in a file name are not Rich markup, undecodable bytes print as
    ``\\xNN``."""
    return escape(printable_path(message))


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

    1 = bad input or failed processing, 2 = usage; a traceback only with ``--verbose`` (which the option's
    callback has put into ``settings`` by the time anything fails).
    """
    settings.verbose = settings.quiet = False  # set again by the -v/-q callbacks of this run
    try:
        result = app(standalone_mode=False)
        return result if isinstance(result, int) else 0
    except FrinetError as exc:
        if settings.verbose:
            traceback.print_exc()
        console.print(f"[red]error:[/red] {error_line(exc)}", soft_wrap=True)
        return exc.exit_code
    except typer.Exit as exc:
        return exc.exit_code
    except KeyboardInterrupt:
        console.print("[red]error:[/red] interrupted")
        return 130
    except Exception as exc:
        if _is_click_exception(exc):
            return _report_click_exception(exc)
        if settings.verbose:  # a bug: still one line unless --verbose asks for the traceback
            traceback.print_exc()
        reason = one_line(f"internal error: {exc.__class__.__name__}: {exc}")
        console.print(f"[red]error:[/red] {escape(reason)} (run with -v for details)", soft_wrap=True)
        return 1


def error_line(exc: FrinetError) -> str:
    """``<path>: <reason>`` on one line, the reason cut to MAX_REASON characters, safe for Rich markup."""
    reason = one_line(exc.reason)
    return escape(f"{printable_path(exc.path)}: {reason}" if exc.path else reason)


def one_line(text: str) -> str:
    text = " ".join(str(text).split())  # whatever a library put into it, one line
    return text if len(text) <= MAX_REASON else text[: MAX_REASON - 1] + "…"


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
    message = one_line(exc.format_message().replace("Value error, ", ""))  # Typer's wording, not the user's
    ctx = getattr(exc, "ctx", None)
    see = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
    console.print(f"[red]error:[/red] {escape(message)}{escape(see)}", soft_wrap=True)
    return int(exc.exit_code)
