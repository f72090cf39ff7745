"""Writing files: one rule for every file and folder that bsopt writes.

Generic file writing, used by every command that writes a file (``solve``,
``simulate``, ``tune``, ``size``, ``identify``, ``adapt``, :mod:`ballscrew_opt.toml_write`)
and by the report (:mod:`ballscrew_opt.report.writer` stages a report folder on
top of it). It imports nothing of bsopt but the errors, so it sits below every
part that reads or writes a file.

Every output is checked before the work starts (:func:`check_new_file`,
:func:`check_output_file`, :func:`check_output_folder`) and written at the end
without a race (:func:`write_new_bytes`, :func:`save_figure`):

* Nothing is overwritten silently: an existing file is replaced only with
  ``--force``; a file that appears while bsopt works is not replaced either,
  because the new file is linked into place with :func:`os.link`, which fails if
  the name exists (with ``--force``, :func:`os.replace` swaps it atomically).
* Never half a file: the bytes go to a temporary file in the same folder first
  (``.bsopt-PID-XXXX.tmp``), removed on every error and on SIGINT/SIGTERM.
  A temporary file left by a killed run (its PID no longer alive) is removed
  by the next write into that folder.
* A symbolic link is followed to what it names; a dangling one is refused.
  Only regular files are replaced (never a device, a FIFO or a folder).
* The folder must exist and bsopt must be able to create a file in it; this is
  tested by creating (and removing) a temporary file, so read-only folders,
  ``/proc`` and full or read-only file systems are refused before any work.

Every refusal is a one-line :class:`~ballscrew_opt.errors.SpecError` naming the
option the user gave (``--plot``, ``--write``, ``-o`` ...), the path and the rule.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import stat
import tempfile
from pathlib import Path

from ballscrew_opt.errors import SpecError

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")

#: Prefix of the temporary files of :func:`write_new_bytes` (followed by the PID).
TEMP_PREFIX = ".bsopt-"
_TEMP_NAME = re.compile(r"^\.bsopt-(\d+)-[^/]*\.tmp$")
#: Longest file name most file systems take (bytes).
NAME_MAX_BYTES = 255


def pid_alive(pid: int) -> bool:
    """Whether a process with this id exists on this machine (any owner)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, belongs to someone else
        return True
    except OSError:
        return True  # cannot tell: assume alive, never remove
    return True


@contextlib.contextmanager
def deferred_signals():
    """Hold SIGINT and SIGTERM until the block ends (they are delivered after it).

    Used around the few steps that must not be cut in half: renaming a report
    into place, putting the previous one back, removing a staging folder.
    On platforms without :func:`signal.pthread_sigmask` it does nothing.
    """
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    previous = mask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, previous)


def file_kind(mode: int) -> str:
    """What a non-regular file is, for messages ("a FIFO", "a directory", ...).

    ``mode`` is an ``st_mode`` of :func:`os.stat`.
    """
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _quote(path: Path | str) -> str:
    return repr(str(path))


def _probe_folder(folder: Path, option: str, shown: Path) -> None:
    """SpecError unless a file can be created in ``folder`` (created and removed)."""
    try:
        handle, name = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-", suffix=".tmp",
                                        dir=folder)
    except OSError as exc:
        raise SpecError(f"{option} {_quote(shown)}: cannot write in folder {_quote(folder)} "
                        f"({exc.strerror or exc})") from None
    os.close(handle)
    with contextlib.suppress(OSError):
        os.unlink(name)


def check_new_file(path: str | Path, option: str = "--write", force: bool = False) -> Path:
    """Check that ``path`` may be written as a new file (or replaced, with ``force``).

    Call it before the work starts, so that a bad path fails in a second, not
    after a minute; :func:`write_new_bytes` checks again when it writes.

    Parameters
    ----------
    path : str or Path
    option : str
        The option the user gave, for the message (``"--write"``, ``"--export"``).
    force : bool, default False
        Replace an existing regular file.

    Returns
    -------
    Path
        The file that will be written (a symbolic link resolved to its target).

    Raises
    ------
    SpecError
        One line naming ``option``, the path and the rule broken.
    """
    shown = Path(path)
    if str(shown) in ("", "."):
        raise SpecError(f"{option} {_quote(shown)}: give a file name")
    if len(shown.name.encode("utf-8", "surrogateescape")) > NAME_MAX_BYTES:
        raise SpecError(f"{option} {_quote(shown)}: the file name is longer than "
                        f"{NAME_MAX_BYTES} bytes")
    try:
        return _check_new_file(shown, option, force)
    except OSError as exc:  # a path too long, a loop of links, ...
        raise SpecError(f"{option} {_quote(shown)}: cannot be written "
                        f"({exc.strerror or exc})") from None


