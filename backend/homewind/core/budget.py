"""How much one analysis may cost: a deadline and a ceiling of simulated work, per thread.

The simulator checks the budget between chunks of steps (``core.simulator``), so work that has
run out of time stops within a chunk (a fraction of a second) instead of keeping a core busy
after its client gave up, and a request that would simulate more element-steps than allowed is
refused before it starts. The caller (the API's worker pool, a CLI command) opens a budget with
:func:`limits` around the analysis; without one, nothing is limited. Thread-local, because the
API runs analyses on a pool of threads.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

from homewind.errors import HomewindError, RequestError

# [element-steps] one request's ceiling of simulated work when the caller sets none but asks for
# the default: ~1 minute of the kernel on one core (~20 ns per element-step)
DEFAULT_MAX_ELEMENT_STEPS = 3_000_000_000

# [steps] the longest one run may be at its Δt, the forward record or one return (T_max/Δt + glide):
# 2.8 h at the finest dt_s (0.01 s), 55 h at the default 0.2 s. What it bounds is memory: a run's
# arrays (the recorded wind, a route kept for the plot) hold ~50 B per step, so 50 MB at the cap;
# the field bounds alone allowed t_max_s 86 400 at dt_s 0.01, 8.6 M steps, gigabytes before any work
MAX_RUN_STEPS = 1_000_000

_local = threading.local()


class StepLimit(RequestError):
    """One run would pass :data:`MAX_RUN_STEPS` (422, field ``dt_s``): the request's step, not one moment, is wrong."""


def check_steps(steps: int, what: str) -> None:
    """:class:`StepLimit` when one run of ``steps`` would pass :data:`MAX_RUN_STEPS`."""
    if steps > MAX_RUN_STEPS:
        raise StepLimit(f"{what} would take {steps:.3g} steps of dt_s, more than the {MAX_RUN_STEPS:.0e} any one "
                           "run is simulated for: ask for a longer dt_s or a shorter t_max_s", field="dt_s")


class AnalysisCancelled(HomewindError):
    """The analysis ran past its deadline and was stopped (the API answers 504)."""

    code = "timeout"


@contextmanager
def limits(seconds: float | None = None, max_element_steps: int | None = None) -> Iterator[None]:
    """Run the body with a deadline ``seconds`` [s] from now and a ceiling of simulated element-steps."""
    previous = getattr(_local, "budget", None)
    _local.budget = {"deadline": None if seconds is None else time.monotonic() + seconds,
                     "seconds": seconds, "max": max_element_steps, "used": 0}
    try:
        yield
    finally:
        _local.budget = previous


def check() -> None:
    """Raise :class:`AnalysisCancelled` when the thread's deadline has passed."""
    b = getattr(_local, "budget", None)
    if b is not None and b["deadline"] is not None and time.monotonic() > b["deadline"]:
        raise AnalysisCancelled(f"the analysis ran past its limit of {b['seconds']:g} s and was stopped")


class WorkLimit(RequestError):
    """The request's simulated work passes the ceiling (422, field ``draws``): the whole request is refused,
    never one flight of a batch (a batch must not answer for a subset that depends on its order)."""


def charge(element_steps: int) -> None:
    """Count ``element_steps`` of simulated work; :class:`WorkLimit` (422) past the ceiling."""
    b = getattr(_local, "budget", None)
    if b is None or b["max"] is None:
        return
    b["used"] += int(element_steps)
    if b["used"] > b["max"]:
        raise WorkLimit(f"this request would simulate {b['used']:.3g} element-steps (draws × methods × cells × "
                        f"instants × return steps), more than the limit of {b['max']:.3g} (HOMEWIND_MAX_WORK): "
                        "ask for fewer draws, methods, cells or instants, or a longer dt_s", field="draws")


def check_estimate(element_steps: int, what: str) -> None:
    """:class:`WorkLimit` when an estimate of a whole request passes the ceiling, before any of it runs (nothing is
    charged: the parts charge what they really simulate as they go). ``what`` says what to ask less of."""
    b = getattr(_local, "budget", None)
    if b is None or b["max"] is None or element_steps <= b["max"]:
        return
    raise WorkLimit(f"this request would cost about {element_steps:.3g} element-steps of simulation and preparation, "
                    f"more than the limit of {b['max']:.3g} (HOMEWIND_MAX_WORK): {what}", field="draws")
