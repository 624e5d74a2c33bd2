"""The flight library: SQLite rows + content-addressed originals + parsed-array cache on disk.

Layout under the data dir::

    library.sqlite3        one row per flight (WAL mode)
    uploads/<sha256>       original uploads, named by content (never by a client path)
    flights/<id>.npz       the parsed Flight arrays (float64 / bool), loaded back without parsing
                           (the scalar fields live in the row's ``meta`` JSON; keys added later, such
                           as ``aircraft`` or ``attitude_columns``, read as None / empty from older
                           rows, and arrays added later, such as ``pitch``/``roll`` and
                           ``dji_wind_north``/``dji_wind_east``, are simply absent from older
                           files and read back as None, so no library is invalidated)
    tmp/                   files being written; emptied on every start
    homewind.lock          the owner's exclusive OS lock and pid (api/datalock.py)

Crash safety: every file is written to ``tmp/`` first, fsynced, renamed into place
(``os.replace`` is atomic on POSIX) and the directory fsynced; only then is the row
inserted, in one transaction. A crash at any point therefore leaves either no row
(and orphan files, which :meth:`Library.open` sweeps) or a complete flight. Deleting
removes the row first, then the files. One process owns a data dir (the service), and
a second one is refused at open (an OS file lock); inside it, writes are serialised by a lock and every thread gets its own connection.
The owner's analysis worker processes (api/workers.py) read the same database and files through a
Library they never open: no lock, no sweep, no write.
"""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import sqlite3
import threading
from collections import OrderedDict
from dataclasses import asdict
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from homewind.api import datalock
from homewind.api.echo import echo
from homewind.api.localtime import local_start, place_and_time
from homewind.errors import NotFound
from homewind.flight import FLOAT_FIELDS, OPTIONAL_FLOAT_FIELDS, AirflowMeta, Flight
from homewind.service.bundle import PARSER_VERSION  # one definition: bundles made by the CLI carry it too