def _check_new_file(shown: Path, option: str, force: bool) -> Path:
    file = shown
    if file.is_symlink():
        target = file.resolve()
        if not target.exists():
            raise SpecError(f"{option} {_quote(shown)} is a symbolic link to "
                            f"{_quote(target)}, which does not exist")
        file = target
    try:
        mode = file.stat().st_mode
    except (FileNotFoundError, NotADirectoryError):
        mode = None
    except OSError as exc:
        raise SpecError(f"{option} {_quote(shown)}: cannot be checked "
                        f"({exc.strerror or exc})") from None
    if mode is not None:
        if stat.S_ISDIR(mode):
            raise SpecError(f"{option} {_quote(shown)} is a directory, not a file name")
        if not stat.S_ISREG(mode):
            raise SpecError(f"{option} {_quote(shown)} is {file_kind(mode)}; only a regular "
                            "file is written or replaced")
        if not force:
            raise SpecError(f"{option} {_quote(shown)} exists; pass --force to replace it")
    folder = file.parent if str(file.parent) else Path(".")
    if not folder.exists():
        raise SpecError(f"{option} {_quote(shown)}: folder {_quote(folder)} does not exist")
    if not folder.is_dir():
        raise SpecError(f"{option} {_quote(shown)}: {_quote(folder)} is not a folder")
    _probe_folder(folder, option, shown)
    return file


def check_output_file(
    path: Path, option: str = "--plot", force: bool = False, suffixes=FIGURE_SUFFIXES
) -> Path:
    """:func:`check_new_file` plus the file name ending (a figure format by default).

    Parameters
    ----------
    path : Path
    option : str
        The option the user wrote, for the message.
    force : bool
        Replace an existing file.
    suffixes : tuple of str or None
        Accepted file name endings (lower case); ``None`` accepts any.

    Returns
    -------
    Path
        The file that will be written.
    """
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise SpecError(
            f"{option} {str(path)!r}: the file name must end in " + ", ".join(suffixes)
        )
    return check_new_file(path, option, force)


def remove_stale_temporaries(folder: Path) -> list[Path]:
    """Remove ``.bsopt-PID-*.tmp`` files in ``folder`` whose process is gone.

    Returns
    -------
    list of Path
        The files removed (a killed run's leftovers; never a live run's).
    """
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        match = _TEMP_NAME.match(name)
        if match is None:
            continue
        pid = int(match.group(1))
        if pid == os.getpid() or pid_alive(pid):
            continue
        with contextlib.suppress(OSError):
            os.unlink(folder / name)
            removed.append(folder / name)
    return removed


def write_new_bytes(path: str | Path, data: bytes, option: str = "--write",
                    force: bool = False) -> Path:
    """Write ``data`` to ``path`` under the rule of this module, without a race.

    Parameters
    ----------
    path : str or Path
    data : bytes
    option : str
        The option the user gave, for messages.
    force : bool, default False
        Replace an existing regular file (atomically).

    Returns
    -------
    Path
        The path written (``path`` as given).

    Raises
    ------
    SpecError
        The file exists (also if it appeared while bsopt worked) and ``force`` is not
        given, or the file cannot be written; one line.
    """
    shown = Path(path)
    file = check_new_file(shown, option, force)
    folder = file.parent if str(file.parent) else Path(".")
    remove_stale_temporaries(folder)
    try:
        handle, tmp_name = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-",
                                            suffix=".tmp", dir=folder)
    except OSError as exc:
        raise SpecError(f"{option} {_quote(shown)}: cannot write in {_quote(folder)} "
                        f"({exc.strerror or exc})") from None
    tmp = Path(tmp_name)
    try:
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
                stream.flush()
                os.fsync(stream.fileno())
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it 0600
            with deferred_signals():
                _commit(tmp, file, force, option, shown, data)
        except OSError as exc:
            raise SpecError(f"{option} {_quote(shown)}: cannot be written "
                            f"({exc.strerror or exc})") from None
    finally:
        with deferred_signals(), contextlib.suppress(OSError):
            tmp.unlink()
    return shown


def _commit(tmp: Path, file: Path, force: bool, option: str, shown: Path, data: bytes) -> None:
    if force:
        if file.is_dir() and not file.is_symlink():
            raise SpecError(f"{option} {_quote(shown)} is a directory, not a file name")
        os.replace(tmp, file)
        return
    try:
        os.link(tmp, file)
    except FileExistsError:
        raise SpecError(
            f"{option} {_quote(shown)} exists (it appeared while bsopt worked); "
            "pass --force to replace it") from None
    except OSError:
        # A file system without hard links: exclusive creation is the same rule.
        try:
            with open(file, "xb") as stream:
                stream.write(data)
        except FileExistsError:
            raise SpecError(
                f"{option} {_quote(shown)} exists (it appeared while bsopt worked); "
                "pass --force to replace it") from None


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def save_figure(fig, path: str | Path, option: str = "--plot", force: bool = False,
                dpi: int = 120) -> Path:
    """Render a matplotlib figure by the file name's suffix and write it with
    :func:`write_new_bytes`.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        Ends in .png, .svg or .pdf.
    option : str
        The option the user gave, for messages.
    force : bool
        Replace an existing file.
    dpi : int
        Resolution of a PNG, dots per inch.
    """
    import io

    path = Path(path)
    check_output_file(path, option, force)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=path.suffix.lower().lstrip("."), dpi=dpi)
    return write_new_bytes(path, buffer.getvalue(), option, force)
