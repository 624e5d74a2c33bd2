"""Shared fixtures.

``realdata`` is ``../shared/realdata`` beside the repository (read-only third-party
logs, never copied into the project). Tests that need it skip only when that
folder is truly absent, and say so.
"""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
REALDATA = REPO.parent / "shared" / "realdata"
SAMPLES = REPO / "samples"
TEST_DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def realdata() -> Path:
    """Path of ``../shared/realdata``; skips the test when the folder is absent."""
    if not REALDATA.is_dir():
        pytest.skip(f"../shared/realdata is absent (looked for {REALDATA}); real-log test not run")
    return REALDATA


@pytest.fixture(scope="session")
def test_data() -> Path:
    """Team-made small fixtures in tests/data."""
    return TEST_DATA

# Max dead-reckoning drift against GNSS on the real logs [m]: issue 2's acceptance limits. The
# published figures (SOURCES.md) are 4.8 m (Mini 2) and 3.2 m (Phantom 4 Pro); the Mini 2's was
# measured with a spherical Earth (R = 6371 km), and with the WGS-84 radii of core/geo.py the same
# data and the same left Riemann sum give a few tenths of a metre more, hence the 6 m limit.
MINI2_DRIFT_MAX_M = 6.0
P4P_DRIFT_MAX_M = 4.0
P4P_DRIFT_PUBLISHED_M = 3.2  # the P4P meets the published figure itself


def run_async(coro):
    """``asyncio.run(coro)`` on a thread of its own: Playwright's sync API (tests/e2e) leaves an event loop
    running on the main thread, where ``asyncio.run`` refuses to start another."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as ex:
        return ex.submit(asyncio.run, coro).result()
