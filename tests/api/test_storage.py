"""The SQLite flight library on real files: round trip, dedup, delete, crash leftovers, threads."""

from __future__ import annotations

import hashlib
import json
import sqlite3
import threading

import numpy as np
import pytest

from homewind.api.storage import Library
from homewind.errors import NotFound
from homewind.service.flights import analyze_summary, load_flight
from tests.api.conftest import sample_file
from tests.conftest import TEST_DATA


@pytest.fixture(scope="module")
def calm():
    """The calm sample (log + anemometer), parsed once."""
    log, anem = sample_file("calm"), sample_file("calm", "anemometer")
    flight = load_flight(log, "flight.csv", anemometer=anem, anemometer_name="anemometer.txt")
    return log, anem, flight, analyze_summary(flight)


def _add(lib: Library, calm, **kw) -> dict:
    log, anem, flight, summary = calm
    return lib.add_flight(
        flight, name=kw.pop("name", "calm"), inputs={"log": log, "anemometer": anem}, summary=summary,
        load_params={"orientuv": "std"}, **kw,
    )  # fmt: skip


def test_round_trip_keeps_every_array_and_the_metadata(tmp_path, calm):
    lib = Library(tmp_path).open()
    row = _add(lib, calm)
    flight = calm[2]
    assert row["sha256"] == {
        "log": hashlib.sha256(calm[0]).hexdigest(),
        "anemometer": hashlib.sha256(calm[1]).hexdigest(),
    }
    assert row["samples"] == flight.samples and row["has_airflow"] and row["has_gnss"]
    assert row["size_bytes"] == len(calm[0]) + len(calm[1])
    lib.close()
    # reopen: nothing comes from memory
    lib = Library(tmp_path).open()
    back = lib.load_flight(row["id"])
    for name in ("t", "v_north", "v_east", "v_up", "height", "yaw", "lat", "lon", "airflow_north", "airflow_east"):
        np.testing.assert_array_equal(getattr(back, name), getattr(flight, name), err_msg=name)
    np.testing.assert_array_equal(back.gnss_valid, flight.gnss_valid)
    np.testing.assert_array_equal(back.airflow_valid, flight.airflow_valid)
    assert back.start_utc == flight.start_utc
    assert back.airflow_meta == flight.airflow_meta
    assert back.dialect == flight.dialect and back.warnings == flight.warnings
    assert back.aircraft == flight.aircraft
    assert lib.get_summary(row["id"]) == calm[3]
    assert (tmp_path / "uploads" / row["sha256"]["log"]).read_bytes() == calm[0]
    assert lib.verify() == []


def test_identical_uploads_share_one_original_and_delete_keeps_the_other(tmp_path, calm):
    lib = Library(tmp_path).open()
    a, b = _add(lib, calm, name="a"), _add(lib, calm, name="b")
    assert a["id"] != b["id"]
    assert sorted(p.name for p in (tmp_path / "uploads").iterdir()) == sorted(a["sha256"].values())
    lib.delete_flight(a["id"])
    with pytest.raises(NotFound):
        lib.get_row(a["id"])
    assert (tmp_path / "uploads" / a["sha256"]["log"]).is_file(), "b still needs the original"
    lib.delete_flight(b["id"])
    assert list((tmp_path / "uploads").iterdir()) == []
    assert list((tmp_path / "flights").iterdir()) == []
    with pytest.raises(NotFound):
        lib.delete_flight(b["id"])


def test_stripped_flight_keeps_no_original(tmp_path, calm):
    lib = Library(tmp_path).open()
    row = _add(lib, calm, keep_originals=False, location_stripped=True)
    assert row["location_stripped"] and row["sha256"]["log"]
    assert list((tmp_path / "uploads").iterdir()) == []
    assert lib.verify() == []


