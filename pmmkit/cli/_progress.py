"""Progress reporting for long commands: a bar on a terminal, silence otherwise.

The bar advances by the *cost* of each step, not by one per step: a command states what its
steps cost (in seconds measured on the bundled campaigns, :data:`pmmkit._progress.STEP_COSTS`), so
a bar at 50 % means about half the time has passed. Warnings raised while a bar is shown are
written above it (``tqdm.write``) instead of through it (:func:`active_bar`).
"""

from __future__ import annotations

import sys

# tqdm is imported where a bar is drawn (never for 'pmmkit --help' or a pipe).

__all__ = ["Progress", "add_output_flags", "add_plot_flags", "active_bar", "output_level",
           "preload_plots"]

# The bar on screen (at most one), for the warning printer of pmmkit.cli.
_ACTIVE: list = []
# "quiet", "normal" or "verbose": set by pmmkit.cli.main from -q/-v for the warning printer.
_LEVEL = ["normal"]


def add_output_flags(parser) -> None:
    """Add -q/--quiet and -v/--verbose to a sub-command parser."""
    g = parser.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="store_true",
                   help="print only errors and the result path (no warnings, no progress bar)")
    g.add_argument("-v", "--verbose", action="store_true",
                   help="say what is done at each step (no progress bar)")


def add_plot_flags(parser) -> None:
    """Add --no-plots, --dpi N and --svg to a sub-command that writes plots."""
    parser.add_argument("--no-plots", action="store_true", help="do not write plots (faster)")
    parser.add_argument("--dpi", type=_dpi, metavar="N", default=None,
                        help="resolution of the PNG plots, dots per inch (default 120; 50-600)")
    parser.add_argument("--svg", action="store_true", help="write every plot as SVG too")


def preload_plots():
    """Import the plotting modules (matplotlib, ~0.3 s) in a daemon thread while the command
    computes; returns the thread, to ``join()`` before the first plot.

    The analysis spends most of its time in numpy, which lets the import run meanwhile.
    Started after the command's own imports (the analysis then imports nothing), so the two
    threads never import the same modules at once. A failure is left to the import the plots
    make themselves.
    """
    import threading

    def load():
        try:
            import pmmkit.reporting.render  # noqa: F401 - matplotlib, the Agg backend, PIL
        except Exception:  # noqa: BLE001 - raised again by the plots' own import
            pass

    thread = threading.Thread(target=load, name="pmmkit-preload-plots", daemon=True)
    thread.start()
    return thread


def _dpi(text: str) -> int:
    import argparse

    try:
        val = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of dots per inch, got "
                                         f"{text!r}") from None
    if not 50 <= val <= 600:
        raise argparse.ArgumentTypeError(f"must be between 50 and 600, got {val}")
    return val


def output_level(args) -> str:
    """``"quiet"``, ``"verbose"`` or ``"normal"`` from parsed -q/-v flags."""
    if getattr(args, "quiet", False):
        return "quiet"
    if getattr(args, "verbose", False):
        return "verbose"
    return "normal"


def active_bar():
    """The progress bar on screen, or None."""
    return _ACTIVE[-1] if _ACTIVE else None


class Progress:
    """A tqdm bar on stderr when it is a terminal (and not --quiet); --verbose prints steps.

    Parameters
    ----------
    total : float or None
        Sum of the costs of every step (see :meth:`__call__`), or the number of steps when
        every step costs 1.
    desc : str
        Bar label.
    quiet, verbose : bool
        From -q/-v.

    Call the instance with a step description (and its cost); use it as a context manager to
    close the bar. ``accepts_weight`` tells :func:`pmmkit._progress.step` that it may pass costs.
    """

    accepts_weight = True

    def __init__(self, total: float | None, desc: str, *, quiet: bool = False,
                 verbose: bool = False):
        self.verbose = verbose and not quiet
        self.bar = None
        self.total = total
        self.done = 0.0
        if not quiet and not verbose and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=desc, leave=False, file=sys.stderr,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}"
                                       " {postfix}")

    def __call__(self, step: str, weight: float = 1.0) -> None:
        """Record that ``step`` is done; it cost ``weight`` (same units as ``total``)."""
        self.done += weight
        if self.bar is not None:
            self.bar.set_postfix_str(step[-40:], refresh=False)
            # never past the end, whatever the estimates were
            room = (self.total - self.bar.n) if self.total is not None else weight
            self.bar.update(max(min(weight, room), 0.0))
        elif self.verbose:
            print(f"pmmkit: {step}", file=sys.stderr)

    def write(self, text: str) -> None:
        """Print a line above the bar (or on stderr when there is none)."""
        if self.bar is not None:
            self.bar.write(text.rstrip("\n"), file=sys.stderr)
        else:
            print(text.rstrip("\n"), file=sys.stderr)

    def __enter__(self):
        if self.bar is not None:
            _ACTIVE.append(self)
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            if self in _ACTIVE:
                _ACTIVE.remove(self)
            self.bar.close()
        return False
