"""TriSonica Mini anemometer logs -> :class:`AnemometerLog` (DESIGN §2.2).

The sensor prints one ASCII record a line and no time; a logger adds one. Accepted:

* records: tagged ``TAG value`` pairs (``S  05.2 D  112 U -01.9 ...``), with the tags
  separated by spaces, commas, or ``TAG: value`` (firmware 2.0 delimiters); or
  untagged positional values in the ``order`` the sensor was configured for;
* clocks: a leading ISO-8601 timestamp (``clock="iso"``), a leading UNIX epoch in
  seconds (``"epoch"``), a data logger's ``YY:MM:DD:HH:MM:SS.mmm`` prefix (``"logger"``,
  e.g. `` 23:11:01:17:39:22.316 SN150 SN151 U -00.90 V -00.21 T  19.78 Battery% 100``: the
  serial-number and battery words are ignored and named in ``fields_ignored``), a CSV with a
  header, a time column and U/V columns (``"csv"``), or bare lines plus a declared ``rate_hz``
  and optional ``start_utc`` (``"rate"``). An ISO or logger timestamp without a zone is UTC
  unless ``naive_tz`` is given (the logger's zone, e.g. ``ZoneInfo("America/Denver")``).

A video subtitle file (``.srt``) is refused saying what it is (its ``D 118.43m`` fields look like
anemometer tags).

Bad values are normal: the −99.x error sentinels, out-of-range junk and a faulted
sensor's ``T 55889220.00`` make that *field* invalid; the line's other fields are
kept. A sample is valid for wind only when both U and V are valid; invalid samples
are counted (``samples_invalid``) and never become wind. A junk line is an invalid
sample. Fatal problems (no valid sample, untagged values without an ``order``, bare
lines without a rate, a CSV without U/V) raise :class:`ParseError` naming the file,
the 1-based line and the field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime, tzinfo
from pathlib import Path

import numpy as np

from homewind.core.airflow import ORIENTUV, sensor_to_body
from homewind.errors import ParseError
from homewind.ingest.detect import normalise_encoding, refuse_subtitles
from homewind.ingest.trisonica_csv import looks_like_header, read_csv
from homewind.ingest.trisonica_records import (  # noqa: F401  (re-exported: the public names of this reader)
    EPOCH,
    FIELD_RANGES,
    ISO,
    LOGGER,
    MAX_RECORD_CHARS,
    TAG,
    WIND_COMPONENT_LIMIT_MS,
    Collector,
    check_value,
    iso_to_epoch,
    logger_to_epoch,
    parse_record,
    start_epoch,
)

MAX_RATE_HZ = 1000.0  # the sensor outputs at most a few tens of Hz; beyond this the rate is a typo


@dataclass(frozen=True)
class AnemometerLog:
    """An anemometer record series.

    ``t_utc`` [s since the UNIX epoch, NaN when the log has no clock], ``t_rel`` [s from
    the first record], ``u``, ``v``, ``w`` [m/s] in the body frame after ``orientuv``
    (u = body right, v = body forward, w = up; NaN where the field was invalid),
    ``valid`` (bool: U and V valid), ``samples_invalid`` (records that gave no wind,
    including junk lines without a time), ``source`` (file name), ``clock`` ("iso",
    "epoch", "csv", "rate"). ``field_invalid`` counts invalid values per tag and
    ``warnings`` keeps the first few per-line problems (file:line: ...).
    """

    t_utc: np.ndarray
    t_rel: np.ndarray
    u: np.ndarray
    v: np.ndarray
    w: np.ndarray
    valid: np.ndarray
    samples_invalid: int
    source: str
    clock: str
    orientuv: str = "std"
    field_invalid: dict[str, int] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    fields_read: tuple[str, ...] = ()  # field tags found with values (sorted); U and V make the wind
    fields_ignored: tuple[str, ...] = ()  # words of the records that tag no value (sorted, at most 20)

    @property
    def samples(self) -> int:
        """Number of records with a time (valid or not)."""
        return int(self.t_rel.size)

    @property
    def samples_valid(self) -> int:
        """Number of records with valid U and V."""
        return int(np.count_nonzero(self.valid))

    @property
    def has_clock(self) -> bool:
        """True when the records carry absolute UTC times."""
        return bool(self.t_rel.size) and bool(np.all(np.isfinite(self.t_utc)))


def _normalise_order(order: list[str] | None, name: str) -> list[str] | None:
    if order is None:
        return None
    if isinstance(order, str) or not all(isinstance(t, str) and TAG.match(t.strip()) for t in order):
        raise ParseError(name, f"order must be a list of field tags such as ['S','D','U','V'], got {order!r}",
                         column="order")
    tags = [t.strip().upper() for t in order]
    if "U" not in tags or "V" not in tags:
        raise ParseError(name, f"order must contain 'U' and 'V', got {tags}", column="order")
    return tags


def _lines(data: bytes) -> list[str]:
    """The lines of the log: UTF-16 with a BOM (a spreadsheet's or Windows' "Unicode" save) is read
    like a UTF-16 flight log (:func:`homewind.ingest.detect.normalise_encoding`), a UTF-8 BOM is
    dropped; split on \n only (and strip \r) so line numbers match what editors show."""
    data = normalise_encoding(data)
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    return [ln.rstrip("\r") for ln in data.decode("utf-8", errors="replace").split("\n")]


def _head(lines: list[str], limit: int = 65536) -> bytes:
    """The first ``limit`` characters of the decoded log (UTF-8), for the sniffers."""
    out, size = [], 0
    for ln in lines:
        out.append(ln[: limit - size])
        size += len(out[-1]) + 1
        if size >= limit:
            break
    return "\n".join(out).encode()


def parse_trisonica(
    data: bytes,
    name: str,
    *,
    order: list[str] | None = None,
    rate_hz: float | None = None,
    start_utc: datetime | None = None,
    orientuv: str = "std",
    naive_tz: tzinfo | None = None,
) -> AnemometerLog:
    """Parse a TriSonica Mini log (bytes) into an :class:`AnemometerLog`.

    ``name`` is the file name shown in errors. ``order``: tags of untagged positional
    values. ``rate_hz`` [Hz] and ``start_utc`` (aware, or naive = UTC) place bare lines in
    time (sample k at start + k/rate; every non-blank line, junk included, takes one slot
    because the sensor prints at a fixed rate). ``orientuv``: the sensor's U/V setting
    (``homewind.core.airflow``). ``naive_tz``: the zone of ISO timestamps written without
    one (default UTC). Raises :class:`ParseError`.
    """
    if orientuv not in ORIENTUV:
        raise ParseError(name, f"orientuv must be one of {ORIENTUV}, got {orientuv!r}", column="orientuv")
    order = _normalise_order(order, name)
    if start_utc is not None and not isinstance(start_utc, datetime):
        raise ParseError(name, f"start_utc must be a datetime, got {start_utc!r}", column="start_utc")
    if rate_hz is not None and not (
        isinstance(rate_hz, int | float) and np.isfinite(rate_hz) and 0.0 < rate_hz <= MAX_RATE_HZ
    ):
        raise ParseError(name, f"rate_hz must be in (0, {MAX_RATE_HZ:g}] Hz, got {rate_hz!r}", column="rate_hz")
    lines = _lines(data)
    head = _head(lines)
    refuse_subtitles(head, name, "the TriSonica anemometer log")
    col = Collector(name)
    header = next((i for i, ln in enumerate(lines) if ln.strip()), None)
    if header is None:
        raise ParseError(name, "the file is empty: no TriSonica record")
    _refuse_flight_log(head, name)
    if looks_like_header(lines[header]):
        clock = read_csv(lines, header, col, naive_tz, start_utc)
    else:
        clock = _read_lines(lines, col, order, rate_hz, start_utc, naive_tz)
    return _finish(col, clock, orientuv)


def _refuse_flight_log(head: bytes, name: str) -> None:
    """A DJI flight log given as the anemometer log (the swapped files): say so at its header line.
    The flight-log sniffer reads the log's ``head`` (:func:`_head`) as it would a flight log's; anything it
    refuses is no flight log."""
    from homewind.ingest.detect import sniff

    try:
        sniffed = sniff(head, name)
    except ParseError:
        return
    if sniffed.dialect is not None:
        raise ParseError(name, f"this is a DJI flight log ({sniffed.dialect} export), not a TriSonica anemometer log: "
                               "give it as the flight log, and the TriSonica file as the anemometer log",
                         line=sniffed.header_line)


def _read_lines(
    lines: list[str],
    col: Collector,
    order: list[str] | None,
    rate_hz: float | None,
    start_utc: datetime | None,
    naive_tz: tzinfo | None,
) -> str:
    """Line-oriented logs: find the clock from the prefixes, then read every record."""
    kinds = {"iso": 0, "epoch": 0, "logger": 0}
    for ln in lines:
        if ISO.match(ln):
            kinds["iso"] += 1
        elif LOGGER.match(ln):
            kinds["logger"] += 1
        elif EPOCH.match(ln):
            kinds["epoch"] += 1
    nonblank = sum(1 for ln in lines if ln.strip())
    # The clock is what most lines start with; a stray timestamp in a bare log is junk.
    clock = max(kinds, key=kinds.get) if 2 * max(kinds.values()) >= nonblank else "rate"
    if clock == "rate" and rate_hz is None:
        first = next(i for i, ln in enumerate(lines) if ln.strip()) + 1
        raise ParseError(
            col.name,
            "the lines carry no timestamp: give the sensor's output rate (--anemometer-rate, "
            "API field anemometer_rate_hz, e.g. 5) and, to align by absolute time, the time of the "
            "first line (--anemometer-start, API field anemometer_start_utc)",
            first,
            "timestamp",
        )
    t0 = start_epoch(start_utc)
    if clock == "rate" and not np.isfinite(t0):
        t0, col.absolute = 0.0, False
    slot = 0
    prefix = {"iso": ISO, "epoch": EPOCH, "logger": LOGGER}.get(clock, EPOCH)
    to_epoch = {"iso": lambda x: iso_to_epoch(x, naive_tz), "logger": lambda x: logger_to_epoch(x, naive_tz)}
    for i, ln in enumerate(lines, start=1):
        if not ln.strip():
            continue
        if clock == "rate":
            t = t0 + slot / rate_hz
            slot += 1
            body = ln
        else:
            m = prefix.match(ln)
            t = np.nan
            if m:
                try:
                    t = to_epoch[clock](m.group(1)) if clock in to_epoch else float(m.group(1))
                except (ValueError, OverflowError, OSError):
                    t = np.nan
            if not np.isfinite(t):
                col.untimed_invalid += 1
                col.note(i, f"no readable {clock} timestamp at the start of the line")
                continue
            body = ln[m.end():]
        if len(body) > MAX_RECORD_CHARS:  # no record: an invalid sample, never split into tokens
            col.note(i, f"the line has {len(ln)} characters, more than any TriSonica record ({MAX_RECORD_CHARS}): "
                        f"not read")
            fields = None
        else:
            fields = parse_record(body, order, col, i)
        col.add(i, t, fields or {})
    return clock

def _finish(col: Collector, clock: str, orientuv: str) -> AnemometerLog:
    ok = np.asarray(col.ok, dtype=bool)
    if not ok.any() and col.untagged_line:
        raise ParseError(
            col.name,
            "untagged values: give the field order the sensor was configured for, "
            'e.g. order=["S", "D", "U", "V", "W", "T"]',
            col.untagged_line,
            "1",
        )
    if not ok.any():
        raise ParseError(
            col.name,
            "no valid wind sample (U and V) in the file"
            + (f"; first problem: {col.warnings[0]}" if col.warnings else ""),
            col.lines[0] if col.lines else None,
            "U",
        )
    t = np.asarray(col.t, dtype=np.float64)
    uvw = np.asarray(col.uvw, dtype=np.float64).reshape(-1, 3)
    # A clock that jumps backwards cannot be placed on the flight's time base: such
    # records are invalid (kept in the arrays, counted).
    back = ok & (t < np.maximum.accumulate(np.where(ok, t, -np.inf)))
    if np.any(back):
        first = int(np.flatnonzero(back)[0])
        col.note(col.lines[first], f"{int(back.sum())} record(s) where the clock goes backwards: invalid")
        ok &= ~back
    if not ok.any():
        raise ParseError(col.name, "no valid wind sample with an increasing clock", col.lines[0], "timestamp")
    t_rel = t - t[0]
    t_utc = t if col.absolute else np.full(t.size, np.nan)
    right, forward = sensor_to_body(uvw[:, 0], uvw[:, 1], orientuv)
    right = np.where(ok, right, np.nan)
    forward = np.where(ok, forward, np.nan)
    for arr in (t_utc, t_rel, right, forward, uvw[:, 2], ok):
        arr.flags.writeable = False
    return AnemometerLog(
        t_utc=t_utc,
        t_rel=t_rel,
        u=right,
        v=forward,
        w=np.ascontiguousarray(uvw[:, 2]),
        valid=ok,
        samples_invalid=int(np.count_nonzero(~ok)) + col.untimed_invalid,
        source=col.name,
        clock=clock,
        orientuv=orientuv,
        field_invalid=dict(col.field_invalid),
        warnings=tuple(col.warnings),
        fields_read=tuple(sorted(col.tags_read)),
        fields_ignored=tuple(sorted(col.ignored)),
    )


def read_trisonica(path: str | Path, **kw) -> AnemometerLog:
    """Read a TriSonica log from ``path``; ``kw`` as in :func:`parse_trisonica`, name = file name."""
    p = Path(path)
    return parse_trisonica(p.read_bytes(), p.name, **kw)
