"""Command-line interface: ``pmmkit <command> ...``.

Each sub-command lives in its own module in this package and exposes
``register(subparsers)`` which adds its parser and sets ``func`` (a callable taking the parsed
arguments and returning an exit status). Modules are discovered, so adding a command is adding
a module.

:func:`_dispatch` is the one place where every command's exceptions become one line on stderr:
a :class:`~pmmkit.errors.PmmkitError`, an ``OSError`` (with its path: disk full, read-only file
system, a name too long, a symlink loop ...) and a ``MemoryError`` exit with status 2; anything
else is a bug of pmmkit: one line saying so and where to report it, the traceback saved to a
file, exit status :data:`EXIT_BUG` (``PMMKIT_DEBUG=1`` lets the traceback through instead).

Nothing heavy is imported here or by the command modules at import time (numpy, pandas,
pyarrow, matplotlib are imported by the command that needs them), so ``pmmkit --help`` and the
argument errors are instant. A mistyped command, option or choice gets a "did you mean"
(:mod:`difflib`). Warnings print as one line ``pmmkit: warning: ...``, above the progress bar
when one is shown, and not at all with ``-q``.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import os
import pkgutil
import sys
import tempfile
import traceback
import warnings

from pmmkit import __version__
from pmmkit.cli import _progress
from pmmkit.errors import PmmkitError, PmmkitWarning

# The stages are imported inside the command's functions: 'pmmkit --help' loads none of them.

__all__ = ["main", "build_parser", "EXIT_USAGE", "EXIT_BUG"]

EXIT_USAGE = 2
#: Exit status of an unexpected exception (a bug of pmmkit, not of the input): EX_SOFTWARE.
EXIT_BUG = 70


class _Parser(argparse.ArgumentParser):
    """argparse with the one-line error format of pmmkit."""

    def error(self, message):  # noqa: D102 - argparse API
        self.exit(EXIT_USAGE, f"pmmkit: error: {message}{_did_you_mean(message)} "
                              f"(see '{self.prog} --help')\n")

    def parse_args(self, args=None, namespace=None):  # noqa: D102 - argparse API
        # as argparse, but an unknown option is reported by the sub-command's parser, which
        # knows the options it could have been
        args, extras = self.parse_known_args(args, namespace)
        if extras:
            parser = _chosen_subparser(self, args) or self
            hint = _suggest_options(parser, extras)
            parser.exit(EXIT_USAGE, f"pmmkit: error: unrecognized arguments: {' '.join(extras)}"
                                    f"{hint} (see '{parser.prog} --help')\n")
        return args


def _chosen_subparser(parser, args):
    """The sub-command parser that parsed ``args`` (None if no command was given)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices.get(getattr(args, action.dest, None) or "")
    return None


def _close(word: str, candidates) -> list[str]:
    return difflib.get_close_matches(word, list(candidates), n=3, cutoff=0.6)


def _did_you_mean(message: str) -> str:
    """'; did you mean ...?' for an argparse "invalid choice" message ('' otherwise)."""
    import re

    m = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
    if not m:
        return ""
    choices = re.findall(r"'([^']*)'", m.group(2)) or [c.strip() for c in m.group(2).split(",")]
    close = _close(m.group(1), choices)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


