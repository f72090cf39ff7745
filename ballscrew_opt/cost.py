"""The cost model: the work a request asks for, counted and capped before anything is allocated.

Every command consults it before it allocates memory in proportion to an input
(issue 19 items 1 and 6):

* a plan sampled at the controller's sample time T_s has t_f / T_s samples
  (:func:`sample_count`). A plan table (``solve --export``,
  :func:`ballscrew_opt.plan_io.plan_table`) holds at most
  :data:`ballscrew_opt.plan_io.MAX_PLAN_ROWS` rows (what a plan file bsopt reads
  back can hold); an envelope check (:func:`ballscrew_opt.plan_io.envelope_check`)
  samples a plan one sample at a time only up to :data:`MAX_CHECK_SAMPLES`, and a
  longer bang-bang, triangular or piecewise-constant-acceleration plan phase by
  phase, in work bounded by its phases;
* a simulation is plants x samples x substeps: the simulator's fitted model
  (:func:`ballscrew_opt.simulation.batch.estimate`), checked by
  :func:`ballscrew_opt.simulation.batch.check_request` against
  :data:`MAX_ESTIMATED_SECONDS` and :data:`MAX_ESTIMATED_BYTES`, and at most
  :data:`MAX_SAMPLES` samples whatever ``--no-limit`` says. ``simulate``, ``tune``
  and ``report`` consult it before any plant is drawn or any grid is built.

A request beyond a cap is refused with one line (:class:`~ballscrew_opt.errors.SpecError`,
exit 2: the request, not the problem, is what to change) that names the inputs as
the caller gives them (the command's flags, the problem's keys).
"""

from __future__ import annotations

import math

from ballscrew_opt.errors import SpecError

#: A simulation whose estimated compute time exceeds this is refused (unless limit=False), s.
MAX_ESTIMATED_SECONDS = 600.0
#: A simulation whose estimated memory exceeds this is refused (unless limit=False), bytes.
MAX_ESTIMATED_BYTES = 2 * 2**30
#: Samples of one simulation at most, whatever --no-limit says (the sample grid and
#: the reference tables are held in memory: 24 bytes a sample).
MAX_SAMPLES = 1e9
#: Samples an envelope check evaluates one by one at most (in blocks, so memory stays
#: bounded; 1e7 samples of a plan table take about 5 s). A longer plan is checked
#: phase by phase when its phases allow it (plan_io.envelope_check), else refused.
MAX_CHECK_SAMPLES = 1e7
#: Samples evaluated at once by a check that walks a long plan (bounds its memory to
#: a few MB).
CHECK_BLOCK_SAMPLES = 1 << 16


def g(value: float) -> str:
    """A number for a message: 4 significant digits (never hundreds of digits)."""
    return f"{value:.4g}"


def sample_count(duration_s: float, sample_time_s: float) -> float:
    """Samples of T_s in a duration: duration / T_s (inf when it overflows), a float.

    Parameters
    ----------
    duration_s, sample_time_s : float
        s (> 0).
    """
    samples = float(duration_s) / float(sample_time_s)  # a float overflows to inf
    return samples if math.isfinite(samples) else math.inf


def check_samples(duration_s: float, sample_time_s: float, cap: float, *,
                  duration_name: str, sample_time_name: str, what: str = "samples",
                  advice: str = "ask for less") -> float:
    """Refuse (SpecError) a duration of more than ``cap`` samples of T_s; the count.

    The message is one line: ``X s (duration_name) / T_s s (sample_time_name) is N
    what, above the cap of C; advice``.

    Parameters
    ----------
    duration_s, sample_time_s : float
        s.
    cap : float
        Largest count allowed.
    duration_name, sample_time_name : str
        How the message names them (a flag, a key, "the plan's t_f").
    what : str
        What is counted ("samples", "rows").
    advice : str
        What to do instead.

    Returns
    -------
    float
        duration / T_s.
    """
    samples = sample_count(duration_s, sample_time_s)
    if not samples <= cap:
        shown = f"{int(cap)}" if cap == int(cap) and cap < 1e6 else f"{cap:.3g}"
        raise SpecError(
            f"{g(duration_s)} s ({duration_name}) / {g(sample_time_s)} s ({sample_time_name}) "
            f"is {g(samples)} {what}, above the cap of {shown}; {advice}"
        )
    return samples


def check_work(seconds: float, nbytes: float, request: str, no_limit: str | None = None) -> None:
    """Refuse (SpecError) an estimate beyond MAX_ESTIMATED_SECONDS or MAX_ESTIMATED_BYTES.

    Parameters
    ----------
    seconds : float
        Estimated compute time, s.
    nbytes : float
        Estimated memory, bytes.
    request : str
        The request as the message states it (its inputs named as the user gave them).
    no_limit : str, optional
        How to run it anyway (``--no-limit``); None when the command has no such switch.
    """
    anyway = f", or pass {no_limit}" if no_limit else ""
    if not seconds <= MAX_ESTIMATED_SECONDS:
        raise SpecError(
            f"{request}: estimated {g(seconds)} s of compute, above the cap of "
            f"{MAX_ESTIMATED_SECONDS:g} s; ask for less{anyway}"
        )
    if not nbytes <= MAX_ESTIMATED_BYTES:
        raise SpecError(
            f"{request}: estimated {g(nbytes / 2**20)} MiB of memory, above the cap of "
            f"{MAX_ESTIMATED_BYTES / 2**20:g} MiB; ask for less{anyway}"
        )
