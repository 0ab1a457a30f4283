"""The report printed to PDF by a headless Chromium (``pmmkit report --pdf``).

pmmkit draws no PDF itself: the HTML report carries a print stylesheet (A4, running header,
"page n of N" in the CSS ``@page`` margin boxes) and a browser lays it out. Chromium (or
Chrome) does so without a window::

    chromium --headless --no-pdf-header-footer --print-to-pdf=report.pdf file:///.../report.html

Chromium's own header and footer (date, file URL) are switched off so that the report's margin
boxes are the ones printed. The browser is looked up on PATH (``chromium``,
``chromium-browser``, ``google-chrome``, ``google-chrome-stable``) or named by the environment
variable ``PMMKIT_CHROMIUM``; without one, :func:`find_browser` raises one InputError naming
what to install, before anything is written.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from pmmkit.errors import InputError
from pmmkit.outputs import check_replaceable

__all__ = ["BROWSERS", "find_browser", "print_pdf", "check_pdf_path", "PRINT_TIMEOUT"]

#: Browser commands looked up on PATH, in this order.
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
#: s: a report of a large study (hundreds of embedded figures) prints in well under a minute.
PRINT_TIMEOUT = 180.0


def find_browser() -> str:
    """The headless browser to print with: ``PMMKIT_CHROMIUM``, else the first of
    :data:`BROWSERS` on PATH.

    Raises
    ------
    InputError
        No browser: what to install (Debian/Ubuntu ``apt-get install chromium``, or Google
        Chrome), or ``PMMKIT_CHROMIUM`` naming a file that is not an executable.
    """
    named = os.environ.get("PMMKIT_CHROMIUM")
    if named:
        path = shutil.which(named)
        if path is None:
            raise InputError(f"PMMKIT_CHROMIUM names {named!r}, which is not an executable "
                             "browser; point it at chromium or google-chrome (nothing was "
                             "written)")
        return path
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    raise InputError("--pdf needs a headless Chromium or Chrome to print the report, and none "
                     f"is on PATH ({', '.join(BROWSERS)}): install one (Debian/Ubuntu: "
                     "apt-get install chromium), or set PMMKIT_CHROMIUM to its path; or print "
                     "report.html from a browser (nothing was written)")


def print_pdf(html_path: str | Path, pdf_path: str | Path, browser: str | None = None,
              timeout: float = PRINT_TIMEOUT) -> Path:
    """Print an HTML file to ``pdf_path`` with a headless Chromium.

    Parameters
    ----------
    html_path : path
        The report (a self-contained file: no network is needed or allowed to load it).
    pdf_path : path
        The PDF to write (its directory must exist); written whole or not at all.
    browser : str, optional
        The browser (default :func:`find_browser`).
    timeout : float
        s.

    Returns
    -------
    Path
        ``pdf_path``.

    Raises
    ------
    InputError
        No browser, the browser failing or timing out, or no PDF from it (its last lines of
        output are quoted); nothing is left at ``pdf_path`` then.
    """
    browser = browser or find_browser()
    html_path, pdf_path = Path(html_path).resolve(), Path(pdf_path)
    fd, tmp = tempfile.mkstemp(prefix=f".{pdf_path.stem}.", suffix=".pdf.tmp",
                               dir=pdf_path.parent or ".")
    os.close(fd)
    profile = tempfile.mkdtemp(prefix="pmmkit-chromium-")
    # --no-sandbox: Chromium's sandbox refuses to start as root (containers, CI); the page is
    # pmmkit's own self-contained report, loaded from a file with the network switched off
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", f"--user-data-dir={profile}", "--no-pdf-header-footer",
           f"--print-to-pdf={tmp}", html_path.as_uri()]
    try:
        try:
            proc = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True,
                                  timeout=timeout)
        except subprocess.TimeoutExpired:
            raise InputError(f"{browser} did not print the report within {timeout:g} s "
                             "(nothing was written)", file=pdf_path) from None
        except OSError as exc:
            raise InputError(f"{browser} could not be started: {exc.strerror or exc} (nothing "
                             "was written)", file=pdf_path) from None
        with open(tmp, "rb") as fh:
            head = fh.read(5)
        if proc.returncode != 0 or head != b"%PDF-":
            tail = (proc.stderr or b"").decode("utf-8", "replace").strip().splitlines()[-3:]
            raise InputError(f"{browser} did not print the report (exit status "
                             f"{proc.returncode}{': ' + ' | '.join(tail) if tail else ''}); "
                             "nothing was written", file=pdf_path)
        umask = os.umask(0)  # the PDF gets the umask's permissions, as every output does
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, pdf_path)
        return pdf_path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        shutil.rmtree(profile, ignore_errors=True)


def check_pdf_path(path: str | Path) -> None:
    """Refuse to write the PDF over anything but an earlier printed report.

    A file there is replaced only if it is a PDF printed by Chromium (``%PDF-`` and its
    ``Skia/PDF`` producer, as ``pmmkit report --pdf`` writes): a PDF of the user's is kept.

    Raises
    ------
    InputError
        Not ending in .pdf, a directory, or a file that is not such a PDF.
    """
    check_replaceable(path, (".pdf",), "the PDF file",
                      lambda head: head.startswith(b"%PDF-") and b"Skia/PDF" in head,
                      1 << 20, "exists and is not a report printed by pmmkit; choose another "
                      "PDF name (nothing was written)")