def test_open_sweeps_what_a_crash_left_behind(tmp_path, calm):
    lib = Library(tmp_path).open()
    keep = _add(lib, calm)
    lib.close()
    # what a crash between the steps of add_flight leaves: a half-written temp file, a
    # renamed arrays file and a stored original whose row was never inserted
    (tmp_path / "tmp" / "0123456789abcdef.part").write_bytes(b"half a file")
    (tmp_path / "flights" / "deadbeef0000.npz").write_bytes(b"PK\x03\x04 not committed")
    (tmp_path / "uploads" / ("ab" * 32)).write_bytes(b"orphan original")
    lib = Library(tmp_path).open()
    assert list((tmp_path / "tmp").iterdir()) == []
    assert sorted(p.name for p in (tmp_path / "flights").iterdir()) == [f"{keep['id']}.npz"]
    assert sorted(p.name for p in (tmp_path / "uploads").iterdir()) == sorted(keep["sha256"].values())
    assert [r["id"] for r in lib.list_rows()] == [keep["id"]]
    assert lib.verify() == []


def test_verify_reports_a_damaged_cache(tmp_path, calm):
    lib = Library(tmp_path).open()
    row = _add(lib, calm)
    (tmp_path / "flights" / f"{row['id']}.npz").write_bytes(b"garbage")
    lib._cache.clear()
    problems = lib.verify()
    assert len(problems) == 1 and row["id"] in problems[0] and "unreadable" in problems[0]


def test_database_is_wal_and_rows_are_one_transaction(tmp_path, calm):
    lib = Library(tmp_path).open()
    _add(lib, calm)
    conn = sqlite3.connect(tmp_path / "library.sqlite3")
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert conn.execute("SELECT COUNT(*) FROM flights").fetchone()[0] == 1
    conn.close()


def test_concurrent_adds_from_threads_lose_nothing(tmp_path, calm):
    lib = Library(tmp_path).open()
    errors, rows = [], []

    def worker(i: int) -> None:
        try:
            rows.append(_add(lib, calm, name=f"t{i}"))
            lib.load_flight(rows[-1]["id"])
        except Exception as exc:  # collected and asserted below
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(12)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert sorted(r["name"] for r in lib.list_rows()) == sorted(f"t{i}" for i in range(12))
    assert lib.verify() == []
    lib.close()


def _add_aircraft_log(lib: Library) -> tuple[dict, object]:
    """The team fixture whose OSD.droneType names the aircraft ("Mini2"), stored like an upload."""
    log = (TEST_DATA / "dji" / "dji_log_parser_aircraft.csv").read_bytes()
    flight = load_flight(log, "aircraft.csv")
    row = lib.add_flight(flight, name="aircraft", inputs={"log": log}, summary=analyze_summary(flight),
                         load_params={})
    return row, flight


def test_aircraft_survives_the_round_trip(tmp_path):
    lib = Library(tmp_path).open()
    row, flight = _add_aircraft_log(lib)
    assert flight.aircraft == "Mini2"
    assert lib.get_summary(row["id"])["flight"]["aircraft"] == "Mini2"
    lib.close()
    lib = Library(tmp_path).open()  # reopen: nothing comes from memory
    assert lib.load_flight(row["id"]).aircraft == "Mini2"
    lib.close()


def test_rows_stored_before_the_aircraft_field_read_as_none(tmp_path):
    lib = Library(tmp_path).open()
    row, _ = _add_aircraft_log(lib)
    lib.close()
    # rewrite the row's metadata as the previous release wrote it: no "aircraft" key at all
    conn = sqlite3.connect(tmp_path / "library.sqlite3")
    (meta,) = conn.execute("SELECT meta FROM flights WHERE id = ?", (row["id"],)).fetchone()
    old = json.loads(meta)
    del old["aircraft"]
    conn.execute("UPDATE flights SET meta = ? WHERE id = ?", (json.dumps(old), row["id"]))
    conn.commit()
    conn.close()
    lib = Library(tmp_path).open()
    back = lib.load_flight(row["id"])
    assert back.aircraft is None and back.samples == 3
    assert lib.verify() == []
    lib.close()


def _add_weather_log(lib: Library) -> tuple[dict, object]:
    """The team fixture with attitude and DJI's wind estimate (FlightReader WEATHER block), stored."""
    log = (TEST_DATA / "dji" / "flightreader_weather.csv").read_bytes()
    flight = load_flight(log, "weather.csv")
    row = lib.add_flight(flight, name="weather", inputs={"log": log}, summary=analyze_summary(flight),
                         load_params={})
    return row, flight


