"""Analysis worker processes (api/workers.py): deadline, departed client, dead worker, memory, errors.

The pool is tested directly with small task functions of this module (a worker imports them by
reference, as it does the routers' tasks), and then through a real ``homewind serve``: a request
past its deadline gets a 504 and the server's CPU goes idle, a client that leaves stops its work,
a worker killed mid-call gives a 500 that says so, and the next request is served.
"""

from __future__ import annotations

import os
import signal
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest

from homewind.api.workers import GRACE_S, LibrarySpec, PastDeadline, WorkerDied, WorkerPool
from homewind.errors import ParseError
from tests.api.procs import cpu_s, descendants
from tests.conftest import run_async

# [s] of CPU the server's processes may use over IDLE_WINDOW_S once idle (event loop, health): a
# busy core would use the whole window
IDLE_CPU_S = 0.3
IDLE_WINDOW_S = 1.0
SETTLE_S = 2.0  # [s] the acceptance's "idle again within 2 s of the answer"
HEAVY_LOSS_SWEEP = {"instants": 100, "draws": 500}  # ~10 s of kernel on the survey sample


def pid_task(library) -> int:
    return os.getpid()


def spin_task(library) -> None:
    while True:  # work that never looks at the deadline (a parser, a fit)
        pass


def parse_error_task(library) -> None:
    raise ParseError("flight.csv", "not a number", line=7, column="speed(mph)")


def exit_task(library) -> None:
    os._exit(3)


@pytest.fixture
def pool(tmp_path: Path):
    """Factory: ``pool(size=1, max_rss_bytes=0)`` -> a WorkerPool, shut down after the test."""
    made: list[WorkerPool] = []

    def make(size: int = 1, max_rss_bytes: int = 0) -> WorkerPool:
        made.append(WorkerPool(size, LibrarySpec(tmp_path, tmp_path / "library.sqlite3", 0), max_rss_bytes))
        return made[-1]

    yield make
    for p in made:
        p.shutdown()


def call(p: WorkerPool, fn, timeout_s: float = 30.0):
    return run_async(p.call(fn, (), deadline=time.monotonic() + timeout_s, max_element_steps=None))


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1].split()[0] != "Z"
    except OSError:  # gone (FileNotFoundError, or ESRCH while reading)
        return False


def wait_dead(pid: int, within_s: float) -> bool:
    end = time.monotonic() + within_s
    while time.monotonic() < end:
        if not alive(pid):
            return True
        time.sleep(0.05)
    return not alive(pid)


def test_a_worker_that_ignores_the_deadline_is_killed_and_replaced(pool):
    p = pool()
    first = call(p, pid_task)
    with pytest.raises(PastDeadline):
        call(p, spin_task, timeout_s=0.5)
    assert wait_dead(first, GRACE_S + 5.0), "the spinning worker is still alive"
    second = call(p, pid_task)
    assert second != first and p.replaced == 1


def test_errors_cross_with_their_attributes_and_the_worker_stays(pool):
    p = pool()
    first = call(p, pid_task)
    with pytest.raises(ParseError) as info:
        call(p, parse_error_task)
    assert (info.value.file, info.value.line, info.value.column) == ("flight.csv", 7, "speed(mph)")
    assert info.value.to_dict()["line"] == 7
    assert call(p, pid_task) == first  # an error is an answer, not a reason to replace the worker


def test_a_worker_that_dies_mid_call_is_named_and_replaced(pool):
    p = pool()
    first = call(p, pid_task)
    with pytest.raises(WorkerDied) as info:
        call(p, exit_task)
    assert "exited with code 3" in info.value.reason
    assert call(p, pid_task) != first


def test_a_worker_above_its_memory_ceiling_is_retired_after_the_call(pool):
    p = pool(max_rss_bytes=1)  # every worker is above one byte: each call gets a fresh one
    pids = [call(p, pid_task) for _ in range(3)]
    assert len(set(pids)) == 3 and p.replaced == 3
    assert all(wait_dead(pid, 5.0) for pid in pids)


def test_a_worker_killed_while_idle_is_replaced_before_the_next_call(pool):
    p = pool()
    first = call(p, pid_task)
    os.kill(first, signal.SIGKILL)
    assert wait_dead(first, 5.0)
    assert call(p, pid_task) != first  # no request fails on a worker that was already dead

# -- through a real server ---------------------------------------------------------------------------
def idle_cpu(server_pid: int) -> float:
    """CPU [s] the server and its processes use over IDLE_WINDOW_S, SETTLE_S after now."""
    time.sleep(SETTLE_S)
    pids = [server_pid, *descendants(server_pid)]
    before = cpu_s(pids)
    time.sleep(IDLE_WINDOW_S)
    return cpu_s(pids) - before


