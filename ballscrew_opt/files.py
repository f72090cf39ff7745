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
* No temporary outlives a handled signal: every temporary file or folder is
  created and entered in one registry as one step (:func:`deferred_signals`), and
  the command line's signal handler removes (or undoes) everything registered
  (:func:`remove_temporaries`) before it stops the run. Python runs a signal
  handler between any two steps of the main thread, also inside a ``finally``
  clean-up, so the clean-up of the code being interrupted cannot be relied on.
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
import shutil
import signal
import stat
import tempfile
import threading
from collections.abc import Callable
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


_HELD_SIGNALS = ("SIGINT", "SIGTERM")


class _SignalState:
    """What a signal handler must know: the held sections and the registry."""

    def __init__(self):
        # Reentrant: the handler runs in the main thread, maybe while it holds the lock.
        self.lock = threading.RLock()
        self.depth = 0  # deferred_signals sections running (any thread)
        self.held: list[int] = []  # signals that arrived in one, raised again at its end
        self.registered: dict[str, Callable[[], None]] = {}  # path -> how to remove it


_STATE = _SignalState()


class deferred_signals:  # noqa: N801 - used as a function: `with deferred_signals():`
    """Hold SIGINT and SIGTERM until the block ends (they are delivered after it).

    Used around the few steps that must not be cut in half: creating a temporary
    file and registering it (:func:`register_temporary`), renaming a file or a report
    into place, putting the previous one back, removing a staging folder.

    Two mechanisms, because a signal handler written in Python runs in the main
    thread whichever thread received the signal:

    * the signals are blocked in this thread (:func:`signal.pthread_sigmask`), so
      the kernel keeps them while the block runs if no other thread takes them;
    * a handler that calls :func:`hold_signal` first (the command line's does)
      keeps a signal that still reaches it (through another thread: numpy's BLAS,
      a solver) and it is raised again with :func:`signal.raise_signal` when the
      last such block ends, on the thread that ends it.

    Blocks nest; with Python's own SIGINT handler only the first mechanism works.
    """

    def __init__(self):
        self._previous = None

    def __enter__(self):
        with _STATE.lock:
            _STATE.depth += 1
        try:
            mask = getattr(signal, "pthread_sigmask", None)
            if mask is not None:
                numbers = {getattr(signal, name) for name in _HELD_SIGNALS}
                self._previous = mask(signal.SIG_BLOCK, numbers)
        except BaseException:
            with _STATE.lock:
                _STATE.depth -= 1
            raise
        return self

    def __exit__(self, *exc_info):
        if self._previous is not None:
            # A signal the kernel kept is handled here, while depth > 0: held.
            signal.pthread_sigmask(signal.SIG_SETMASK, self._previous)
        with _STATE.lock:
            _STATE.depth -= 1
            again = _STATE.held if _STATE.depth == 0 else []
            if again:
                _STATE.held = []
        if again:
            # Runs the handler now (raise_signal checks for signals before it returns).
            signal.raise_signal(again[0])
        return False


def hold_signal(signum: int) -> bool:
    """For a signal handler: whether ``signum`` must wait for a :func:`deferred_signals`
    block to end. If so it is kept and raised again when the block ends; the handler
    should then return at once.

    Parameters
    ----------
    signum : int
        The signal received.

    Returns
    -------
    bool
        True if a block is running (the signal is kept), False if the handler acts now.
    """
    if _STATE.depth > 0:
        _STATE.held.append(signum)
        return True
    return False


def _remove_path(path: str) -> None:
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            os.unlink(path)


def register_temporary(path: str | Path, undo: Callable[[], None] | None = None) -> None:
    """Enter a temporary file or folder in the registry that a signal handler empties.

    Create the path and register it inside one :func:`deferred_signals` block, so
    that no handler runs between the two; :func:`forget_temporary` once it is gone
    or in place.

    Parameters
    ----------
    path : str or Path
        The temporary file or folder (removed by :func:`remove_temporaries`).
    undo : callable, optional
        What :func:`remove_temporaries` does instead of removing ``path`` (the
        report's previous folder, moved aside, is put back or removed).
    """
    key = os.fspath(path)
    with _STATE.lock:
        _STATE.registered[key] = undo if undo is not None else (lambda: _remove_path(key))


def forget_temporary(path: str | Path) -> None:
    """Take a path out of the registry of :func:`register_temporary` (if it is there)."""
    with _STATE.lock:
        _STATE.registered.pop(os.fspath(path), None)


def remove_temporaries() -> list[str]:
    """Remove (or undo) every registered temporary, newest first; for a signal handler.

    Safe to call from a handler at any point of the main thread: registration and
    creation are one step (:func:`deferred_signals`), and a signal arriving while
    this runs waits for it (it is held, and dropped: the handler that called this
    is about to stop the run). Nothing raises.

    Returns
    -------
    list of str
        The paths dealt with.
    """
    with _STATE.lock:
        _STATE.depth += 1  # a nested signal is held, not run inside this loop
    try:
        done = []
        while _STATE.registered:
            with _STATE.lock:
                if not _STATE.registered:
                    break
                path, undo = _STATE.registered.popitem()  # the newest first
            with contextlib.suppress(Exception):
                undo()
            done.append(path)
        return done
    finally:
        with _STATE.lock:
            _STATE.depth -= 1
            _STATE.held = []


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


def _new_temporary(folder: Path, option: str, shown: Path) -> tuple[int, str]:
    """A new ``.bsopt-PID-*.tmp`` in ``folder`` (its descriptor and name), or one line
    naming ``option`` when the folder takes no file. Call it inside deferred_signals()."""
    try:
        return tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-", suffix=".tmp",
                                dir=folder)
    except OSError as exc:
        raise SpecError(f"{option} {_quote(shown)}: cannot write in folder "
                        f"{_quote(folder)} ({exc.strerror or exc})") from None


def _probe_folder(folder: Path, option: str, shown: Path) -> None:
    """SpecError unless a file can be created in ``folder`` (created and removed)."""
    with deferred_signals():  # created and removed as one step: never left by a signal
        handle, name = _new_temporary(folder, option, shown)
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
    with deferred_signals():  # created and registered as one step (a signal removes it)
        handle, tmp_name = _new_temporary(folder, option, shown)
        register_temporary(tmp_name)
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
        with deferred_signals():
            with contextlib.suppress(OSError):
                tmp.unlink()
            forget_temporary(tmp)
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
