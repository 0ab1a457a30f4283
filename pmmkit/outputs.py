"""Output directories written atomically: all files appear together, or none do.

A command writes into a temporary sibling directory ``.NAME.tmp-PID-<random suffix>``; only when
every file is written is it renamed into place. An existing output directory is replaced only if
pmmkit made it (it holds the marker file ``.pmmkit-output``, which lists the files pmmkit wrote) or
it is empty, so nothing a user put there is lost: a file in it that pmmkit did not write is moved
into the new output, with a warning.

What survives a crash or a kill, and how the next run deals with it:

- killed while writing: the ``.NAME.tmp-PID-*`` directory of a process that no longer runs is
  removed by the next run that writes NAME;
- killed between the two renames of the swap (the old output moved aside to ``.NAME.old-PID``,
  the new one not yet in place): the next run puts the old output back (and says so);
- two runs writing the same NAME at once: the check and the swap hold an exclusive lock
  (``fcntl.flock`` on the parent directory), so the later run replaces the earlier one's output
  whole, and neither fails half-way.

Directories and files are created with the permissions of the user's umask (as ``mkdir`` and
shell redirection do), not the owner-only mode of :mod:`tempfile`. :func:`safe_filename` turns
free text (run labels, condition names) into one file name that cannot leave its directory.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import re
import secrets
import shutil
import warnings
from pathlib import Path

from pmmkit.errors import InputError, PmmkitWarning

__all__ = ["atomic_directory", "write_text_atomic", "register_written", "safe_filename",
           "output_path", "check_replaceable", "MARKER"]

MARKER = ".pmmkit-output"
_MARKER_HEAD = "written by pmmkit; this directory is replaced on the next run"
_MARKER_FILES = "# files pmmkit wrote (anything else here is kept by the next run):"
# longest file name component most file systems take is 255 bytes; leave room for suffixes
_NAME_BYTES = 120


def safe_filename(text: str, suffix: str = "") -> str:
    """One file name (no directory part) for free text such as a run label.

    Letters, digits and ``_ . + -`` are kept; anything else (``/``, ``\\``, ``..``, blanks,
    control characters) becomes ``_``; a leading dot is dropped (no hidden or ``..`` names).
    A name that had to change, or is longer than 120 bytes, gets a short hash of the text so
    that different labels never share a file.

    Parameters
    ----------
    text : str
        Label, condition name, ...
    suffix : str
        Appended after the hash (e.g. ``".png"``).

    Returns
    -------
    str
    """
    text = str(text)
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", text).lstrip(".")
    name = re.sub(r"\.{2,}", "_", name)
    if name != text or len(name.encode()) > _NAME_BYTES or not name:
        tag = hashlib.sha1(text.encode("utf-8", "surrogatepass")).hexdigest()[:8]
        name = f"{name[:_NAME_BYTES - 9]}-{tag}" if name else tag
    return name + suffix


def output_path(directory: str | Path, text: str, prefix: str = "", suffix: str = "") -> Path:
    """``directory / (prefix + safe_filename(text) + suffix)``, checked to stay inside it."""
    directory = Path(directory)
    path = directory / f"{prefix}{safe_filename(text)}{suffix}"
    if path.parent != directory:  # cannot happen with safe_filename; the guarantee is kept here
        raise InputError(f"{text!r} cannot be made a file name inside {directory}")
    return path


# -- locking and recovery -------------------------------------------------------------------
@contextlib.contextmanager
def _locked(directory: Path):
    """Exclusive lock on ``directory`` (fcntl.flock on its descriptor; none where the
    platform or file system has no flock)."""
    try:
        # deferred: POSIX only: elsewhere the directory lock is skipped
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        yield
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:  # e.g. a network file system without flock
            pass
        yield
    finally:
        os.close(fd)  # releases the lock


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, another user's
        return True
    except OSError:
        return True
    return True


def _stem(name: str) -> str:
    """The part of a target's name used in its temporary and old-output names (bounded)."""
    if len(name.encode()) <= _NAME_BYTES:
        return name
    return f"{name[:60]}-{hashlib.sha1(name.encode('utf-8', 'surrogatepass')).hexdigest()[:8]}"


