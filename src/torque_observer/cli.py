"""The single ``torque-observer`` entry point: one small module per subcommand.

Each subcommand module provides ``add_arguments(parser)`` and ``run(args) -> int``; ``args``
also carries ``command_argv``, the subcommand's own arguments. Only this module reads
``sys.argv`` and configures logging. Errors of the :class:`TorqueObserverError` tree print one
line and exit 1 (``--debug`` shows the traceback); other exit codes are the subcommand's.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from .errors import TorqueObserverError

#: subcommand -> (module under torque_observer.commands, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "check-config": ("check_config", "validate a configuration file and print the effective one"),
    "run": ("run", "the daemon: wheel speeds and loads in, estimates out, on a CAN bus"),
    "replay": ("replay", "a recorded CAN log through the daemon, estimate frames out"),
    "demo": ("demo", "the daemon against the simulator on an in-process bus, beside the truth"),
    "inject": ("inject", "run a simulator scenario: frames to a bus or a log, truth CSV, plot"),
    "evaluate": ("evaluate", "scenarios through the replay path vs the truth: tables, plots"),
    "calibrate": ("calibrate", "fit the tyre law (c1, c2, c3 per axle, radius) from known torques"),
}


#: modules a command's process never imports: python-can loads its ASAM MDF 4 support on
#: ``import can`` whenever asammdf is installed (the ``mf4`` extra), and with it pandas, lxml and
#: canmatrix, 64 MB of the daemon's 98 MB RSS (docs/daemon.md, "Memory"). ``run`` reads and
#: writes no file, so its process keeps them out; the other commands may read .mf4 logs.
KEEP_OUT: dict[str, tuple[str, ...]] = {"run": ("asammdf",)}


def _command(argv: Sequence[str]) -> str | None:
    """The subcommand's name: the first token that is one (global options are flags only)."""
    return next((a for a in argv if a in COMMANDS), None)


def keep_out(command: str | None) -> None:
    """Make ``import`` of ``command``'s :data:`KEEP_OUT` modules fail as if they were not
    installed (a ``None`` in ``sys.modules`` does that), unless one is imported already.

    For a process that runs one command: :func:`main` calls it only for its own command line,
    never for an ``argv`` given in-process (a test's, which must not change the imports of the
    tests after it)."""
    for module in KEEP_OUT.get(command or "", ()):
        sys.modules.setdefault(module, None)  # type: ignore[arg-type]


#: the global flags, dropped from ``command_argv`` (they do not change a command's output)
GLOBAL_FLAGS = ("--debug", "-v", "--verbose", "-q", "--quiet")


def _global_options(p: argparse.ArgumentParser, default: object) -> None:
    """The options every subcommand takes, before or after its name (``run -v`` as
    ``-v run``): on the subparsers their default is SUPPRESS, so an option given before the
    subcommand is not reset by the subparser."""
    p.add_argument("--debug", action="store_true", default=default,
                   help="debug logging and tracebacks")
    p.add_argument("-v", "--verbose", action="store_true", default=default,
                   help="more log output")
    p.add_argument("-q", "--quiet", action="store_true", default=default,
                   help="errors only on stderr (no start-up, summary or advisory lines)")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="torque-observer",
        description="Wheel-torque observer from wheel speeds and bearing loads on CAN.",
    )
    parser.add_argument("--version", action="version",
                        version=f"torque-observer {__version__}")
    _global_options(parser, False)
    common = argparse.ArgumentParser(add_help=False)
    _global_options(common, argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text, parents=[common])
        mod = importlib.import_module(f"torque_observer.commands.{module}")
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    if argv is None:
        keep_out(_command(sys.argv[1:]))
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    # the subcommand's own arguments (global options are flags only, so its name is the first
    # token equal to it), for a command that reports how to reproduce its output
    args.command_argv = [a for a in argv[argv.index(args.command) + 1:] if a not in GLOBAL_FLAGS]
    # -q: errors only (no start line, no warnings), as can-utils' and python-can's tools do
    level = (logging.DEBUG if args.debug else logging.INFO if args.verbose
             else logging.ERROR if args.quiet else logging.WARNING)
    logging.basicConfig(
        level=level, stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s", force=True
    )
    try:
        return int(args._run(args))
    except TorqueObserverError as err:
        if args.debug:
            raise
        msg = str(err)
        print(f"torque-observer {args.command}: error: {msg}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # the reader of a pipeline (replay -o - | head) went away: not an error of ours; point
        # stdout at /dev/null so that the interpreter's final flush does not complain
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
