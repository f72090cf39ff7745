"""Write TOML documents: the inverse of :func:`tomllib.loads` for bsopt's files.

Problem files that bsopt writes (``size --write-problem``, ``tune --write``,
``identify --write``) go through :func:`dumps_toml`, so that every written file
reads back with :func:`tomllib.loads` to the same values (floats by ``repr``,
which round-trips exactly). Only what bsopt's files hold is supported: strings,
booleans, ints, floats (``inf``/``nan`` included), arrays of those or of arrays,
tables (nested as ``[a.b]``) and arrays of tables (``[[a]]``).

:func:`write_new_text` is the one rule for writing such a file: never replace an
existing file unless asked, and never leave half a file behind.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


def _scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        # A JSON string is a valid TOML basic string (same escapes).
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, Sequence):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} to TOML")


def _is_table(value: Any) -> bool:
    return isinstance(value, Mapping)


def _is_table_array(value: Any) -> bool:
    return (
        isinstance(value, Sequence)
        and not isinstance(value, str)
        and len(value) > 0
        and all(isinstance(v, Mapping) for v in value)
    )


def _key(name: str) -> str:
    bare = name.replace("_", "").replace("-", "").isalnum() and name.isascii()
    return name if bare else json.dumps(name)


def _emit(table: Mapping[str, Any], path: list[str], lines: list[str],
          comments: Mapping[str, str]) -> None:
    scalars = [(k, v) for k, v in table.items() if not _is_table(v) and not _is_table_array(v)]
    for k, v in scalars:
        line = f"{_key(k)} = {_scalar(v)}"
        comment = comments.get(".".join([*path, k]))
        lines.append(f"{line}  # {comment}" if comment else line)
    for k, v in table.items():
        if _is_table(v):
            lines.append("")
            head = ".".join(_key(p) for p in [*path, k])
            comment = comments.get(".".join([*path, k]))
            lines.append(f"[{head}]" + (f"  # {comment}" if comment else ""))
            _emit(v, [*path, k], lines, comments)
        elif _is_table_array(v):
            for item in v:
                lines.append("")
                lines.append("[[" + ".".join(_key(p) for p in [*path, k]) + "]]")
                _emit(item, [*path, k], lines, comments)


def dumps_toml(document: Mapping[str, Any], header: str = "",
               comments: Mapping[str, str] | None = None) -> str:
    """A TOML text that :func:`tomllib.loads` reads back to ``document``.

    Parameters
    ----------
    document : mapping
        Top-level keys; values are scalars, arrays, tables or arrays of tables.
    header : str, optional
        Free text written as ``#`` comment lines at the top (one per line).
    comments : mapping of str to str, optional
        End-of-line comments keyed by dotted path (``"plant.beta_min"``,
        ``"plant"`` for a table header), e.g. units and where a value came from.
    """
    lines = [f"# {line}".rstrip() for line in header.splitlines()] if header else []
    body: list[str] = []
    _emit(document, [], body, comments or {})
    while body and body[0] == "":
        body.pop(0)
    if lines and body:
        lines.append("")
    return "\n".join(lines + body) + "\n"


def write_new_text(path: str | Path, text: str, force: bool = False,
                   option: str = "--write") -> Path:
    """Write ``text`` to ``path``: refuse an existing file unless ``force``, never half a file.

    The rule is :func:`ballscrew_opt.files.write_new_bytes` (the one rule
    for every file bsopt writes): the text goes to a temporary file in the same
    folder first; without ``force`` it is then linked into place with
    :func:`os.link`, which fails if the name exists (so a file created meanwhile is
    not replaced either); with ``force`` it replaces the file atomically. Call
    :func:`ballscrew_opt.files.check_new_file` before the work starts to
    fail early on a bad path.

    Parameters
    ----------
    path : str or Path
    text : str
    force : bool, default False
        Replace an existing file.
    option : str
        The option the user gave, for messages.

    Raises
    ------
    SpecError
        The file exists (without ``force``), is a directory or not a regular file, or
        its folder is missing or not writable; one line naming ``option`` and the path.
    """
    from ballscrew_opt.files import write_new_bytes

    return write_new_bytes(path, text.encode("utf-8"), option, force)