def _leftovers(target: Path):
    """(tmp dirs, old dirs) of ``target`` left by processes that no longer run."""
    stem = re.escape(_stem(target.name))
    tmp_re = re.compile(rf"^\.{stem}\.tmp-(\d+)-[0-9a-f]+$")
    old_re = re.compile(rf"^\.{stem}\.old-(\d+)$")
    tmps, olds = [], []
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return tmps, olds
    for e in entries:
        m = tmp_re.match(e.name)
        if m and not _alive(int(m.group(1))):
            tmps.append(Path(e.path))
            continue
        m = old_re.match(e.name)
        if m and not _alive(int(m.group(1))):
            olds.append(Path(e.path))
    return tmps, olds


def _recover(target: Path) -> None:
    """Clean what killed runs left next to ``target``; put back an old output a crash hid."""
    tmps, olds = _leftovers(target)
    for t in tmps:
        shutil.rmtree(t, ignore_errors=True)
    if tmps:
        warnings.warn(f"{target}: removed {len(tmps)} incomplete output(s) left by a run that "
                      "was killed while writing", PmmkitWarning, stacklevel=4)
    for old in sorted(olds, key=lambda p: p.stat().st_mtime if p.exists() else 0.0):
        if not target.exists() and not target.is_symlink():
            os.replace(old, target)
            warnings.warn(f"{target}: restored the previous output from {old.name} (a run was "
                          "killed while replacing it)", PmmkitWarning, stacklevel=4)
        else:  # the swap had finished: this is the replaced output
            shutil.rmtree(old, ignore_errors=True)


# -- the target -----------------------------------------------------------------------------
def _written_files(directory: Path) -> set[str] | None:
    """Relative paths listed in the marker of a pmmkit output (None: a marker without a list,
    written by pmmkit before the list existed)."""
    try:
        lines = (directory / MARKER).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if _MARKER_FILES not in lines:
        return None
    return {s for s in lines[lines.index(_MARKER_FILES) + 1:] if s}


def _files(directory: Path) -> list[str]:
    """Relative paths (POSIX) of the files and links below ``directory``."""
    out = []
    for root, dirs, files in os.walk(directory):
        rel = Path(root).relative_to(directory)
        out += [(rel / f).as_posix() for f in files]
        out += [(rel / d).as_posix() for d in dirs if (Path(root) / d).is_symlink()]
    return sorted(out)


def _check_target(target: Path) -> None:
    if target.is_symlink() and not target.exists():
        raise InputError("output path is a broken symbolic link", file=target)
    if target.exists():
        if not target.is_dir():
            raise InputError("output path exists and is not a directory", file=target)
        entries = list(target.iterdir())
        if entries and not (target / MARKER).exists():
            raise InputError("output directory exists, is not empty and was not written by "
                             "pmmkit; choose another --out (nothing was written)", file=target)


def _absolute(target) -> Path:
    text = os.fspath(target)
    if "\0" in str(text):
        raise InputError("output path contains a NUL character", file=repr(text))
    try:
        return Path(text).resolve()
    except RuntimeError as exc:  # Python 3.11: a symlink loop
        raise InputError(f"cannot resolve the output path: {exc}", file=text) from None


def _make_parent(parent: Path) -> None:
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as exc:
        where = exc.filename or parent
        raise InputError(f"cannot create the output directory: {where} (or a directory above "
                         "it) is a file, not a directory", file=parent) from None


def _mkdir_tmp(target: Path) -> Path:
    for _ in range(100):
        tmp = target.parent / f".{_stem(target.name)}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
        try:
            os.mkdir(tmp, 0o777)  # the umask applies, as for any mkdir
        except FileExistsError:
            continue
        return tmp
    raise FileExistsError(errno.EEXIST, "cannot create a temporary directory", str(target.parent))


def _with_path(exc: OSError, path: Path) -> OSError:
    """The same error with ``path`` attached when the system did not say which file."""
    if exc.filename is None:
        return type(exc)(exc.errno, exc.strerror or str(exc), str(path))
    return exc


def _keep_user_files(target: Path, tmp: Path) -> list[str]:
    """Move files of the old output that pmmkit did not write into the new one; returns them."""
    written = _written_files(target)
    new = set(_files(tmp))
    kept = []
    for rel in _files(target):
        if rel == MARKER or (written is not None and rel in written):
            continue
        if written is None and rel in new:
            continue  # an output of an older pmmkit, without the list: pmmkit's own name
        dest = tmp / rel
        if rel in new:
            dest = dest.with_name(dest.name + ".yours")
        dest.parent.mkdir(parents=True, exist_ok=True)
        os.replace(target / rel, dest)
        kept.append(dest.relative_to(tmp).as_posix())
    return kept


