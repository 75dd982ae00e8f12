"""The ``vlab`` command (contracts in ``notes/contracts.md``).

Each subcommand lives in its own module of this package, which defines

``COMMAND`` (the subcommand name), ``HELP`` (one line),
``add_arguments(parser)`` and ``handle(args) -> int`` (the exit code).

Modules are discovered at start-up, so adding a subcommand never edits
this file.  Bad input ends with exit code 2 and a one-line message naming
the key and value; an aborted test is a result, written in full, with exit
code 3 from ``vlab run`` (0 with ``--allow-abort``); 130 is an interrupt.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import signal
import sys

from numpy.linalg import LinAlgError

from vlab.core.errors import ModelError, ScenarioError

__all__ = ["main", "subcommands"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        sys.stderr.write(f"vlab: error: {message}\n")
        raise SystemExit(2)


def subcommands() -> dict:
    """``{name: module}`` of every subcommand module in :mod:`vlab.cli`."""
    found = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        name = getattr(mod, "COMMAND", None)
        if name is not None:
            found[name] = mod
    return found


def _parser(commands: dict) -> argparse.ArgumentParser:
    from vlab import __version__

    p = _Parser(
        prog="vlab", description="vlab: a virtual laboratory for real-time hybrid simulation",
        epilog="exit codes: 0 completed, 2 bad input (one line naming the key and value), "
               "3 the test aborted (vlab run; the run folder says why), 130 interrupted")
    p.add_argument("--version", action="version", version=f"vlab {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, mod in commands.items():
        mod.add_arguments(sub.add_parser(name, help=mod.HELP, description=mod.HELP))
    return p


def _terminate(signum, frame) -> None:
    """SIGTERM as Ctrl-C: a run stops and writes what it simulated (exit 130)."""
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``vlab`` console command; returns the exit code."""
    installed = False
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        try:
            signal.signal(signal.SIGTERM, _terminate)
            installed = True
        except ValueError:  # not the main thread: leave signals alone
            pass
    try:
        return _main(argv)
    finally:
        if installed:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _main(argv: list[str] | None) -> int:
    commands = subcommands()
    args = _parser(commands).parse_args(argv)
    try:
        return int(commands[args.command].handle(args))
    except (ScenarioError, ModelError) as exc:
        sys.stderr.write(f"vlab: error: {exc}\n")
        return 2
    except (ArithmeticError, MemoryError, LinAlgError) as exc:  # values no model survives
        given = " ".join(f"--set {o}" for o in getattr(args, "overrides", None) or [])
        sys.stderr.write(f"vlab: error: {given or 'the scenario'}: the values give no computable "
                         f"model ({type(exc).__name__}: {str(exc)[:100]}); check their "
                         "magnitudes\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("vlab: interrupted\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
