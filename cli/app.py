"""The Typer application and the error contract of every command.

Every failure a user can cause ends as one line on stderr and an exit code a
script can read: 2 bad input (a key, a value, a rule; also a request too big for
the free memory, a MemoryError), 3 infeasible problem, 4 solver failure. Click's
own usage errors are folded into the same one line.
SIGINT and SIGTERM end a run as one line and exit 128 + the signal number (130,
143), after the clean-up of any file being written; a closed stdout pipe
(``bsopt size | head -1``) ends it quietly with 141 (128 + SIGPIPE). Warnings
of numpy, scipy and cvxpy are not shown; a run that succeeds says on one line
how many there were (unless Python's own ``-W`` / ``PYTHONWARNINGS`` asks for them).
docs/robustness.md lists these rules.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import warnings

import typer
from typer._click.exceptions import NoArgsIsHelpError
from typer.core import TyperCommand, TyperGroup

import bsopt
from ballscrew_opt.errors import (
    EXIT_BAD_INPUT,
    EXIT_INFEASIBLE,
    EXIT_SOLVER_FAILURE,
    BsoptError,
    InfeasibleError,
    SolverError,
)

#: Exit status of a run ended by a closed stdout pipe (128 + SIGPIPE, as the shell reports).
EXIT_BROKEN_PIPE = 141
#: Signals that end a run cleanly (files being written are cleaned up first).
HANDLED_SIGNALS = ("SIGINT", "SIGTERM")


class _Interrupted(BaseException):
    """SIGINT or SIGTERM, carried past typer (which would swallow a KeyboardInterrupt)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class _BrokenPipe(BaseException):
    """stdout was closed by its reader; carried past typer (which would exit 1)."""


_received: list[int] = []


#: The real stderr (a duplicate of fd 2) once a signal has muted fd 2.
_saved_stderr: list[int] = []


def _mute_stderr() -> None:
    """After a signal only bsopt's one line reaches stderr: libraries that catch the
    signal themselves (IPOPT prints a KeyboardInterruptException warning) write to
    /dev/null. Only done when sys.stderr is the process's fd 2 (not under CliRunner)."""
    if _saved_stderr:
        return
    try:
        if sys.stderr.fileno() != 2:
            return
        sys.stderr.flush()
        _saved_stderr.append(os.dup(2))
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


#: True while a command runs (set and cleared by BsoptGroup._run): a signal stops it.
#: Outside, the command's outcome is decided (its exit code, its files) and a signal
#: changes nothing, see _end_of_run.
_running = [False]
#: Set by main(): the process exits after the run (the console script, not CliRunner).
_console = [False]


def _on_signal(signum, frame):
    if not _running[0]:
        return
    # The files being written: a step that must not be cut in half holds the signal
    # (it comes back when the step ends); otherwise every registered temporary goes
    # now, as the handler can run anywhere, also inside the writer's own clean-up.
    # Not imported yet, or still being imported (the signal came during its import):
    # nothing is registered.
    files = sys.modules.get("ballscrew_opt.files")
    hold = getattr(files, "hold_signal", None)
    remove = getattr(files, "remove_temporaries", None)
    if hold is not None and remove is not None:
        if hold(signum):
            return
        remove()
    _received.append(signum)
    _mute_stderr()
    # Raised where Python is running; `except BaseException` clean-ups run as for Ctrl-C.
    raise KeyboardInterrupt


def _install_signal_handlers() -> dict:
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for name in HANDLED_SIGNALS:
        number = getattr(signal, name, None)
        # An inherited "ignore" (nohup, a background job of a script) is kept.
        if number is not None and signal.getsignal(number) is not signal.SIG_IGN:
            previous[number] = signal.signal(number, _on_signal)
    return previous


def _signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _quiet_stdout() -> None:
    """After EPIPE: point stdout at /dev/null so that Python's final flush is silent."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _warning_source(filename: str) -> str:
    path = filename.replace("\\", "/")
    if "site-packages/" in path:
        return path.split("site-packages/")[-1].split("/")[0]
    return "bsopt" if "ballscrew_opt/" in path or "/cli/" in path else "python"


def _warning_note(caught: list) -> str:
    """One line that stands for the library warnings of a successful run."""
    sources = ", ".join(sorted({_warning_source(w.filename) for w in caught}))
    first = " ".join(str(caught[0].message).split())
    if len(first) > 100:
        first = first[:97] + "..."
    return (f"bsopt: note: {len(caught)} library warning(s) hidden ({sources}; first: "
            f"{first!r}); PYTHONWARNINGS=default shows them")


#: A whole number of 16 digits or more standing alone in a message (not in a name or path).
_LONG_INTEGER = re.compile(r"(?<![\w./\\-])-?\d{16,}(?![\w/\\-]|\.\w)")


def _short_integer(match: re.Match) -> str:
    return f"{float(match.group(0)):.6g}"


def one_line(message: str) -> str:
    """A message as one line, with very long whole numbers in exponent form (1e+300)."""
    return _LONG_INTEGER.sub(_short_integer, " ".join(message.split()))


def _fail(message: str, code: int) -> int:
    typer.echo(f"bsopt: error: {one_line(message)}", err=True)
    return code


def _plain_values(params: list) -> list:
    """Plain option values are converted without pydantic (start-up, cli/_coerce.py)."""
    from bsopt import _coerce

    return _coerce.install(params)


class BsoptCommand(TyperCommand):
    """A TyperCommand whose plain option values skip typer's pydantic conversion."""

    def get_params(self, ctx):  # noqa: D401 - click's signature
        return _plain_values(super().get_params(ctx))

    def invoke(self, ctx):  # noqa: D401 - click's signature
        _command[0] = ctx.info_name  # the advice of an out-of-memory line names its flags
        return super().invoke(ctx)