# Flight ids are secrets.token_hex(6), 12 characters; anything longer than this is no id of ours.
MAX_ID_CHARS = 64
_ARRAY_FIELDS = FLOAT_FIELDS + OPTIONAL_FLOAT_FIELDS + ("gnss_valid", "airflow_valid")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS flights (
    id TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    created TEXT NOT NULL,
    dialect TEXT NOT NULL,
    samples INTEGER NOT NULL,
    duration_s REAL NOT NULL,
    has_airflow INTEGER NOT NULL,
    has_gnss INTEGER NOT NULL,
    size_bytes INTEGER NOT NULL,
    sha256_log TEXT NOT NULL,
    sha256_anemometer TEXT,
    parser_version TEXT NOT NULL,
    location_stripped INTEGER NOT NULL,
    sample INTEGER NOT NULL,
    originals_kept INTEGER NOT NULL,
    load_params TEXT NOT NULL,
    meta TEXT NOT NULL,
    summary TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE INDEX IF NOT EXISTS flights_sha256_log ON flights (sha256_log);
"""

# Load options that do not change what is read: labels, and the anemometer options of a flight
# without an anemometer. Two uploads are the same flight when their inputs have the same sha256
# and the options left after these are equal (see Library.find_duplicate).
_LABEL_PARAMS = ("log_name", "anemometer_name", "sample")
_ANEMOMETER_DEFAULTS = {"clock_offset_s": 0.0, "orientuv": "std"}


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _flight_meta(flight: Flight, place: dict | None = None) -> dict:
    """The non-array fields of a Flight as JSON-ready values; ``place``: its :func:`place_and_time`
    when the caller has it (an upload's worker computes it), else it is computed here."""
    return {
        "dialect": flight.dialect,
        "source": flight.source,
        "warnings": list(flight.warnings),
        "start_utc": flight.start_utc.isoformat() if flight.start_utc is not None else None,
        "airflow_meta": asdict(flight.airflow_meta) if flight.airflow_meta is not None else None,
        "aircraft": flight.aircraft,
        "attitude_columns": list(flight.attitude_columns),
        "record_version": flight.record_version,
        **(place if place is not None else place_and_time(flight)),  # home point and time zone (api/localtime.py)
    }


def input_shas(inputs: dict[str, bytes]) -> dict[str, str]:
    """Role -> sha256 (hex) of each input file: what identifies an upload's bytes."""
    return {role: hashlib.sha256(data).hexdigest() for role, data in inputs.items()}


def reading_key(load_params: dict, has_anemometer: bool, location_stripped: bool) -> str:
    """What makes two uploads of the same bytes the same flight: the options that change the reading.

    Labels are left out, and so are the anemometer options of a flight without one; an anemometer
    option at its default counts as absent (a sample loaded without options equals an upload of the
    same file with the form's defaults). ``strip_location`` changes what is stored, so it counts.
    """
    opts = {k: v for k, v in load_params.items() if k not in _LABEL_PARAMS and v is not None}
    if opts.get("airflow") == "auto":  # the default airflow option counts as absent
        opts.pop("airflow")
    for key, default in _ANEMOMETER_DEFAULTS.items():
        if not has_anemometer or opts.get(key) == default:
            opts.pop(key, None)
    if not has_anemometer:
        for key in [k for k in opts if k.startswith("anemometer_")]:
            opts.pop(key)
    return json.dumps({"options": opts, "location_stripped": bool(location_stripped)}, sort_keys=True)


class Library:
    """A flight library in ``data_dir`` (see the module docstring for the layout)."""

    def __init__(self, data_dir: Path, db_path: Path | None = None, cache_size: int = 32):
        self.data_dir = Path(data_dir)
        self.db_path = Path(db_path) if db_path is not None else self.data_dir / "library.sqlite3"
        self.uploads_dir = self.data_dir / "uploads"
        self.flights_dir = self.data_dir / "flights"
        self.tmp_dir = self.data_dir / "tmp"
        self._local = threading.local()
        self._connections: list[sqlite3.Connection] = []
        self._conn_lock = threading.Lock()
        self._write_lock = threading.Lock()
        self._cache: OrderedDict[str, Flight] = OrderedDict()
        self._cache_size = cache_size
        self._cache_lock = threading.Lock()
        self._locked = False  # holds the data dir's lock (open() .. close())

    @property
    def cache_size(self) -> int:
        """Parsed flights kept in memory (per process: each analysis worker has its own)."""
        return self._cache_size

    # -- lifecycle -------------------------------------------------------------------
    def open(self) -> Library:
        """Take the data dir's lock, create the folders and tables, then sweep what a crash left behind.

        The sweep deletes files no row refers to, which is only safe when no other process writes
        here: :mod:`homewind.api.datalock` refuses a second owner (``DataDirInUse``) first.
        """
        if not self._locked:
            datalock.acquire(self.data_dir)
            self._locked = True
        for d in (self.data_dir, self.uploads_dir, self.flights_dir, self.tmp_dir):
            d.mkdir(parents=True, exist_ok=True)
        self.db_path.parent.mkdir(parents=True, exist_ok=True)
        self._conn().executescript(_SCHEMA)
        self.sweep()
        self._migrate_place_and_time()
        return self

    def _migrate_place_and_time(self) -> None:
        """Rows written before issue 12 have no ``home``/``timezone`` in their meta: add them once.

        Their arrays are read back from the cache (lat/lon are there unless the location was
        stripped); a row whose arrays cannot be read keeps its meta (``verify`` reports it).
        """
        with self._write_lock:
            conn = self._conn()
            old = [r for r in conn.execute("SELECT * FROM flights") if "home" not in json.loads(r["meta"])]
            for r in old:
                meta = json.loads(r["meta"])
                try:
                    meta.update(place_and_time(self._read_arrays(r)))
                except Exception:  # noqa: BLE001 - a damaged cache is a finding for verify(), not a crash here
                    meta.update({"home": None, "timezone": None})
                conn.execute("UPDATE flights SET meta = ? WHERE id = ?", (json.dumps(meta), r["id"]))

    def close(self) -> None:
        """Close every connection opened by any thread."""
        with self._conn_lock:
            for conn in self._connections:
                conn.close()
            self._connections.clear()
        self._local = threading.local()
        if self._locked:
            self._locked = False
            datalock.release(self.data_dir)

    def _conn(self) -> sqlite3.Connection:
        conn = getattr(self._local, "conn", None)
        if conn is None:
            # check_same_thread=False only so close() may run on another thread;
            # each thread still uses its own connection.
            conn = sqlite3.connect(self.db_path, timeout=30.0, check_same_thread=False, isolation_level=None)
            conn.row_factory = sqlite3.Row
            conn.execute("PRAGMA journal_mode=WAL")
            conn.execute("PRAGMA synchronous=FULL")  # durability over speed: a 201 means on disk
            conn.execute("PRAGMA foreign_keys=ON")
            self._local.conn = conn
            with self._conn_lock:
                self._connections.append(conn)
        return conn

    def sweep(self) -> list[str]:
        """Delete temp files and files no row refers to; returns the names removed."""
        removed = []
        with self._write_lock:
            for p in self.tmp_dir.iterdir():
                p.unlink(missing_ok=True)
                removed.append(f"tmp/{p.name}")
            rows = self._conn().execute("SELECT id, sha256_log, sha256_anemometer, originals_kept FROM flights")
            ids, shas = set(), set()
            for r in rows:
                ids.add(r["id"])
                if r["originals_kept"]:
                    shas.update(s for s in (r["sha256_log"], r["sha256_anemometer"]) if s)
            for p in self.flights_dir.iterdir():
                if p.suffix != ".npz" or p.stem not in ids:
                    p.unlink(missing_ok=True)
                    removed.append(f"flights/{p.name}")
            for p in self.uploads_dir.iterdir():
                if p.name not in shas:
                    p.unlink(missing_ok=True)
                    removed.append(f"uploads/{p.name}")
        return removed

    def verify(self) -> list[str]:
        """Problems found (empty list = consistent): rows whose files are missing or unreadable."""
        problems = []
        for r in self._conn().execute("SELECT * FROM flights"):
            npz = self.flights_dir / f"{r['id']}.npz"
            if not npz.is_file():
                problems.append(f"flight {r['id']}: arrays file missing")
                continue
            try:
                flight = self._read_arrays(r)
            except Exception as exc:  # a damaged cache is a finding, not a crash
                problems.append(f"flight {r['id']}: arrays unreadable ({exc})")
                continue
            if flight.samples != r["samples"]:
                problems.append(f"flight {r['id']}: {flight.samples} samples, row says {r['samples']}")
            if r["originals_kept"]:
                for sha in (r["sha256_log"], r["sha256_anemometer"]):
                    if sha and not (self.uploads_dir / sha).is_file():
                        problems.append(f"flight {r['id']}: original {sha} missing")
        return problems

    # -- writing ---------------------------------------------------------------------
    def _atomic_write(self, dest: Path, write) -> None:
        tmp = self.tmp_dir / f"{secrets.token_hex(8)}.part"
        try:
            with open(tmp, "wb") as fh:
                write(fh)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, dest)
        finally:
            tmp.unlink(missing_ok=True)
        _fsync_dir(dest.parent)

    def add_flight(
        self,
        flight: Flight,
        *,
        name: str,
        inputs: dict[str, bytes],
        summary: dict,
        load_params: dict,
        keep_originals: bool = True,
        location_stripped: bool = False,
        sample: bool = False,
        place: dict | None = None,
        shas: dict[str, str] | None = None,
    ) -> dict:
        """Store one flight atomically and return its row.

        ``inputs`` maps "log" (required) and "anemometer" (optional) to the uploaded bytes;
        their sha256 are recorded always, the bytes only when ``keep_originals``. ``place``: the
        flight's :func:`~homewind.api.localtime.place_and_time`, when the caller computed it; ``shas``:
        :func:`input_shas` of the inputs, when the caller has them (an upload hashes its files once).
        """
        shas = input_shas(inputs) if shas is None else shas
        flight_id = secrets.token_hex(6)
        if keep_originals:
            for role, data in inputs.items():
                dest = self.uploads_dir / shas[role]
                if not dest.is_file():  # content addressed: identical bytes are stored once
                    self._atomic_write(dest, lambda fh, d=data: fh.write(d))
        arrays = {k: getattr(flight, k) for k in _ARRAY_FIELDS if getattr(flight, k) is not None}
        self._atomic_write(self.flights_dir / f"{flight_id}.npz", lambda fh: np.savez(fh, **arrays))
        row = (
            flight_id,
            name,
            datetime.now(UTC).isoformat(timespec="seconds").replace("+00:00", "Z"),
            flight.dialect,
            flight.samples,
            flight.duration_s,
            int(flight.has_airflow),
            int(flight.has_gnss),
            sum(len(d) for d in inputs.values()),
            shas["log"],
            shas.get("anemometer"),
            PARSER_VERSION,
            int(location_stripped),
            int(sample),
            int(keep_originals),
            json.dumps(load_params),
            json.dumps(_flight_meta(flight, place)),
            json.dumps(summary),
        )
        with self._write_lock:
            conn = self._conn()
            conn.execute("BEGIN IMMEDIATE")
            try:
                conn.execute(f"INSERT INTO flights VALUES ({','.join('?' * len(row))})", row)
                conn.execute("COMMIT")
            except BaseException:
                conn.execute("ROLLBACK")
                raise
        return self.get_row(flight_id)

    def delete_flight(self, flight_id: str) -> None:
        """Remove a flight: the row first (one transaction), then files nobody else refers to."""
        with self._write_lock:
            conn = self._conn()
            r = self._fetch(flight_id)
            conn.execute("BEGIN IMMEDIATE")
            conn.execute("DELETE FROM flights WHERE id = ?", (flight_id,))
            conn.execute("COMMIT")
            with self._cache_lock:
                self._cache.pop(flight_id, None)
            (self.flights_dir / f"{flight_id}.npz").unlink(missing_ok=True)
            for sha in (r["sha256_log"], r["sha256_anemometer"]):
                if not sha:
                    continue
                still = conn.execute(
                    "SELECT 1 FROM flights WHERE originals_kept = 1 AND (sha256_log = ? OR sha256_anemometer = ?)",
                    (sha, sha),
                ).fetchone()
                if still is None:
                    (self.uploads_dir / sha).unlink(missing_ok=True)

    def set_meta(self, key: str, value: str) -> None:
        """Store a library-wide setting (e.g. that the samples were loaded once)."""
        with self._write_lock:
            self._conn().execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    def get_meta(self, key: str) -> str | None:
        """A library-wide setting, or None."""
        r = self._conn().execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return r["value"] if r else None

    # -- reading ---------------------------------------------------------------------
    def _fetch(self, flight_id: str) -> sqlite3.Row:
        # ids are 12 hex digits: an absurdly long one is not looked up (nor echoed whole, api.errors.echo)
        r = None
        if len(flight_id) <= MAX_ID_CHARS:
            r = self._conn().execute("SELECT * FROM flights WHERE id = ?", (flight_id,)).fetchone()
        if r is None:
            raise NotFound(f"no flight with id {echo(flight_id)}")
        return r

    @staticmethod
    def _row_dict(r: sqlite3.Row) -> dict:
        sha = {"log": r["sha256_log"]}
        if r["sha256_anemometer"]:
            sha["anemometer"] = r["sha256_anemometer"]
        meta = json.loads(r["meta"])
        summary = json.loads(r["summary"])
        facts = summary.get("flight") or {}
        start = meta.get("start_utc")
        timezone = meta.get("timezone")
        return {
            "id": r["id"],
            "name": r["name"],
            "created": r["created"],
            "dialect": r["dialect"],
            "samples": r["samples"],
            "duration_s": round(r["duration_s"], 3),  # [s] t[-1] − t[0] carries float noise; logs tick in ms
            "has_airflow": bool(r["has_airflow"]),
            "has_gnss": bool(r["has_gnss"]),
            "size_bytes": r["size_bytes"],
            "sha256": sha,
            "parser_version": r["parser_version"],
            "location_stripped": bool(r["location_stripped"]),
            "sample": bool(r["sample"]),
            # what the library lists (issue 12): when and where, the aircraft, how far
            "start_utc": start,
            "timezone": timezone,
            "local_start": local_start(start, timezone),
            "aircraft": meta.get("aircraft"),
            "airflow_source": facts.get("airflow_source"),
            "max_distance_m": (summary.get("forward") or {}).get("max_distance_m"),
            "home": meta.get("home"),
        }

    @staticmethod
    def upload_key(shas: dict[str, str], load_params: dict, location_stripped: bool) -> str:
        """What two uploads share when they are the same flight (:meth:`find_duplicate`'s rule), as one string;
        ``shas``: :func:`input_shas` of the inputs."""
        return json.dumps([dict(sorted(shas.items())), reading_key(load_params, "anemometer" in shas, location_stripped)])

    def find_duplicate(self, shas: dict[str, str], load_params: dict, location_stripped: bool,
                       prefer: str | None = None) -> dict | None:
        """The row of a flight stored from the same inputs (``shas``: :func:`input_shas`) read the same way, or None:
        the oldest such flight, or the one with id ``prefer`` when it is one of them (a replay's own flight).

        "Read the same way" is :func:`reading_key`: a re-read of the same file with another column
        mapping or convention is a different flight, a second upload with another name is not.
        """
        if "log" not in shas:
            return None
        key = reading_key(load_params, "anemometer" in shas, location_stripped)
        rows = self._conn().execute("SELECT * FROM flights WHERE sha256_log = ? ORDER BY created, rowid",
                                    (shas["log"],))
        found = None
        for r in rows:
            if r["sha256_anemometer"] != shas.get("anemometer"):
                continue
            stored = json.loads(r["load_params"])
            if reading_key(stored, bool(r["sha256_anemometer"]), bool(r["location_stripped"])) == key:
                if prefer is None or r["id"] == prefer:
                    return self._row_dict(r)
                found = found or r
        return None if found is None else self._row_dict(found)

    def count(self) -> int:
        """Number of flights."""
        return int(self._conn().execute("SELECT COUNT(*) FROM flights").fetchone()[0])

    def list_rows(self) -> list[dict]:
        """Every flight row, oldest first."""
        rows = self._conn().execute("SELECT * FROM flights ORDER BY created, rowid")
        return [self._row_dict(r) for r in rows]

    def get_row(self, flight_id: str) -> dict:
        """The row of one flight (NotFound when absent)."""
        return self._row_dict(self._fetch(flight_id))

    def get_summary(self, flight_id: str) -> dict:
        """``analyze_summary`` of the flight, computed once at upload."""
        return json.loads(self._fetch(flight_id)["summary"])

    def get_load_params(self, flight_id: str) -> dict:
        """The parameters the flight was loaded with (mapping, clock offset, orientuv, ...)."""
        return json.loads(self._fetch(flight_id)["load_params"])

    def _read_arrays(self, r: sqlite3.Row) -> Flight:
        meta = json.loads(r["meta"])
        try:
            with np.load(self.flights_dir / f"{r['id']}.npz", allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in npz.files}
        except FileNotFoundError:  # deleted between reading its row and its arrays (a DELETE racing a read)
            raise NotFound(f"no flight with id {echo(r['id'])}") from None
        am = meta.get("airflow_meta")
        start = meta.get("start_utc")
        return Flight(
            **arrays,
            start_utc=datetime.fromisoformat(start) if start else None,
            dialect=meta["dialect"],
            source=meta["source"],
            warnings=tuple(meta["warnings"]),
            airflow_meta=AirflowMeta(**am) if am else None,
            # rows written before Flight.aircraft existed have no such key: the log did not say
            aircraft=meta.get("aircraft"),
            attitude_columns=tuple(meta.get("attitude_columns") or ()),
            record_version=meta.get("record_version"),  # absent in rows written before issue 10
        )

    def load_flight(self, flight_id: str) -> Flight:
        """The stored Flight (from the array cache; recently used ones stay in memory).

        Flight arrays are read-only, so one instance is safely shared between threads.
        """
        with self._cache_lock:
            if flight_id in self._cache:
                self._cache.move_to_end(flight_id)
                return self._cache[flight_id]
        flight = self._read_arrays(self._fetch(flight_id))
        if self._cache_size:
            with self._cache_lock:
                self._cache[flight_id] = flight
                while len(self._cache) > self._cache_size:
                    self._cache.popitem(last=False)
        return flight

    def airflow_flight_ids(self, exclude: str | None = None) -> list[str]:
        """Ids of every flight with airflow except ``exclude`` (for lasso train="library"), oldest first."""
        ids = [
            r["id"]
            for r in self._conn().execute("SELECT id FROM flights WHERE has_airflow = 1 ORDER BY created, rowid")
            if r["id"] != exclude
        ]
        return ids