@contextlib.contextmanager
def atomic_directory(target: str | Path):
    """Context manager yielding a temporary directory that becomes ``target`` on success.

    Parameters
    ----------
    target : str or Path
        Output directory. Created with its parents; replaced if it is an earlier pmmkit output
        or empty; refused (InputError) if it holds anything else. Files a user added to an
        earlier pmmkit output are kept (moved into the new one) with a warning.

    Yields
    ------
    Path
        Directory to write into. If the body raises, it is removed and ``target`` is untouched.

    Raises
    ------
    InputError
        ``target`` is a file or a directory pmmkit did not write, or a parent is a file.
    OSError
        The file system refused (full, read-only ...), with the path it concerns.
    """
    target = _absolute(target)
    _make_parent(target.parent)
    with _locked(target.parent):
        _recover(target)
        _check_target(target)
    try:
        tmp = _mkdir_tmp(target)
    except OSError as exc:
        raise _with_path(exc, target.parent) from None
    try:
        yield tmp
        with _locked(target.parent):
            _recover(target)
            _check_target(target)  # again: something may have appeared while we worked
            kept = _keep_user_files(target, tmp) if target.exists() else []
            files = [f for f in _files(tmp) if f != MARKER]
            (tmp / MARKER).write_text("\n".join([_MARKER_HEAD, _MARKER_FILES, *files]) + "\n",
                                      encoding="utf-8")
            old = None
            if target.exists():
                old = target.with_name(f".{_stem(target.name)}.old-{os.getpid()}")
                if old.exists():  # our own, from an earlier write whose removal failed
                    shutil.rmtree(old)
                os.replace(target, old)
            os.replace(tmp, target)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        if kept:
            warnings.warn(f"{target}: kept {len(kept)} file(s) that pmmkit did not write: "
                          + ", ".join(kept[:10]) + (" ..." if len(kept) > 10 else ""),
                          PmmkitWarning, stacklevel=3)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise _with_path(exc, target) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def register_written(path: str | Path) -> None:
    """Add a file pmmkit wrote into an existing pmmkit output directory (``pmmkit report``'s
    report.html) to that directory's list, so that the next run replaces it instead of keeping
    it as the user's."""
    path = Path(path).resolve()
    for d in path.parents:
        if (d / MARKER).is_file():
            written = _written_files(d)
            rel = path.relative_to(d).as_posix()
            if written is not None and rel not in written:
                with _locked(d.parent):
                    with open(d / MARKER, "a", encoding="utf-8") as fh:
                        fh.write(rel + "\n")
            return


def check_replaceable(path: str | Path, suffixes: tuple[str, ...], what: str, ours,
                      head_bytes: int, refusal: str) -> None:
    """Refuse to write a file over anything pmmkit did not write before.

    Parameters
    ----------
    path : str or Path
        The file to be written.
    suffixes : tuple of str
        Accepted suffixes, lower case with the dot; the first is named in the message.
    what : str
        The file in words (``"the report file"``).
    ours : callable
        ``ours(head) -> bool``: whether the first ``head_bytes`` bytes of an existing file are
        pmmkit's own earlier output (only that is replaced).
    head_bytes : int
        Bytes read of an existing regular file (a pipe or a device is never opened: it could
        block; it counts as not ours).
    refusal : str
        The message for an existing file that is not ours.

    Raises
    ------
    InputError
        Another suffix, a directory, or an existing file that is not ours.
    """
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise InputError(f"{what} must end in {suffixes[0]}", file=path)
    if path.is_dir():
        raise InputError(f"is a directory; give a file name ending in {suffixes[0]}", file=path)
    if path.exists() or path.is_symlink():
        head = b""
        if path.is_file():
            try:
                with open(path, "rb") as fh:
                    head = fh.read(head_bytes)
            except OSError:
                pass
        if not ours(head):
            raise InputError(refusal, file=path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write a text file atomically (temporary file in the same directory, then rename).

    The file gets the permissions of the umask; a temporary file of a killed earlier write
    (``.NAME.tmp-PID-*`` of a process that no longer runs) is removed.
    """
    path = _absolute(path)
    _make_parent(path.parent)
    for stale in _leftovers(path)[0]:
        with contextlib.suppress(OSError):
            os.unlink(stale)
    fd = tmp = None
    for _ in range(100):
        tmp = path.parent / f".{_stem(path.name)}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        except OSError as exc:
            raise _with_path(exc, path) from None
        break
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _with_path(exc, path) from None
        raise
    return path