def test_attitude_and_dji_wind_survive_the_round_trip(tmp_path):
    lib = Library(tmp_path).open()
    row, flight = _add_weather_log(lib)
    assert flight.has_attitude and flight.has_dji_wind
    lib.close()
    lib = Library(tmp_path).open()  # reopen: nothing comes from memory
    back = lib.load_flight(row["id"])
    for name in ("pitch", "roll", "dji_wind_north", "dji_wind_east"):
        np.testing.assert_array_equal(getattr(back, name), getattr(flight, name), err_msg=name)
    assert back.attitude_columns == ("OSD.pitch", "OSD.roll")
    assert lib.get_summary(row["id"])["flight"]["attitude_columns"] == ["OSD.pitch", "OSD.roll"]
    assert lib.verify() == []
    lib.close()


def test_flights_stored_before_the_attitude_fields_read_back_without_them(tmp_path):
    lib = Library(tmp_path).open()
    row, _ = _add_weather_log(lib)
    lib.close()
    # rewrite the row and its arrays as the previous release wrote them: no attitude, no DJI wind
    npz = tmp_path / "flights" / f"{row['id']}.npz"
    with np.load(npz) as stored:
        old_arrays = {k: stored[k] for k in stored.files if k not in ("pitch", "roll", "dji_wind_north", "dji_wind_east")}
    with open(npz, "wb") as fh:
        np.savez(fh, **old_arrays)
    conn = sqlite3.connect(tmp_path / "library.sqlite3")
    (meta,) = conn.execute("SELECT meta FROM flights WHERE id = ?", (row["id"],)).fetchone()
    old = json.loads(meta)
    del old["attitude_columns"]
    conn.execute("UPDATE flights SET meta = ? WHERE id = ?", (json.dumps(old), row["id"]))
    conn.commit()
    conn.close()
    lib = Library(tmp_path).open()
    back = lib.load_flight(row["id"])
    assert back.pitch is None and back.roll is None and back.attitude_columns == ()
    assert back.dji_wind_north is None and back.dji_wind_east is None
    assert back.samples == 7 and lib.verify() == []
    lib.close()


def test_location_stripping_keeps_the_attitude(tmp_path):
    log = (TEST_DATA / "dji" / "flightreader_weather.csv").read_bytes()
    flight = load_flight(log, "weather.csv")
    stripped = flight.without_location(np.zeros(flight.samples), np.zeros(flight.samples))
    lib = Library(tmp_path).open()
    row = lib.add_flight(stripped, name="s", inputs={"log": log}, summary=analyze_summary(stripped), load_params={},
                         keep_originals=False, location_stripped=True)
    back = lib.load_flight(row["id"])
    np.testing.assert_array_equal(back.pitch, flight.pitch)
    np.testing.assert_array_equal(back.dji_wind_east, flight.dji_wind_east)
    assert np.isnan(back.lat).all()
    lib.close()


def test_raw_record_version_survives_the_round_trip(tmp_path):
    """A raw DJI record (dialect dji-txt) keeps its format version in the library, across a reopen."""
    log = (TEST_DATA / "realworld" / "raw_v8.txt").read_bytes()
    flight = load_flight(log, "raw_v8.txt")
    assert flight.dialect == "dji-txt" and flight.record_version == 8
    lib = Library(tmp_path).open()
    row = lib.add_flight(flight, name="raw", inputs={"log": log}, summary=analyze_summary(flight),
                         load_params={})
    lib.close()
    lib = Library(tmp_path).open()
    assert lib.load_flight(row["id"]).record_version == 8
    assert lib.get_summary(row["id"])["flight"]["record_version"] == 8
    lib.close()


def test_a_flight_deleted_while_it_is_read_is_not_found_not_an_error(tmp_path, calm):
    """The soak's 500: a rescue read the row, a DELETE removed the row and then the arrays, the rescue's read
    of the arrays failed with FileNotFoundError. The same moment, made by hand: the row there, the file gone."""
    lib = Library(tmp_path, cache_size=0).open()
    row = _add(lib, calm)
    (lib.flights_dir / f"{row['id']}.npz").unlink()   # what delete_flight does right after the row
    with pytest.raises(NotFound) as exc:
        lib.load_flight(row["id"])
    assert row["id"] in str(exc.value)
