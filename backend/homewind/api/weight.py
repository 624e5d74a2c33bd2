"""How heavy a request is before it runs: simulated elements = draws × methods × cells × loss moments.

The runner keeps one worker for light requests (:mod:`homewind.api.runner`): heavy ones (an α/β
sweep of the full grid, a loss sweep at many draws, an evaluation) take at most all workers but
one, so a pilot's rescue is answered in its usual time while a sweep runs, instead of queueing
behind it. A count of elements, not of steps: what the server can know from the request alone,
without the flight (the exact work, steps included, is charged in the worker: ``simulator.work``).
"""

from __future__ import annotations

from homewind.core.losssweep import DEFAULT_INSTANTS
from homewind.core.method_ids import METHODS
from homewind.core.sweep import ALPHA_GRID, BETA_GRID, parse_grid
from homewind.errors import HomewindError
from homewind.service.defaults import DEFAULTS

# [elements] above this a request is heavy: the dashboard's own requests stay below (a rescue at
# 100 draws × 7 methods is 700, its loss-sweep panel 60 moments × 20 draws × 7 = 8 400, ~1 s), the
# full α/β grid at the default draws is 21 × 11 × 100 = 23 100 (several seconds)
HEAVY_ELEMENTS = 20_000


def elements(kind: str, req: dict) -> int:
    """Draws × methods × cells × loss moments of a request of ``kind`` (0 when it does not parse: the
    worker then says why)."""
    try:
        draws = int(req.get("draws") or DEFAULTS["draws"])
        if kind == "sweep":
            cells = (parse_grid(req.get("alphas"), "alphas", ALPHA_GRID).size
                     * parse_grid(req.get("betas"), "betas", BETA_GRID).size)
            return draws * cells
        methods = len(req.get("methods") or METHODS)
        if kind == "loss-sweep":
            return draws * methods * int(req.get("instants") or DEFAULT_INSTANTS)
        return draws * methods
    except (HomewindError, TypeError, ValueError):
        return 0


def is_heavy(kind: str, req: dict) -> bool:
    """True when the request should stay off the worker kept for light requests."""
    return kind == "evaluate" or elements(kind, req) > HEAVY_ELEMENTS
