"""The ``frinet`` command line: parse, show progress, call library functions, map errors to exit codes.

Each subcommand lives in ``frinet_cli.commands.<name>`` and exposes ``register(app)``; the modules
listed in ``COMMANDS`` are the subcommands that work. Heavy libraries (torch, open3d) are imported inside
the commands so that ``frinet --help`` stays fast.
"""

from __future__ import annotations

import importlib
import inspect
import sys

import typer

from frinet_cli import __version__
from frinet_cli.commands.common import quiet_option, run_guarded, stdout, verbose_option

COMMANDS = ("synth", "preprocess", "train", "predict", "evaluate", "export")

app = typer.Typer(
    name="frinet",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        stdout.print(f"frinet {__version__}")
        raise typer.Exit()


@app.callback()
def main_options(
    verbose: bool = verbose_option(),
    quiet: bool = quiet_option(),
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Turn a 3D scan of a building interior into a clean vector floorplan (FRI-Net).

    Plans are written in the scan's own frame, in metres unless --out-units says otherwise.
    """


def _register_commands() -> None:
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"frinet_cli.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"frinet_cli.commands.{name}":
                continue  # this subcommand is not part of this build
            raise
        module.register(app)
    for command in app.registered_commands:
        command.help = command.help or reflowed_help(inspect.getdoc(command.callback) or "")


def reflowed_help(doc: str) -> str:
    """A docstring as help text that the terminal wraps: each paragraph of prose becomes one line (Typer
    keeps a docstring's own line breaks, which break sentences at odd places in a narrow terminal);
    indented paragraphs, the examples, keep theirs.

    A closing "Examples:" gets a paragraph of its own: Typer dedents the text after the first paragraph
    as a whole, and this unindented line keeps the examples' indentation from being taken away."""
    paragraphs = []
    for paragraph in doc.split("\n\n"):
        lines = paragraph.splitlines()
        if all(line.startswith(" ") for line in lines):
            paragraphs.append(paragraph)
            continue
        prose = " ".join(line.strip() for line in lines)
        if prose.endswith(" Examples:"):
            paragraphs += [prose[: -len(" Examples:")], "Examples:"]
        else:
            paragraphs.append(prose)
    return "\n\n".join(paragraphs)


_register_commands()


def main() -> None:
    sys.exit(run_guarded(app))


if __name__ == "__main__":
    main()
