"""The ``hmlv`` command line: click only.

Each command parses its flags into option dataclasses, calls the library, and
turns :class:`hmlv.errors.HmlvError` into a message on stderr and an exit status
(2 for bad input).  Nothing else in hmlv prints or exits.

Alchemy's commands take single-dash long flags (``-bp``, ``-maxSteps``); those
commands accept them exactly as Alchemy spells them.
"""

from __future__ import annotations

import functools
import os
import sys

import click

from hmlv.errors import HmlvError

__all__ = ["main"]


def handle_errors(func):
    """Run a command body; report HmlvError as ``file:line:col: error: ...`` and exit."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except HmlvError as error:
            if os.environ.get("HMLV_DEBUG"):
                raise
            click.echo(str(error), err=True)
            sys.exit(error.exit_status)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(130)

    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="hmlv")
def main() -> None:
    """hmlv: Markov logic (Alchemy-compatible) and hierarchical MLN vision."""


# --- language commands (check) ---------------------------------------------

# --- grounding and inference commands (infer, ground) ----------------------

# --- learning commands (learnwts) ------------------------------------------

# --- vision commands (extract, synth, render) ------------------------------

# --- hierarchy commands (detect) --------------------------------------------

# --- evaluation commands (evaluate, experiment) -----------------------------


if __name__ == "__main__":  # pragma: no cover
    main()
