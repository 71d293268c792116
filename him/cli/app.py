"""The ``him`` command.

Verbs that need only the recognition library are defined here. Every verb's errors of the package
(and ``OSError``) become one line ``him VERB: error: …`` and exit code 2; Ctrl-C becomes
``him VERB: interrupted`` and exit code 130. Verbs that need the simulator
(``generate``, ``snapshot``, …) live in :mod:`teleop` and register themselves through the entry-point
group ``him.commands`` (see ``pyproject.toml``), so :mod:`him` never imports the simulator.
"""

from __future__ import annotations

import argparse
import logging
import os
import select
import sys
from collections.abc import Sequence
from importlib.metadata import entry_points

from him import __version__
from him.cli.argtypes import BROKEN_PIPE, INTERRUPTED
from him.errors import HimError
from him.motions import MOTIONS

__all__ = ["build_parser", "main"]

log = logging.getLogger(__name__)


def _cmd_motions(args: argparse.Namespace) -> int:
    for m in MOTIONS:
        print(
            f"{m.id}  {m.display_name:<10} {m.name:<15} {'+'.join(f[0].upper() for f in m.fingers):<10} "
            f"{m.object:<7} {m.definition}"
        )
    return 0


def _register_motions(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "motions",
        help="list the ten in-hand motions",
        description="List the ten in-hand motions: id, name, fingers (T I M R L) and object.",
    )
    p.set_defaults(func=_cmd_motions)


DESCRIPTION = """\
Human in-hand motion recognition (sEMG + Kinect, ADAG-SVM) and skill transfer
to a simulated dexterous hand."""

EPILOG = """\
quick start:
  him demo                                  the whole loop: data, model, report, robot hand video
  him generate --preset mini --out mini     a small synthetic data set (~10 s)
  him experiment mini --out report          the paper's evaluation on it
  him train mini --out model.skops          a recogniser of the ten motions
  him evaluate model.skops mini             its accuracy on a data set

'him COMMAND --help' describes a command and its options."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every verb, built-in and registered by entry points."""
    parser = argparse.ArgumentParser(
        prog="him",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"him {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging (-v, -vv)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    _register_motions(sub)
    from him.cli import importing as importing_cli
    from him.cli import recognition as recognition_cli  # loads scikit-learn: inside main's Ctrl-C guard
    from him.cli import stream as stream_cli

    recognition_cli.register(sub)
    stream_cli.register(sub)
    importing_cli.register(sub)
    for ep in sorted(entry_points(group="him.commands"), key=lambda e: e.name):
        try:
            register = ep.load()
        except ImportError as exc:  # a verb whose dependencies are missing must not break the others
            log.debug("command %s unavailable: %s", ep.name, exc)
            continue
        register(sub)
    return parser


def _stdout_reader_gone() -> bool:
    """Whether standard output is a pipe whose reader has closed it (``him motions | head -3``)."""
    try:
        fd = sys.stdout.fileno()
        poller = select.poll()
    except (AttributeError, OSError, ValueError):  # no file descriptor (captured), or no poll()
        return False
    poller.register(fd, select.POLLOUT)
    return any(ev & select.POLLERR for _, ev in poller.poll(0))


def _quiet_stdout() -> None:
    """Point standard output at the null device, so that flushing it at exit raises nothing."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``him`` console script; returns the process exit code.

    Output piped into a reader that stops early (``him motions | head -3``) ends the verb quietly with
    exit code 141 (128 + SIGPIPE), as a shell tool does; a broken pipe of anything else (the video
    encoder, say) is an error like any other.
    """
    try:
        try:
            return _main(argv)
        finally:  # what is still buffered, now (a broken pipe at exit would be printed, not handled)
            if sys.stdout is not None:
                sys.stdout.flush()
    except BrokenPipeError:
        if not _stdout_reader_gone():
            raise
        _quiet_stdout()
        return BROKEN_PIPE


def _main(argv: Sequence[str] | None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:  # while the verbs of other packages load
        print("him: interrupted", file=sys.stderr)
        return INTERRUPTED
    logging.basicConfig(
        level=[logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)],
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (HimError, OSError) as exc:  # the package's errors, and files that cannot be read or written
        if isinstance(exc, BrokenPipeError) and _stdout_reader_gone():
            raise  # main ends the verb quietly
        log.debug("%s failed", args.command, exc_info=True)
        print(f"him {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C in a verb that does not report it itself: one line, no traceback
        print(f"him {args.command}: interrupted", file=sys.stderr)
        return INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
