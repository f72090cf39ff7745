"""Option values without pydantic where the conversion is plain (start-up, issue 13 item 6).

typer 0.29 converts every option value through a pydantic ``TypeAdapter``: the first
one imports pydantic and builds its schemas, 60-80 ms of the ~0.3 s that
`bsopt solve -m exact` may take. Almost every value bsopt's options take is plain:
an option left at its default, a whole number, a decimal number, a string, a path.
For those, :class:`PlainRuntimeParam` converts the value itself, to the very value
pydantic returns (a number only when it matches a strict pattern on which Python's
``int``/``float`` and pydantic agree; a path with typer's own path checks after
``Path(text)``, which is what pydantic does). Anything else -- a malformed number,
``inf``, a ranged or clamped option, a choice, a custom parser -- goes to typer's own
adapter, built on first need, so error messages and unusual values are typer's, word
for word.

:func:`install` puts it on parameters (cli/app.py: those of every command, the help
option included); with a typer whose internals differ it does nothing (typer's
conversion is then used).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from typer import core as _typer_core

try:
    from typer import _coercion
    from typer._param_types import coerce_cli_path
except ImportError:  # pragma: no cover - another typer: keep its conversion
    _coercion = None

#: Whole numbers as Python's int() and pydantic read them alike (no "+", "_", spaces,
#: leading zeros; 18 digits at most, far from int()'s 4300-digit limit).
_INT = re.compile(r"-?(?:0|[1-9][0-9]{0,17})")
#: Decimal numbers on which float() and pydantic agree (both round correctly);
#: no "inf"/"nan", "_", spaces or a sign on the exponent's absence of digits.
_FLOAT = re.compile(r"-?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")

#: A value this module does not convert (typer's adapter does).
_UNSURE = object()


def _leaf(annotation: Any, value: Any) -> Any:
    """``value`` as pydantic would convert it to ``annotation``, or :data:`_UNSURE`."""
    kind = type(value)
    if annotation is int:
        if kind is int:
            return value
        if kind is str and _INT.fullmatch(value):
            return int(value)
    elif annotation is float:
        if kind is float:
            return value
        if kind is str and _FLOAT.fullmatch(value):
            return float(value)
    elif annotation is str:
        if kind is str:
            return value
    return _UNSURE


if _coercion is not None:

    @dataclass(frozen=True)
    class PlainRuntimeParam(_coercion.RuntimeParam):
        """typer's RuntimeParam with a pydantic-free path for plain values."""

        descriptor: Any = None
        _adapter: list = field(default_factory=list, compare=False, repr=False)

        def _typer_param(self):
            if not self._adapter:
                self._adapter.append(_coercion.build_runtime_param(self.descriptor))
            return self._adapter[0]

        def _plain(self, value: Any, param, ctx) -> Any:
            info = self.parameter_info
            annotation = self.annotation
            if info.parser is not None or self.descriptor.file_annotation is not None:
                return _UNSURE
            origin = getattr(annotation, "__origin__", None)
            if origin is list:
                args = getattr(annotation, "__args__", ())
                if len(args) != 1:
                    return _UNSURE
                items = value if isinstance(value, (list, tuple)) else [value]
                out = [self._plain_leaf(args[0], item, param, ctx) for item in items]
                return _UNSURE if any(item is _UNSURE for item in out) else out
            return self._plain_leaf(annotation, value, param, ctx)

        def _plain_leaf(self, annotation: Any, value: Any, param, ctx) -> Any:
            info = self.parameter_info
            if annotation in (int, float):
                if info.min is not None or info.max is not None or info.clamp:
                    return _UNSURE
                return _leaf(annotation, value)
            if annotation is str:
                return _leaf(annotation, value)
            if annotation is Path and info.path_type is None:
                if isinstance(value, str) and value:
                    # pydantic's Path(text), then typer's own checks on the Path (an
                    # error there goes to typer's adapter, for typer's message)
                    return coerce_cli_path(Path(value), info, path_type=Path, param=param,
                                           ctx=ctx)
                return _UNSURE
            return _UNSURE

        def _coerce_value(self, value: Any, param, ctx) -> Any:
            try:
                plain = self._plain(value, param, ctx)
            except Exception:  # e.g. a path check failed: typer's adapter says it, its way
                plain = _UNSURE
            if plain is not _UNSURE:
                return plain
            return self._typer_param()._coerce_value(value, param=param, ctx=ctx)


def install(params):
    """Give each typer parameter of ``params`` that has no converter yet a
    :class:`PlainRuntimeParam`; returns ``params``. Nothing happens with a typer whose
    internals are not the ones this module was written against."""
    base = getattr(_typer_core, "_TyperParameter", None)
    if _coercion is None or base is None or not hasattr(base, "get_runtime_param"):
        return params
    for param in params:
        descriptor = getattr(param, "type_descriptor", None)
        if not isinstance(param, base) or descriptor is None:
            continue
        if getattr(param, "_runtime_param", False) is not None:
            continue  # already built (or not the attribute this was written for)
        param._runtime_param = PlainRuntimeParam(
            parameter_info=descriptor.parameter_info, annotation=descriptor.annotation,
            descriptor=descriptor)
    return params
