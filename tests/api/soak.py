"""A soak of a running ``homewind serve``: mixed work from many clients, a hostile request every few seconds.

Used by ``tests/api/test_soak.py`` (8 clients, 60 s) and ``bench/bench_soak.py`` (longer, with its
figures). Each client loops over weighted operations on the library (upload, rescue, α/β sweep,
loss sweep, series, list, delete of its own uploads); one more client sends a hostile request
every ``hostile_every_s`` (a row wider than its header, a request past the work ceiling, a run too
long for its step, malformed JSON, a 10 kB id, garbage bytes, an analysis past its deadline, a
client that leaves mid-analysis). Every answer is checked against the statuses that operation may
get; anything else (a 500, a dropped connection) is a failure. Afterwards :func:`verify` reads
every stored flight back.
"""

from __future__ import annotations

import random
import threading
import time
from collections import Counter
from dataclasses import dataclass, field

import httpx

from homewind.synth.mission import simulate_mission
from homewind.synth.writers import airdata_csv

RACE = {404}  # another client deleted the flight between the list and the call: expected, not a failure


@dataclass
class Tally:
    """What happened: answers per (operation, status), failures with their reason, own uploads."""

    counts: Counter = field(default_factory=Counter)
    failures: list[str] = field(default_factory=list)
    uploaded: dict[str, int] = field(default_factory=dict)  # id -> samples, of flights not deleted
    latency: dict[str, list[float]] = field(default_factory=dict)  # op -> [s] of its 200s
    lock: threading.Lock = field(default_factory=threading.Lock)

    def record(self, op: str, status: int | str, ok: bool, detail: str = "", seconds: float | None = None) -> None:
        with self.lock:
            self.counts[(op, status)] += 1
            if seconds is not None and status in (200, 201, 204):
                self.latency.setdefault(op, []).append(seconds)
            if not ok:
                self.failures.append(f"{op}: {status} {detail[:300]}")


def make_logs(n: int, seed: int) -> list[bytes]:
    """``n`` distinct small flight logs (Airdata CSV of the synthetic ``calm`` mission, seeds seed..)."""
    return [airdata_csv(simulate_mission("calm", seed + i)) for i in range(n)]


def hostile_requests(log: bytes, seed: int) -> list[tuple[str, callable, set[int]]]:
    """(name, call(client) -> status or "disconnected", statuses allowed); ``log`` a valid flight log."""
    header, first, rest = log.split(b"\n", 2)
    wide = header + b"\n" + first + b",9" * 1_000_000 + b"\n" + rest  # 1 M cells more than the header
    garbage = random.Random(seed).randbytes(20_000)

    def upload(body: bytes, name: str):
        return lambda c: c.post("/api/flights", files={"log": (name, body)}).status_code

    def first_id(c: httpx.Client) -> str:
        rows = c.get("/api/flights").json()["flights"]
        return rows[0]["id"] if rows else "none"

    def post(path_of, body: dict):
        return lambda c: c.post(path_of(c), json=body).status_code

    def leave(c: httpx.Client):
        try:
            c.post(f"/api/flights/{first_id(c)}/loss-sweep", json={"instants": 100, "draws": 400}, timeout=0.5)
        except httpx.TimeoutException:
            return "disconnected"
        return "answered"

    return [
        ("row wider than its header", upload(wide, "wide.csv"), {400, 504}),
        ("work past the ceiling", post(lambda c: f"/api/flights/{first_id(c)}/rescue",
                                       {"draws": 10000, "overrides": {"dt_s": 0.01}}), {422, 404}),
        ("run too long for its step", post(lambda c: f"/api/flights/{first_id(c)}/rescue",
                                           {"overrides": {"dt_s": 0.01, "t_max_s": 86400}}), {422, 404}),
        ("malformed JSON", lambda c: c.post(f"/api/flights/{first_id(c)}/rescue", content=b"{draws: ",
                                            headers={"Content-Type": "application/json"}).status_code, {422, 404}),
        ("10 kB id", lambda c: c.get("/api/flights/" + "x" * 10_000).status_code, {404}),
        ("garbage bytes", upload(garbage, "noise.csv"), {400}),
        ("analysis past its deadline", post(lambda c: f"/api/flights/{first_id(c)}/loss-sweep",
                                            {"instants": 100, "draws": 400}), {504, 200, 404}),
        ("client that leaves", leave, {"disconnected", "answered"}),
    ]