class BsoptGroup(TyperGroup):
    """A TyperGroup whose errors are one line each, in CliRunner and in a shell."""

    def get_params(self, ctx):  # noqa: D401 - click's signature
        return _plain_values(super().get_params(ctx))

    def invoke(self, ctx):  # noqa: D401 - click's signature
        try:
            result = super().invoke(ctx)
            sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
            return result
        except KeyboardInterrupt:
            raise _Interrupted(_received[-1] if _received else signal.SIGINT) from None
        except BrokenPipeError:
            raise _BrokenPipe from None
        except SystemExit as exc:  # rich's answer to a closed pipe: SystemExit(1)
            if isinstance(exc.__context__, BrokenPipeError):
                raise _BrokenPipe from None
            raise

    def main(self, *args, **kwargs):  # noqa: D401 - click's signature
        kwargs["standalone_mode"] = False
        _received.clear()
        previous: dict = {}
        capture = not sys.warnoptions
        with warnings.catch_warnings(record=capture) as caught:
            if capture:
                warnings.simplefilter("default")
            try:
                code = self._run(args, kwargs, previous)
            finally:
                _end_of_run(previous)
        if code == 0 and caught:
            typer.echo(_warning_note(caught), err=True)
        sys.exit(code)

    def _run(self, args, kwargs, previous: dict) -> int:
        """Run the command; return the exit code (printing the one error line).

        The handlers of SIGINT and SIGTERM are installed (their previous ones put in
        ``previous``) inside the ``try`` that turns a signal into its exit code, and
        act only until the command has returned or raised (``_running``).
        """
        try:
            try:
                _running[0] = True
                previous.update(_install_signal_handlers())
                result = super().main(*args, **kwargs)
            finally:
                _running[0] = False
        except BaseException as exc:
            done = isinstance(exc, _BrokenPipe) or (isinstance(exc, SystemExit)
                                                    and exc.code in (0, None))
            if _received and not done:
                # The signal came first: whatever ended the run after it (a library's
                # import cut in half, then an AttributeError; an error raised by the
                # clean-up it started; a library's own exit) is the signal's doing.
                return _interrupted(_received[-1])
            return _exit_code_of(exc)
        if result == 130 or _received:
            # 130: typer's answer to a KeyboardInterrupt while parsing. A signal a
            # library swallowed (IPOPT stops and returns) still ends the run.
            return _interrupted(_received[-1] if _received else signal.SIGINT)
        return result if isinstance(result, int) else 0


def _exit_code_of(error: BaseException) -> int:
    """The exit code of a run that raised ``error`` (printing its one line); errors
    that are not the user's (a bug) are raised again."""
    try:
        raise error
    except NoArgsIsHelpError as exc:  # bare `bsopt`: the help is the message
        help_text = exc.format_message()  # typer's rich help prints itself, returns ""
        if help_text:
            typer.echo(help_text)
        return EXIT_BAD_INPUT
    except typer.TyperException as exc:  # click's usage errors (typer vendors click)
        return _fail(exc.format_message().replace("\n", " "), EXIT_BAD_INPUT)
    except typer.Abort:
        return _fail("aborted", 1)
    except InfeasibleError as exc:
        return _fail(f"infeasible: {exc}", EXIT_INFEASIBLE)
    except SolverError as exc:
        return _fail(f"solver failure: {exc}", EXIT_SOLVER_FAILURE)
    except BsoptError as exc:
        from bsopt.common import flag_wording

        return _fail(flag_wording(str(exc)), EXIT_BAD_INPUT)
    except MemoryError as exc:  # a request too big for the free memory: a bad input
        return _fail(_out_of_memory(exc), EXIT_BAD_INPUT)
    except (_Interrupted, KeyboardInterrupt) as exc:
        signum = getattr(exc, "signum", _received[-1] if _received else signal.SIGINT)
        return _interrupted(signum)
    except _BrokenPipe:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE


def _end_of_run(previous: dict) -> None:
    """The command is over: put the previous signal handlers back, or, in the console
    script, ignore SIGINT and SIGTERM until the process has exited.

    Nothing is being written any more and the exit code is decided. A signal now
    would otherwise reach Python's own handlers (at interpreter shutdown: "Exception
    ignored in threading._shutdown ... KeyboardInterrupt" and exit 0, or a death by
    the signal without the one line) and say nothing true about the run. Ignoring is
    chosen over ending with ``os._exit`` (after a flush), which would skip Python's
    own finalisation and the atexit clean-ups of the libraries. The interpreter
    keeps an ignored signal ignored while it shuts down (it resets only Python
    handlers), and bsopt leaves no thread for the shutdown to wait on.
    """
    for number, handler in previous.items():
        signal.signal(number, signal.SIG_IGN if _console[0] else handler)