def survey_id(url: str) -> str:
    rows = httpx.get(url + "/api/flights").json()["flights"]
    return next(r["id"] for r in rows if r["name"] == "survey")


def test_past_the_deadline_a_504_an_idle_cpu_and_others_served(serve, sample_library):
    s = serve(env={"HOMEWIND_ANALYSIS_TIMEOUT_S": "3"}, samples=True, library=sample_library)
    fid = survey_id(s.url)
    small = {"preset": "paper", "draws": 1}
    assert httpx.post(f"{s.url}/api/flights/{fid}/rescue", json=small, timeout=30).status_code == 200
    with ThreadPoolExecutor(1) as ex:
        heavy = ex.submit(httpx.post, f"{s.url}/api/flights/{fid}/loss-sweep", json=HEAVY_LOSS_SWEEP, timeout=60)
        time.sleep(0.5)
        other = httpx.post(f"{s.url}/api/flights/{fid}/rescue", json={**small, "seed": 7}, timeout=30)
        assert other.status_code == 200  # the second worker served it while the first was busy
        assert heavy.result().status_code == 504
        assert heavy.result().json()["error"]["code"] == "analysis_timeout"
    assert idle_cpu(s.proc.pid) < IDLE_CPU_S


def test_a_client_that_leaves_stops_its_work(serve, sample_library):
    s = serve(samples=True, library=sample_library)
    fid = survey_id(s.url)
    with pytest.raises(httpx.ReadTimeout):
        httpx.post(f"{s.url}/api/flights/{fid}/loss-sweep", json=HEAVY_LOSS_SWEEP, timeout=1.0)
    assert idle_cpu(s.proc.pid) < IDLE_CPU_S
    again = httpx.post(f"{s.url}/api/flights/{fid}/rescue", json={"preset": "paper", "draws": 1}, timeout=30)
    assert again.status_code == 200


def test_a_worker_killed_mid_request_gives_a_500_that_says_so(serve, sample_library):
    s = serve(samples=True, library=sample_library)
    fid = survey_id(s.url)
    with ThreadPoolExecutor(1) as ex:
        heavy = ex.submit(httpx.post, f"{s.url}/api/flights/{fid}/loss-sweep", json=HEAVY_LOSS_SWEEP, timeout=60)
        time.sleep(1.5)
        pids = descendants(s.proc.pid)
        before = {pid: cpu_s([pid]) for pid in pids}
        time.sleep(0.5)
        busy = [pid for pid in pids if cpu_s([pid]) - before[pid] > 0.2]  # the worker computing it
        assert busy, f"no busy worker among {pids}"
        for pid in busy:
            os.kill(pid, signal.SIGKILL)
        answer = heavy.result()
    body = answer.json()["error"]
    assert answer.status_code == 500 and body["code"] == "worker_died"
    assert "SIGKILL" in body["message"] and "replaced" in body["message"]
    again = httpx.post(f"{s.url}/api/flights/{fid}/rescue", json={"preset": "paper", "draws": 1}, timeout=30)
    assert again.status_code == 200
    assert httpx.get(s.url + "/api/health").status_code == 200


# [s] an interpreter whose app never shut down must still exit: the pool's exit hook stops the workers
# (an idle one gets 2 s to leave, WorkerPool.retire); far below the forever it hung before
EXIT_BOUND_S = 30.0

SCRIPT_WITHOUT_SHUTDOWN = """
import sys, tempfile
from pathlib import Path
from fastapi.testclient import TestClient
from homewind.api.app import create_app
from homewind.api.settings import Settings

if __name__ == "__main__":
    client = TestClient(create_app(Settings(data_dir=Path(tempfile.mkdtemp()), load_samples=True)))
    client.__enter__()   # the lifespan starts (workers) and is never left
    fid = client.get("/api/flights").json()["flights"][0]["id"]
    r = client.post(f"/api/flights/{fid}/rescue", json={"preset": "paper", "draws": 1})
    print(r.status_code, flush=True)
"""


def test_an_app_left_running_does_not_keep_the_interpreter_alive(tmp_path):
    """The suite's collection once hung forever: an in-process app entered its lifespan at import and
    never left it, and multiprocessing's exit joined its worker processes, which waited on their pipes."""
    import subprocess
    import sys

    script = tmp_path / "leave_running.py"
    script.write_text(SCRIPT_WITHOUT_SHUTDOWN)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "backend")}
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env,
                          timeout=EXIT_BOUND_S + 60)
    assert done.returncode == 0 and done.stdout.strip() == "200", done.stderr[-2000:]
    assert time.monotonic() - t0 < EXIT_BOUND_S