def soak(url: str, *, clients: int = 8, duration_s: float = 60.0, hostile_every_s: float = 3.0,
         seed: int = 0) -> Tally:
    """Drive the server at ``url`` for ``duration_s`` [s]; returns the tally (see the module docstring)."""
    tally = Tally()
    logs = make_logs(clients, seed)
    end = time.monotonic() + duration_s

    def flight_ids(c: httpx.Client) -> list[str]:
        got = c.get("/api/flights")
        tally.record("list", got.status_code, got.status_code == 200, got.text)
        return [r["id"] for r in got.json()["flights"]] if got.status_code == 200 else []

    def one(c: httpx.Client, rng: random.Random, me: int, mine: list[str]) -> None:
        op = rng.choices(["upload", "rescue", "sweep", "loss-sweep", "series", "delete"], [2, 6, 1, 1, 3, 1])[0]
        t0 = time.perf_counter()
        if op == "upload":
            got = c.post("/api/flights", files={"log": (f"soak-{me}.csv", logs[me])})
            ok = got.status_code in (200, 201)  # 200: the same file is already stored (the duplicate rule)
            tally.record(op, got.status_code, ok, got.text, time.perf_counter() - t0)
            if ok and got.status_code == 201:
                row = got.json()["flight"]
                mine.append(row["id"])
                with tally.lock:
                    tally.uploaded[row["id"]] = row["samples"]
            return
        if op == "delete":
            if not mine:
                return
            fid = mine.pop()
            with tally.lock:
                tally.uploaded.pop(fid, None)
            got = c.delete(f"/api/flights/{fid}")
            tally.record(op, got.status_code, got.status_code == 204, got.text, time.perf_counter() - t0)
            return
        ids = flight_ids(c)
        if not ids:
            return
        fid = rng.choice(ids)
        t0 = time.perf_counter()
        if op == "series":
            got = c.get(f"/api/flights/{fid}/series", params={"max_points": rng.choice([500, 3000])})
        elif op == "rescue":
            got = c.post(f"/api/flights/{fid}/rescue", json={"draws": 20, "seed": rng.randrange(1000)})
        elif op == "sweep":
            got = c.post(f"/api/flights/{fid}/sweep", json={"preset": "paper", "draws": 2, "alphas": "0:1:0.25",
                                                          "betas": "0:0.5:0.25", "seed": rng.randrange(1000)})
        else:
            got = c.post(f"/api/flights/{fid}/loss-sweep", json={"instants": 6, "draws": 4,
                                                               "seed": rng.randrange(1000)})
        # 422: a flight that cannot be flown that way (e.g. never leaves home) says so; never a 5xx
        tally.record(op, got.status_code, got.status_code in {200, 422} | RACE, got.text, time.perf_counter() - t0)

    def client(me: int) -> None:
        rng = random.Random(seed * 1000 + me)
        mine: list[str] = []
        with httpx.Client(base_url=url, timeout=120) as c:
            while time.monotonic() < end:
                try:
                    one(c, rng, me, mine)
                except httpx.HTTPError as exc:
                    tally.record("transport", type(exc).__name__, False, str(exc))

    def hostile() -> None:
        attacks = hostile_requests(logs[0], seed)
        i = 0
        with httpx.Client(base_url=url, timeout=120) as c:
            while time.monotonic() < end:
                name, send, allowed = attacks[i % len(attacks)]
                i += 1
                try:
                    status = send(c)
                    tally.record(f"hostile: {name}", status, status in allowed)
                except httpx.HTTPError as exc:
                    tally.record(f"hostile: {name}", type(exc).__name__, False, str(exc))
                time.sleep(hostile_every_s)

    threads = [threading.Thread(target=client, args=(i,)) for i in range(clients)]
    threads.append(threading.Thread(target=hostile))
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return tally


def verify(url: str, tally: Tally) -> list[str]:
    """Problems after a soak (empty = none): health, and every stored flight read back whole."""
    problems = []
    with httpx.Client(base_url=url, timeout=120) as c:
        if c.get("/api/health").status_code != 200:
            problems.append("health does not answer 200")
        rows = {r["id"]: r for r in c.get("/api/flights").json()["flights"]}
        for fid, samples in tally.uploaded.items():
            if fid not in rows:
                problems.append(f"flight {fid} got its 201 and was never deleted, but is gone")
            elif rows[fid]["samples"] != samples:
                problems.append(f"flight {fid}: {rows[fid]['samples']} samples, the upload said {samples}")
        for fid in rows:
            got = c.get(f"/api/flights/{fid}/series", params={"max_points": 100})
            if got.status_code != 200:
                problems.append(f"flight {fid}: series answers {got.status_code}")
    return problems
