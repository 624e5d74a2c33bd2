"""Progress on stderr for long runs (tqdm), shown only when stderr is a terminal.

Never in a pipe, a log file or a test: there stderr stays silent except for errors, so
``homewind evaluate ... --json > out.json`` and scripts reading stderr see what they did
before. Two shapes: :func:`steps` counts known steps (logs read, flights flown);
:func:`working` shows what is being computed and the elapsed time while one long call runs
(the engine flies a loss sweep or an α/β grid as one batch, with no steps to count).
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from tqdm import tqdm

REFRESH_S = 0.5  # [s] how often an open-ended bar redraws its elapsed time


def enabled() -> bool:
    """True when stderr is an interactive terminal."""
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty and isatty())


@contextmanager
def steps(total: int, desc: str, unit: str) -> Iterator[tqdm]:
    """A bar of ``total`` ``unit``s; ``bar.update()`` after each. Filled up on a clean exit."""
    bar = tqdm(total=total, desc=desc, unit=f" {unit}", file=sys.stderr, disable=not enabled(), leave=False,
               dynamic_ncols=True)
    try:
        yield bar
        bar.update(bar.total - bar.n)  # steps that were skipped (a flight that cannot be flown) still end the bar
        bar.refresh()  # drawn full, even when the last steps came within tqdm's 0.1 s redraw interval
    finally:
        bar.close()


@contextmanager
def working(desc: str) -> Iterator[None]:
    """``desc: <elapsed>`` on stderr, redrawn every :data:`REFRESH_S` until the block ends."""
    bar = tqdm(total=None, desc=desc, bar_format="{desc}: {elapsed}", file=sys.stderr, disable=not enabled(),
               leave=False, dynamic_ncols=True)
    stop = threading.Event()

    def tick() -> None:
        while not stop.wait(REFRESH_S):
            bar.refresh()

    ticker = threading.Thread(target=tick, name="homewind-progress", daemon=True)
    if not bar.disable:
        ticker.start()
    try:
        yield
    finally:
        stop.set()
        if ticker.is_alive():
            ticker.join()
        bar.close()
