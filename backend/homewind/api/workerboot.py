"""Imported once by the forkserver that forks the analysis workers (:mod:`homewind.api.workers`).

Everything a worker needs is imported here, and the compiled kernels are loaded by a tiny rescue on
a synthetic flight, and the time-zone finder the uploads use (api/localtime.py) is loaded, so each forked worker starts
with a warm engine: without this a new worker spent
~2 s importing and ~1 s loading numba's cached machine code before its first answer, after every
replacement. The warm-up uses few elements, below the simulator's threshold for the parallel kernel,
so no thread pool exists in the forkserver when it forks.
"""

from __future__ import annotations

import logging

import homewind.api.routers.analyses  # noqa: F401  (the task functions the workers run)
import homewind.api.routers.exports  # noqa: F401
import homewind.api.routers.flights  # noqa: F401
import homewind.api.routers.replay  # noqa: F401
import homewind.api.routers.report  # noqa: F401
from homewind.api.storage import Library  # noqa: F401


def _warm() -> None:
    from homewind.core import kernel
    from homewind.service.rescue import run_rescue
    from homewind.synth.mission import simulate_mission

    kernel.compiled()  # a server compiles: its workers must not interpret even their first small batch
    from homewind.api.localtime import timezone_of

    timezone_of({"lat": 45.0, "lon": 7.6})  # the zone finder's polygons, loaded once for every worker

    flight = simulate_mission("calm", 0).flight
    run_rescue(flight, {"preset": "physical", "draws": 1})


try:
    _warm()
except Exception:  # a failed warm-up costs the first call its compile time, nothing else
    logging.getLogger("homewind.api").exception("warming the analysis workers failed")