def _suggest_options(parser, extras) -> str:
    """'; did you mean --x?' for unknown options among ``extras``."""
    options = [o for a in parser._actions for o in a.option_strings]
    hints = []
    for word in extras:
        if word.startswith("-"):
            close = _close(word.split("=", 1)[0], options)
            if close:
                hints.append(f"{word.split('=', 1)[0]} -> {' or '.join(close)}")
    return f"; did you mean {', '.join(hints)}?" if hints else ""


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every sub-command module registered."""
    parser = _Parser(
        prog="pmmkit",
        description="Manoeuvring derivatives from captive-test and CFD force records, and a 3-DOF "
                    "manoeuvring simulator. Run 'pmmkit COMMAND --help' for each command.")
    parser.add_argument("--version", action="version", version=f"pmmkit {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def _format_warning(message, category, filename, lineno, line=None):
    """pmmkit warnings as one line ``pmmkit: warning: ...``, each text once.

    Only the formatting is replaced (not showwarning), so callers that record warnings
    (warnings.catch_warnings, pytest.warns) still receive them.
    """
    if _progress._LEVEL[0] == "quiet":
        return ""  # -q: errors and the result path only
    if not issubclass(category, PmmkitWarning):
        text = _format_default(message, category, filename, lineno, line)
    else:
        text = " ".join(str(message).split())
        if text in _shown:
            return ""
        _shown.add(text)
        text = f"pmmkit: warning: {text}\n"
    bar = _progress.active_bar()
    if bar is not None:
        # above the bar, not through it (the warning module writes what is returned)
        bar.write(text)
        return ""
    return text


_shown: set[str] = set()
_format_default = warnings.formatwarning


def _idle_blas_threads_sleep() -> None:
    """Let OpenBLAS's idle worker threads sleep at once instead of spinning (this process and
    the processes it starts; the user's own setting wins).

    OpenBLAS (numpy's BLAS) starts its worker threads (one per core but the caller's) when
    numpy is imported, and an idle worker busy-waits about 2**28 clock cycles (~0.1 s) before
    it sleeps: the second core burnt at start-up (a table-based ``simulate`` or ``model``:
    0.1 s of CPU above its wall time in its imports) and after every threaded BLAS call,
    taken from the forked plot processes. ``OPENBLAS_THREAD_TIMEOUT=4`` (2**4 cycles,
    OpenBLAS's smallest) makes it sleep at once; the threads and how OpenBLAS splits its work
    are unchanged (the same numbers), a threaded call only wakes them. Read when OpenBLAS
    loads: nothing once numpy is imported.
    """
    if "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_THREAD_TIMEOUT", "4")


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 2 user error, :data:`EXIT_BUG` a bug).

    ``argv`` None (the ``pmmkit`` program, ``python -m pmmkit``): the arguments of the process,
    whose C allocator is then tuned (:mod:`pmmkit._malloc`); a list (a call from Python):
    those arguments, and the caller's allocator is left alone.
    """
    _idle_blas_threads_sleep()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # an argparse error (already printed): its status, returned
        if exc.code in (0, None):
            raise  # --help, --version
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    for name, value in vars(args).items():
        values = value if isinstance(value, list) else [value]
        if any(isinstance(v, str) and "\0" in v for v in values):
            _error(f"argument {name}: contains a NUL character")
            return EXIT_USAGE
    from pmmkit import _provenance

    if argv is None:  # the program itself (not a call from Python): it owns its allocator
        from pmmkit._malloc import tune_allocator

        tune_allocator()
        # One command's batches (a Monte Carlo of a few hundred draws) do not pay for loading
        # numba (~0.3 s, ~13 s when it compiles): the program integrates on numpy unless
        # PMMKIT_KERNEL says otherwise (docs/simulation_speed.md)
        os.environ.setdefault("PMMKIT_KERNEL", "numpy")
    _provenance.set_command(sys.argv[1:] if argv is None else argv)
    _progress._LEVEL[0] = _progress.output_level(args)
    _shown.clear()
    previous = warnings.formatwarning
    warnings.formatwarning = _format_warning
    try:
        return _dispatch(parser, args)
    finally:
        warnings.formatwarning = previous
        _progress._LEVEL[0] = "normal"


def _dispatch(parser, args) -> int:
    """Run the command; every exception becomes one ``pmmkit: ...`` line and an exit status."""
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        status = args.func(args)
    except PmmkitError as exc:
        _error(str(exc))
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("pmmkit: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        _error(os_error_message(exc))
        return EXIT_USAGE
    except MemoryError:
        _error("out of memory: the input or the work asked for is too large for this machine "
               "(nothing was written)")
        return EXIT_USAGE
    except RecursionError:
        _error("input nested too deeply (nothing was written)")
        return EXIT_USAGE
    except Exception as exc:  # noqa: BLE001 - the last resort: a bug, said as one
        if isinstance(exc, RuntimeError) and str(exc).startswith("Symlink loop"):
            _error(f"{exc} (a symbolic link that points back to itself)")  # Path.resolve, 3.11
            return EXIT_USAGE
        if os.environ.get("PMMKIT_DEBUG"):
            raise
        _bug(exc, getattr(args, "command", None))
        return EXIT_BUG
    return int(status or 0)


def _error(message: str) -> None:
    msg = " ".join(str(message).split())  # one line, whatever the message held
    print(f"pmmkit: error: {msg}", file=sys.stderr)


def os_error_message(exc: OSError) -> str:
    """One line for an ``OSError``: the path(s) it concerns and what the system said."""
    what = exc.strerror or str(exc) or type(exc).__name__
    paths = [str(p) for p in (exc.filename, exc.filename2) if p is not None]
    if paths:
        return f"{' -> '.join(paths)}: {what}"
    return what


def _bug(exc: BaseException, command) -> None:
    """Say that an unexpected exception is a bug, where to report it, and keep the traceback."""
    text = "".join(traceback.format_exception(exc))
    saved = ""
    try:
        fd, path = tempfile.mkstemp(prefix="pmmkit-traceback-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(f"pmmkit {__version__}, command {command!r}, argv {sys.argv!r}\n{text}")
        saved = f"; the traceback is in {path}"
    except OSError:
        saved = " (the traceback could not be saved; run again with PMMKIT_DEBUG=1 to see it)"
    what = " ".join(f"{type(exc).__name__}: {exc}".split())[:300]
    print(f"pmmkit: internal error (a bug in pmmkit {__version__}, not in your input): {what}. "
          "Please report it to the pmmkit developers' issue tracker with the command line, "
          f"the input files if you can share them, and the traceback{saved}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
