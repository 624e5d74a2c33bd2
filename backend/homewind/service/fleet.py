"""Fleet evaluation on dask.distributed: one task per flight, file paths shipped, results as they finish.

``homewind evaluate`` over thousands of flights is one pure, deterministic function per flight
(``core.evaluate``): :func:`evaluate_paths` runs it on a ``dask.distributed`` cluster — a
``LocalCluster`` of N worker processes (``scheduler="local"`` or ``"local:N"``) or an existing
one (``"tcp://HOST:PORT"``). Workers read the logs themselves (the tasks carry paths and load
options, or a server library's data dir and flight id, not arrays; each worker keeps the flights it
loaded), in two rounds: every flight is
screened (can it be flown, its LASSO sufficient statistics), then every flight is evaluated
with its leave-one-flight-out LASSO built on the client from the others' statistics. The
client gathers the entries as they finish (``progress(done, total)``), puts them back in input
order and pools them: the same numbers as the in-process ``service.rescue.run_evaluate``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from homewind.core import budget
from homewind.core.evaluate import (
    EVALUATE_TOO_BIG,
    Settings,
    batch_scenario,
    error_entry,
    evaluate_flight,
    library_models,
    no_flight_error,
    pool,
    screen_flight,
)
from homewind.errors import ClusterUnavailable, HomewindError, RequestError
from homewind.flight import Flight

CONNECT_TIMEOUT_S = 10.0  # [s] to reach a running scheduler: a LAN cluster answers in well under a second
LOCAL_WORKERS = 2  # "local" without a count: one worker process per core of the development machine


@dataclass(frozen=True)
class FlightSpec:
    """A flight as a worker finds it: its name, files and load options (picklable, hashable)."""

    name: str
    log: str
    anemometer: str | None = None
    mapping: str | None = None  # a preset name or the JSON text of a mapping
    clock_offset_s: float = 0.0
    airflow: str = "auto"  # service.flights.load_flight's airflow option
    utc_offset_h: float | None = None  # and its utc_offset_h


@dataclass(frozen=True)
class StoredFlightSpec:
    """A flight of a server's library as a worker finds it: the data dir, the database and the id.

    The worker reads the parsed arrays the library stored (``flights/<id>.npz``), never the original
    upload (a location-stripped flight has none): the cluster must see the data dir at this path.
    """

    name: str
    data_dir: str
    db_path: str
    flight_id: str


@functools.lru_cache(maxsize=8)
def _library(data_dir: str, db_path: str):
    from homewind.api.storage import Library

    return Library(data_dir, db_path, cache_size=0)  # read-only: never opened (no lock, no sweep)


@functools.lru_cache(maxsize=64)
def _load(spec: FlightSpec | StoredFlightSpec) -> Flight:
    """The flight of ``spec``, loaded once per worker process."""
    import numba

    from homewind.core import kernel

    # one core per worker process: the cluster spreads the flights, the kernel must not spread too;
    # compiled from the start (a worker flies many batches)
    numba.set_num_threads(1)
    kernel.compiled()
    if isinstance(spec, StoredFlightSpec):
        return _library(spec.data_dir, spec.db_path).load_flight(spec.flight_id)
    from homewind.service.flights import load_flight_files, parse_mapping_arg

    mapping = parse_mapping_arg(spec.mapping) if spec.mapping is not None else None
    return load_flight_files(spec.log, spec.anemometer, mapping=mapping, clock_offset_s=spec.clock_offset_s,
                             airflow=spec.airflow, utc_offset_h=spec.utc_offset_h)


def _screen_task(spec: FlightSpec, s: Settings):
    """(the problem that keeps the flight out or None, its LASSO statistics, its work estimate)."""
    try:
        problem, stats, work = screen_flight(_load(spec), s)
    except HomewindError as exc:  # a file that cannot be read is a flight that cannot be flown
        problem, stats, work = exc, None, 0
    return (None if problem is None else (type(problem).__name__, problem.code, str(problem),
                                          getattr(problem, "field", None))), stats, work


def _evaluate_task(spec: FlightSpec, s: Settings, model):
    from homewind.service.rescue import method_summary

    try:
        return "ok", evaluate_flight(spec.name, _load(spec), s, model, method_summary)
    except HomewindError as exc:
        return "error", (exc.code, str(exc), getattr(exc, "field", None))


class _Remote(HomewindError):
    """An error a worker reported (code, message and field as it raised them)."""

    def __init__(self, code: str, message: str, field: str | None):
        super().__init__(message)
        self.code, self.field = code, field


def client_for(scheduler: str, connect_timeout_s: float | None = None):
    """A ``distributed.Client`` for ``scheduler``: "local", "local:N" or an address ("tcp://HOST:PORT");
    ``connect_timeout_s`` [s]: how long an address may take to answer before ClusterUnavailable (None:
    CONNECT_TIMEOUT_S; the server's HOMEWIND_DASK_CONNECT_TIMEOUT_S)."""
    from distributed import Client, LocalCluster

    if scheduler == "local" or scheduler.startswith("local:"):
        _, _, count = scheduler.partition(":")
        try:
            n = int(count) if count else LOCAL_WORKERS
        except ValueError:
            raise RequestError(f"expected local or local:N, got {scheduler!r}", field="scheduler") from None
        if not 1 <= n <= 256:
            raise RequestError(f"{n} workers; give 1 to 256", field="scheduler")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        return Client(cluster)
    if "://" not in scheduler:
        raise RequestError(f"expected local, local:N or tcp://HOST:PORT, got {scheduler!r}", field="scheduler")
    if connect_timeout_s is None:
        connect_timeout_s = CONNECT_TIMEOUT_S
    try:
        return Client(scheduler, timeout=connect_timeout_s)
    except (OSError, TimeoutError) as exc:
        raise ClusterUnavailable(f"no Dask scheduler answers at {scheduler} within {connect_timeout_s:g} s "
                                 f"({type(exc).__name__}: {exc})") from None


def evaluate_paths(specs: Sequence[FlightSpec | StoredFlightSpec], request: dict, scheduler: str = "local",
                   progress: Callable[[int, int], None] | None = None, client=None,
                   connect_timeout_s: float | None = None) -> dict:
    """``run_evaluate`` over ``specs`` on a Dask cluster (module docstring); the same JSON shape and numbers.
    ``connect_timeout_s``: see :func:`client_for`."""
    from distributed import as_completed

    from homewind.service.rescue import clean, evaluate_request, evaluate_scenario

    s = evaluate_request(request)  # the batch defaults and checks exactly as run_evaluate applies them
    if not specs:
        raise RequestError("give at least one flight", field="flights")
    own = client is None
    client = client_for(scheduler, connect_timeout_s) if own else client
    try:
        screened = client.gather(client.map(_screen_task, list(specs), s=s, pure=False))
        # the whole batch against the caller's work ceiling (the API's worker), before any flight is flown
        budget.check_estimate(sum(work for _, _, work in screened), EVALUATE_TOO_BIG)
        models = library_models([st for _, st, _ in screened], s)
        futures, failures, done = {}, [], 0
        for i, (spec, (problem, _, _)) in enumerate(zip(specs, screened, strict=True)):
            if problem is not None:
                failures.append((i, _Remote(problem[1], problem[2], problem[3])))
                continue
            futures[client.submit(_evaluate_task, spec, s, models[i], pure=False)] = i
        total = len(specs)
        done = len(failures)
        if progress:
            progress(done, total)
        results: dict[int, tuple] = {}
        for fut in as_completed(list(futures)):
            results[futures[fut]] = fut.result()
            done += 1
            if progress:
                progress(done, total)
    finally:
        if own:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    per_flight, contributions, errors = [], [], dict(failures)
    for i, spec in enumerate(specs):
        if i in errors:
            per_flight.append(error_entry(spec.name, errors[i]))
            continue
        kind, value = results[i]
        if kind == "error":
            errors[i] = _Remote(*value)
            per_flight.append(error_entry(spec.name, errors[i]))
            continue
        entry, contrib = value
        per_flight.append(entry)
        contributions.append(contrib)
    if len(errors) == len(specs):
        raise no_flight_error([(specs[i].name, errors[i]) for i in sorted(errors)])
    out = {"flights": per_flight, "pooled": pool(s, contributions),
           "scenario": evaluate_scenario(batch_scenario(s), s)}
    return clean(out)