#: The command being run (set by BsoptGroup.invoke), for advice that names its flags.
_command: list[str | None] = [None]
#: What each command can ask less of, in its own flags.
_LESS = {
    "simulate": ("fewer plants with --n", "a shorter --horizon"),
    "tune": ("fewer plants with --n", "a shorter --horizon"),
    "adapt": ("fewer plants with --n", "a shorter --horizon", "fewer --moves"),
    "report": ("fewer Monte Carlo plants with --monte-carlo", "fewer --intervals"),
    "table1": ("a shorter --horizon",),
    "solve": ("fewer intervals with -N or --intervals",),
}


def _out_of_memory(exc: MemoryError) -> str:
    """The one line of a MemoryError (``bsopt simulate --n 1e9 --no-limit``), with the
    advice in the flags of the command that was run."""
    exc.__traceback__ = None  # let the frames' arrays go before anything else is made
    what = " ".join(str(exc).split()) or "an allocation failed"
    less = list(_LESS.get(_command[0] or "", ("a smaller problem",)))
    if _command[0] in ("simulate", "tune", "adapt", "report", "table1"):
        less.append("keep the request limits: drop --no-limit")
    return f"out of memory: {what}; ask for less ({', '.join(less[:-1])}" + (
        f", or {less[-1]})" if len(less) > 1 else f"{less[-1]})")


def _interrupted(signum: int) -> int:
    line = f"bsopt: interrupted ({_signal_name(signum)})\n"
    if _saved_stderr:
        try:
            os.write(_saved_stderr[0], line.encode())
            return 128 + int(signum)
        except OSError:
            pass
    typer.echo(line, err=True, nl=False)
    return 128 + int(signum)


app = typer.Typer(
    name="bsopt",
    cls=BsoptGroup,
    help=(
        "Robust time-optimal motion and motor sizing for ball-screw servo axes "
        "(after Choi & Son, GSMC with bounded inputs). Exit codes: 0 ok, 2 bad input, "
        "3 infeasible, 4 solver failure."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # click's plain help: typer's rich help imports rich.markdown and markdown_it
    # (~40 ms of a 75 ms budget, issue 13) and shows flags as `<bool>`
    rich_markup_mode=None,
)


@app.callback()
def _root() -> None:
    """Robust time-optimal motion and motor sizing for ball-screw servo axes."""


#: One line per command for the top-level --help, whole at 80 columns (click cuts a
#: longer first sentence with "..."); each command's own --help has the full text.
SHORT_HELP = {
    "solve": "Robust time-optimal move: exact, CasADi, cvxpy, bounds.",
    "simulate": "Closed loop (SMC, GSMC, improved GSMC) over plant sets.",
    "table1": "Reproduce the paper's Table 1 in closed loop.",
    "size": "Size motor and ball screw with worst-case move times.",
    "report": "Write the whole study as Markdown, HTML and JSON.",
    "tune": "Tune c, eta, phi and the plan margin on the box.",
    "identify": "The (beta, alpha) box a logged move is consistent with.",
    "adapt": "K moves, each re-planned on the box learnt so far.",
}


def _register() -> None:
    # Command modules import only typer and the light parts of the library.
    from bsopt import solve

    app.command("solve", cls=BsoptCommand, short_help=SHORT_HELP["solve"])(solve.solve)
    from bsopt import simulate, table1

    app.command("simulate", cls=BsoptCommand,
                short_help=SHORT_HELP["simulate"])(simulate.simulate)
    app.command("table1", cls=BsoptCommand, short_help=SHORT_HELP["table1"])(table1.table1)
    from bsopt import size

    app.command("size", cls=BsoptCommand, short_help=SHORT_HELP["size"])(size.size)
    from bsopt import report

    app.command("report", cls=BsoptCommand, short_help=SHORT_HELP["report"])(report.report)
    from bsopt import tune

    app.command("tune", cls=BsoptCommand, short_help=SHORT_HELP["tune"])(tune.tune)
    from bsopt import adapt, identify

    app.command("identify", cls=BsoptCommand,
                short_help=SHORT_HELP["identify"])(identify.identify)
    app.command("adapt", cls=BsoptCommand, short_help=SHORT_HELP["adapt"])(adapt.adapt)


_register()

# The imports are done: Python's own handlers again (see cli/__init__.py).
if signal.getsignal(signal.SIGINT) is bsopt._early_signal:
    signal.signal(signal.SIGINT, signal.default_int_handler)
if signal.getsignal(signal.SIGTERM) is bsopt._early_signal:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def main() -> None:
    """Entry point of the `bsopt` console script."""
    _console[0] = True
    # Until the run's own handlers (typer builds the commands first, tens of ms): one
    # line and 130 or 143, as during the imports (cli/__init__.py).
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, bsopt._early_signal)
    if signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
        signal.signal(signal.SIGTERM, bsopt._early_signal)
    app()
