"""The ``homewind`` command line: one module per command group, each with ``register(subparsers)``.

Exit status: 0 on success, 2 on bad input (one line ``FILE:LINE: what is wrong``
on stderr, nothing on stdout), 1 on an unexpected failure.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from homewind import __version__
from homewind.errors import HomewindError, RequestError

# command-group modules under homewind.cli; each defines register(subparsers)
COMMAND_MODULES = ("analyze", "rescue", "replay", "synth", "serve")
DESCRIPTION = ("Could this drone have flown itself home when its GNSS was jammed? Homewind reads a DJI flight log "
               "(and an optional TriSonica anemometer log), cuts GNSS, and flies the return-home methods in a "
               "simulator.")
EPILOG = ("Start with `homewind analyze LOG`, then `homewind rescue LOG`; `homewind serve` opens the dashboard. "
          "`homewind COMMAND --help` explains each command. Units: metres, seconds, m/s.")


# request field -> the option that sets it, so a refusal names what the user typed ("--draws: ...", not
# "draws: ..."); a simulator field comes from --set FIELD=VALUE (or --gamma, --wind: --set names them too)
CLI_FLAGS = {
    "preset": "--preset", "methods": "--method", "alpha": "--alpha", "beta": "--beta", "sign": "--sign",
    "epsilon": "--epsilon", "ratio_clip": "--ratio-clip", "lasso_lambda": "--lambda", "lasso_train": "--train",
    "draws": "--draws", "seed": "--seed", "loss_time_s": "--loss-time", "instants": "--loss-sweep",
    "loss_sweep": "--loss-sweep", "alphas": "--alphas", "betas": "--betas", "clock_offset_s": "--clock-offset",
    "orientuv": "--orientuv", "mapping": "--mapping", "airflow": "--airflow", "anemometer": "--anemometer",
    "anemometer_order": "--anemometer-order", "anemometer_rate_hz": "--anemometer-rate",
    "anemometer_start_utc": "--anemometer-start", "scheduler": "--scheduler", "utc_offset_h": "--utc-offset",
}


def cli_message(exc: HomewindError) -> str:
    """The one line a refusal prints: a request field is named by the option that sets it."""
    field = getattr(exc, "field", None)
    if isinstance(exc, RequestError) and field:
        flag = CLI_FLAGS.get(field)
        if flag is None and field.startswith("overrides."):
            flag = f"--set {field.removeprefix('overrides.')}"
        if flag is not None:
            return f"{flag}: {exc.message}".replace("\n", " ")
    return str(exc).replace("\n", " ")


class Formatter(argparse.HelpFormatter):
    """Help text wrapped to the terminal, except example blocks (paragraphs with indented lines) kept as written."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        paragraphs = text.split("\n\n")
        out = [p if "\n  " in p else super(Formatter, self)._fill_text(p, width, indent) for p in paragraphs]
        return "\n\n".join(out)


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``homewind rescue: argument --preset: invalid choice ...`` and exit 2.

    The same shape as every other bad input of the command line (one line on stderr,
    nothing on stdout), instead of argparse's usage block. Help uses :class:`Formatter`.
    """

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", Formatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (every sub-command)."""
    parser = Parser(prog="homewind", description=DESCRIPTION, epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"homewind {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"homewind.cli.{name}")
        module.register(sub)
    return parser



def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a refused option (2): a status, like every other end
        return int(exc.code or 0)
    try:
        return int(args.func(args) or 0)
    except HomewindError as exc:
        print(cli_message(exc), file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"{exc.filename}: no such file", file=sys.stderr)
        return 2
    except IsADirectoryError as exc:
        print(f"{exc.filename}: is a directory, expected a file", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (`homewind sweep ... | head`): not an error of ours; point
        # stdout at /dev/null so the interpreter's final flush does not raise again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
