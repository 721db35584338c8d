"""The ``aeroride`` command line (Typer): parse options, call the library, print and save.

A thin layer over the library. :data:`app` is the Typer app; each command group lives in
its own module and adds its commands with ``register(app)``: :mod:`.single` (``trim``,
``modes``, ``response``, ``pmi``), :mod:`.sweep` (``sweep``, ``batch``), :mod:`.paper`,
:mod:`.rig`, :mod:`.fit`, :mod:`.optimise`, :mod:`.simulate` and :mod:`.report`.
What they share (option types, settings, loading, errors, output) is in :mod:`.common`.
Nothing outside this package imports it.

See ``docs/cli.md`` for every command, option, column and key.
"""

from __future__ import annotations

from typing import Annotated

import typer

from aeroride_cli import __version__
from aeroride_cli.cli import fit, optimise, paper, report, rig, simulate, single, sweep

__all__ = ["app", "main"]

app = typer.Typer(
    name="aeroride",
    help="Pitch moment index (PMI) of high-downforce race cars: trim, modes, frequency "
         "response and the index of a 4-DoF half car with bump stops and an aero map.",
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


@app.callback(invoke_without_command=True)
def _root(
    ctx: typer.Context,
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.",
                                          is_eager=True)] = False,
) -> None:
    """Pitch moment index (PMI) of high-downforce race cars."""
    if version:
        typer.echo(f"aeroride {__version__}")
        raise typer.Exit(0)
    if ctx.invoked_subcommand is None:
        typer.echo(ctx.get_help())
        raise typer.Exit(0)


def main() -> None:
    """Entry point of the ``aeroride`` console script."""
    app(prog_name="aeroride")


single.register(app)
sweep.register(app)
paper.register(app)
rig.register(app)
fit.register(app)
optimise.register(app)
simulate.register(app)
report.register(app)
