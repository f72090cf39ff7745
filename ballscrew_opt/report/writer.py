"""Write a report folder atomically: report.md, report.html, report.json and the PNGs.

The files are written into a staging folder next to the target (same file
system), ``.DIR.tmp-PID-XXXX``, which is then renamed into place; an interrupted
run (an error, SIGINT or SIGTERM) leaves no half report, no staging folder, and
never touches an existing one. A non-empty target is replaced only with
``force`` (the old folder is moved aside to ``.DIR.old-PID-XXXX`` first and
removed last). The renames and the clean-up run with SIGINT and SIGTERM held,
so a signal cannot cut them in half; both folders are in the registry of
:func:`ballscrew_opt.files.register_temporary` from the moment they exist, so a
handled signal at any point removes the staging folder and either puts the old
folder back (the new one is not in place yet) or removes it (it is).

A run killed outright (SIGKILL, power loss) can leave those folders behind; the
next run writing the same DIR finds them by name and, if the process that made
them (PID) is gone, removes a staging folder and puts a moved-aside previous
report back where it was (or removes it when a newer report is in place).

``-o`` may be a symbolic link to a folder (the report goes into that folder); a
dangling link, a file, or a folder bsopt cannot create files in is refused
before any work, as one line.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from ballscrew_opt.errors import SpecError
from ballscrew_opt.files import (
    NAME_MAX_BYTES,
    _probe_folder,
    deferred_signals,
    forget_temporary,
    pid_alive,
    register_temporary,
)
from ballscrew_opt.jsonout import dumps
from ballscrew_opt.report.build import ReportData, ReportOptions, collect
from ballscrew_opt.report.content import report_blocks, report_title
from ballscrew_opt.report.html import render_html
from ballscrew_opt.report.markdown import render_markdown

REPORT_FILES = ("report.md", "report.html", "report.json")


def _staging_pattern(name: str) -> re.Pattern:
    return re.compile(rf"^\.{re.escape(name)}\.(tmp|old)-(\d+)-[^/]+$")


def recover_stale_staging(out_dir: Path) -> list[Path]:
    """Clean what a killed run left next to ``out_dir`` (see the module docstring).

    Only folders named ``.DIR.tmp-PID-*`` or ``.DIR.old-PID-*`` whose PID is no
    longer a live process are touched, so a run in progress is never disturbed.

    Returns
    -------
    list of Path
        The leftover folders found and dealt with.
    """
    out_dir = Path(out_dir)
    parent = out_dir.parent
    pattern = _staging_pattern(out_dir.name)
    try:
        names = sorted(os.listdir(parent))
    except OSError:
        return []
    found = []
    for name in names:
        match = pattern.match(name)
        if match is None:
            continue
        pid = int(match.group(2))
        if pid == os.getpid() or pid_alive(pid):
            continue
        leftover = parent / name
        if not leftover.is_dir() or leftover.is_symlink():
            continue
        found.append(leftover)
        with deferred_signals():
            if match.group(1) == "old" and _is_empty_or_absent(out_dir):
                with contextlib.suppress(OSError):
                    if out_dir.is_dir():
                        os.rmdir(out_dir)
                    os.rename(leftover, out_dir)  # the previous report, back in place
                    continue
            shutil.rmtree(leftover, ignore_errors=True)
    return found


def _is_empty_or_absent(folder: Path) -> bool:
    if not folder.exists() and not folder.is_symlink():
        return True
    try:
        return folder.is_dir() and not folder.is_symlink() and not any(folder.iterdir())
    except OSError:
        return False


def check_output_dir(out_dir: Path, force: bool = False, clean: bool = True) -> Path:
    """SpecError unless ``out_dir`` may be written: absent, empty, or non-empty with ``force``.

    Parameters
    ----------
    out_dir : Path
        The report folder, as the user gave it (``-o``).
    force : bool
        Replace a non-empty folder.
    clean : bool
        First deal with the leftovers of a killed run (:func:`recover_stale_staging`).

    Returns
    -------
    Path
        The absolute folder that will be written (a symbolic link resolved).
    """
    shown = Path(out_dir)
    if len(shown.name.encode("utf-8", "surrogateescape")) > NAME_MAX_BYTES - 30:
        raise SpecError(f"-o {str(shown)!r}: the folder name is longer than "
                        f"{NAME_MAX_BYTES - 30} bytes (its staging folder adds 30)")
    try:
        return _check_output_dir(shown, force, clean)
    except OSError as exc:  # a path too long, a loop of links, ...
        raise SpecError(f"-o {str(shown)!r}: cannot be written ({exc.strerror or exc})") from None


def _check_output_dir(shown: Path, force: bool, clean: bool) -> Path:
    target = shown.absolute()
    if shown.is_symlink():
        real = shown.resolve()
        if not real.exists():
            raise SpecError(f"-o {str(shown)!r} is a symbolic link to {str(real)!r}, "
                            "which does not exist")
        target = real
    if target.name in ("", "..") or target == target.parent:
        raise SpecError(f"-o {str(shown)!r}: give a folder of its own for the report")
    if target.exists() and not target.is_dir():
        raise SpecError(f"-o {str(shown)!r} is a file, not a folder")
    if clean:
        recover_stale_staging(target)
    try:
        non_empty = target.is_dir() and any(target.iterdir())
    except OSError as exc:
        raise SpecError(f"-o {str(shown)!r}: cannot be read ({exc.strerror or exc})") from None
    if non_empty and not force:
        raise SpecError(f"-o {str(shown)!r} is not empty; pass --force to replace it")
    ancestor = target.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise SpecError(f"-o {str(shown)!r}: {str(ancestor)!r} is a file, not a folder")
    _probe_folder(ancestor, "-o", shown)
    return target


def render(report: ReportData) -> dict[str, bytes]:
    """Every file of the report by name: the Markdown, the HTML, the JSON and the PNGs."""
    blocks = report_blocks(report.data)
    files = {
        "report.md": render_markdown(blocks).encode("utf-8"),
        "report.html": render_html(blocks, report.images, report_title(report.data))
        .encode("utf-8"),
        "report.json": dumps(report.data).encode("utf-8"),
    }
    files.update(report.images)
    return files


class _MovedAside:
    """The previous report, moved aside to ``old`` while the new one goes to ``target``.

    :meth:`undo` is what a signal does at any point of the swap (registered with
    :func:`~ballscrew_opt.files.register_temporary`): before the new report is in
    place it puts the previous one back; after, it finishes the swap (removes the
    previous one). Never both folders, never neither.
    """

    def __init__(self, old: Path, target: Path):
        self.old = old
        self.target = target
        self.replaced = False  # the new report is in place

    def undo(self) -> None:
        if self.replaced:
            shutil.rmtree(self.old, ignore_errors=True)
        elif self.old.is_dir() and not self.target.exists() and not self.target.is_symlink():
            os.rename(self.old, self.target)


def write_files(files: dict[str, bytes], out_dir: Path, force: bool = False) -> Path:
    """Write ``files`` into ``out_dir`` atomically (see the module docstring).

    Returns
    -------
    Path
        The absolute folder written.
    """
    shown = Path(out_dir)
    target = check_output_dir(shown, force)
    with deferred_signals():  # created and registered as one step (a signal removes it)
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-{os.getpid()}-",
                                            dir=target.parent))
        except OSError as exc:
            raise SpecError(f"-o {str(shown)!r}: cannot write in {str(target.parent)!r} "
                            f"({exc.strerror or exc})") from None
        register_temporary(staging)
    aside = None
    try:
        for name, content in files.items():
            (staging / name).write_bytes(content)
        os.chmod(staging, 0o777 & ~_umask())  # mkdtemp makes it 0700
        with deferred_signals():
            # The folder may have changed while we built.
            check_output_dir(shown, force, clean=False)
            if target.is_dir() and any(target.iterdir()):
                old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-{os.getpid()}-",
                                            dir=target.parent))
                os.rmdir(old)
                aside = _MovedAside(old, target)
                register_temporary(old, aside.undo)
                os.rename(target, old)
            # rename(2) replaces an empty folder and creates an absent one.
            os.rename(staging, target)
            forget_temporary(staging)
            if aside is not None:
                aside.replaced = True
    except BaseException as exc:
        with deferred_signals():
            shutil.rmtree(staging, ignore_errors=True)
            forget_temporary(staging)
            if aside is not None:
                aside.undo()  # put the previous report back
                forget_temporary(aside.old)
        if isinstance(exc, OSError):
            raise SpecError(f"-o {str(shown)!r}: cannot be written "
                            f"({exc.strerror or exc})") from None
        raise
    if aside is not None:
        with deferred_signals():
            aside.undo()  # the swap done: the previous report goes
            forget_temporary(aside.old)
    return target


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def build_report(out_dir: Path, problem_path: Path | None = None,
                 sizing_path: Path | None = None, options: ReportOptions | None = None,
                 force: bool = False,
                 progress: Callable[[str, int, int], None] | None = None) -> Path:
    """Run everything once and write the report folder.

    Parameters
    ----------
    out_dir : path
        The report folder (created; must be absent or empty unless ``force``).
    problem_path, sizing_path : path, optional
        The problem (default: the paper's rig) and the sizing spec (none: no sizing).
    options : ReportOptions, optional
    force : bool
        Replace a non-empty ``out_dir``.
    progress : callable(description, done, total), optional

    Returns
    -------
    Path
        The folder written.
    """
    check_output_dir(Path(out_dir), force)  # fail before a minute of work
    report = collect(problem_path, sizing_path, options, progress)
    return write_files(render(report), Path(out_dir), force)
