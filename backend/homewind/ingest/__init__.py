"""Ingest layer: uploaded bytes -> :class:`~homewind.flight.Flight` (pandas allowed here).

Entry points (docs/architecture.md):

* :func:`parse_flight_log` ``(data, name, mapping=None)``: a DJI flight-log CSV whose
  dialect is detected from its content (``airdata``, ``flightreader`` (PhantomHelp
  and FlightReader), ``txtlog2csv``, ``dji-log-parser``), or, when ``mapping`` is
  given, any CSV read through a column mapping (``mapped``; presets ``"nmt-m600p"``
  and ``"cmu-m100"``, see :mod:`homewind.ingest.mapped`);
* a raw DJI flight record (``DJIFlightRecord_*.txt``) of format version 1-12, recognised by its
  binary prefix and decoded (:mod:`homewind.ingest.dji_raw`, dialect ``dji-txt``); versions 13
  and later are encrypted and refused (:class:`~homewind.errors.RawFlightRecordError`, naming the
  version, telling the user how to export a CSV);
* :func:`read_flight_log` ``(path, mapping=None)``: the same for a file on disk.

``mapping`` may also be ``{"convention": NAME}`` (optionally with ``"height_convention"``, and
inside a column mapping): the log read as usual, then re-read under one of the axis / unit
conventions the checks name (:func:`homewind.ingest.convention.apply_conventions`), which is
how the dashboard's "re-read with north/east swapped" works.

Every failure is a :class:`~homewind.errors.ParseError` naming the file, the 1-based
line and the column (the byte offset for a raw record).
"""

from __future__ import annotations

from pathlib import Path

from homewind.errors import RequestError
from homewind.flight import Flight
from homewind.ingest.convention import CONVENTION_KEYS, apply_conventions, split_conventions
from homewind.ingest.detect import refuse_encrypted
from homewind.ingest.dji import parse_dji_csv, read_dji_csv
from homewind.ingest.mapped import PRESETS, parse_mapped_csv

__all__ = ["CONVENTION_KEYS", "PRESETS", "parse_dji_csv", "parse_flight_log", "parse_mapped_csv", "read_dji_csv", "read_flight_log"]


def parse_flight_log(data: bytes, name: str, mapping: str | dict | None = None, *,
                     utc_offset_h: float | None = None) -> Flight:
    """Parse a flight log given as bytes; ``name`` is the file name shown in errors.

    ``mapping`` None: a DJI CSV export, dialect detected from the header. Otherwise a
    preset name (``"nmt-m600p"``, ``"cmu-m100"``), a JSON string or a dict of the
    column mapping documented in :mod:`homewind.ingest.mapped`, possibly with the convention keys
    of :mod:`homewind.ingest.convention` (alone: the detected dialect, then re-read). Units: SI
    (m, s, m/s, deg). ``utc_offset_h`` [h]: the zone of a DJI export's local wall clock (FlightReader,
    TXTlogToCSV: local time without a zone), so that its UTC start is known; a mapping takes its own
    ``utc_offset_h`` key instead.
    """
    mapping, conventions = split_conventions(mapping)
    if mapping is not None and mapping != "" and mapping != {}:
        if utc_offset_h is not None:
            raise RequestError("a column mapping takes its clock's zone as its own utc_offset_h key",
                               field="utc_offset_h")
        flight = parse_mapped_csv(data, name, mapping)
    elif refuse_encrypted(data, name) is not None:
        from homewind.ingest.dji_raw import parse_dji_raw  # binary records: loaded on use

        flight = parse_dji_raw(data, name)
    else:
        flight = parse_dji_csv(data, name, utc_offset_h=utc_offset_h)
    return apply_conventions(flight, conventions)


def read_flight_log(path: str | Path, mapping: str | dict | None = None, *,
                    utc_offset_h: float | None = None) -> Flight:
    """Read a flight log from ``path`` (its file name is used in errors); see :func:`parse_flight_log`."""
    path = Path(path)
    return parse_flight_log(path.read_bytes(), path.name, mapping, utc_offset_h=utc_offset_h)
