"""The `bsopt` command line (installed as the package ``bsopt``).

It reads files, calls the library and formats what comes back; it never
computes. One module per command.

The lines below run first, before the imports of the command line (a few tenths
of a second): Ctrl-C (SIGTERM) meanwhile ends the run at once with one line and
exit 130 (143) (nothing is being written yet), never a traceback and never
swallowed by an import-time callback. cli/app.py puts Python's own handlers back
once its imports are done (so a program that imports bsopt keeps the usual
KeyboardInterrupt and SIGTERM), and
``main()`` then installs the handlers of a run. Nothing changes in an interactive
session.
"""

import _signal  # the C module: `signal` would import enum first (10 ms)
import os as _os
import sys as _sys


def _early_interrupt_hook(kind, value, traceback, _previous=_sys.excepthook):
    interactive = hasattr(_sys, "ps1") or _sys.flags.interactive
    if issubclass(kind, KeyboardInterrupt) and not interactive:
        try:
            _sys.stderr.write("bsopt: interrupted (SIGINT)\n")
            _sys.stderr.flush()
        finally:
            _os._exit(130)
    _previous(kind, value, traceback)


def _early_signal(signum, frame):
    name = b"SIGTERM" if signum == _signal.SIGTERM else b"SIGINT"
    try:
        _os.write(2, b"bsopt: interrupted (" + name + b")\n")
    finally:
        _os._exit(128 + signum)


if _sys.excepthook is _sys.__excepthook__:
    _sys.excepthook = _early_interrupt_hook
interactive = hasattr(_sys, "ps1") or _sys.flags.interactive
if not interactive and _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler:
    _signal.signal(_signal.SIGINT, _early_signal)
if not interactive and _signal.getsignal(_signal.SIGTERM) == _signal.SIG_DFL:
    _signal.signal(_signal.SIGTERM, _early_signal)  # an inherited "ignore" is kept
del interactive
