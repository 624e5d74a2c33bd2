"""TriSonica logs written by a logger as CSV: a header, one time column and U/V(/W) columns.

The time column holds ISO-8601 times, UNIX epochs [s] or seconds from the start (then
placed after ``start_utc`` when given). Values go through the same checks as records.
A row with more cells than the header is a :class:`ParseError` naming the line and the field
where the extra cells start, as in a flight log (:mod:`homewind.ingest.table`); it is found by
counting delimiters (``str.count``) before the row is split, so it costs no more than its length.
"""

from __future__ import annotations

import csv
import re
from datetime import datetime, tzinfo

import numpy as np

from homewind.errors import ParseError
from homewind.ingest.plausible import MAX_ABS_TIME_S
from homewind.ingest.trisonica_records import ISO, NUM_FULL, Collector, check_value, iso_to_epoch, start_epoch

TIME_COLUMNS = ("timestamp", "time", "datetime", "date_time", "utc", "time_utc", "epoch", "unix_time",
                "unixtime", "t", "seconds", "time_s", "elapsed", "ts")
_UNIT = re.compile(r"\s*[\(\[][^\)\]]*[\)\]]\s*")
ISO_FULL = re.compile(ISO.pattern.replace(r"(?=[\s,;]|\Z)[\s,;]*", r"\s*\Z"))
HEADER_MAX_CHARS = 65536  # as for a flight log's header (homewind.ingest.detect.HEAD_BYTES)


def _delimiter(header: str) -> str:
    return max((",", ";", "\t"), key=header.count)


def _cells(line: str, delim: str) -> list[str]:
    try:
        return next(csv.reader([line], delimiter=delim))
    except (csv.Error, StopIteration):
        return []


def _column_key(cell: str) -> str:
    return _UNIT.sub("", cell.strip().strip('"').strip()).strip().lower()


def looks_like_header(line: str) -> bool:
    """A CSV header: >= 2 non-numeric cells including U and V columns."""
    if len(line) > HEADER_MAX_CHARS:
        return False
    cells = _cells(line, _delimiter(line))
    keys = [_column_key(c) for c in cells]
    return len(cells) >= 2 and not any(NUM_FULL.match(c.strip()) for c in cells) and {"u", "v"} <= set(keys)


def read_csv(lines: list[str], header: int, col: Collector, naive_tz: tzinfo | None,
              start_utc: datetime | None) -> str:
    """A logger CSV: one time column (ISO, epoch s, or relative s) and U, V (W) columns."""
    delim = _delimiter(lines[header])
    head = _cells(lines[header], delim)
    keys = [_column_key(c) for c in head]
    time_col = next((keys.index(k) for k in TIME_COLUMNS if k in keys), None)
    if time_col is None:
        raise ParseError(col.name, f"CSV header has no time column (one of {', '.join(TIME_COLUMNS)})",
                         header + 1, "timestamp")
    where = {k: keys.index(k.lower()) for k in ("U", "V", "W") if k.lower() in keys}
    t0 = start_epoch(start_utc)
    kind = None  # "abs" (ISO/epoch) or "rel" (seconds from start), fixed by the first readable row
    for i in range(header + 1, len(lines)):
        if not lines[i].strip():
            continue
        if lines[i].count(delim) >= len(head):  # maybe wider than the header (a quoted delimiter is fine)
            _refuse_wide(col.name, i + 1, lines[i], delim, head)
        cells = _cells(lines[i], delim)
        raw = cells[time_col].strip() if time_col < len(cells) else ""
        t, this = np.nan, None
        try:
            if ISO_FULL.match(raw):
                t, this = iso_to_epoch(raw.strip(), naive_tz), "abs"
            elif NUM_FULL.match(raw):
                t = float(raw)
                this = "abs" if t >= 1e9 else "rel"
                if abs(t) > MAX_ABS_TIME_S:  # no clock shows that: one such row would invalidate all after it
                    t = np.nan
        except (ValueError, OverflowError, OSError):
            t = np.nan
        kind = kind or (this if np.isfinite(t) else None)
        if not np.isfinite(t) or this != kind:
            col.untimed_invalid += 1
            col.note(i + 1, f"column {head[time_col].strip()!r}: unreadable time {raw[:30]!r}")
            continue
        if kind == "rel":
            if np.isfinite(t0):
                t = t0 + t
            else:
                col.absolute = False
        fields: dict[str, float] = {}
        for tag, j in where.items():
            cell = cells[j].strip() if j < len(cells) else ""
            fields[tag] = check_value(tag, cell)
            if np.isnan(fields[tag]):
                col.bad_field(i + 1, tag, cell)
        col.add(i + 1, t, fields)
    return "csv"


def _refuse_wide(name: str, line: int, text: str, delim: str, head: list[str]) -> None:
    """A row with more cells than the header: a ParseError naming where the extra cells start."""
    fields = text.count(delim) + 1
    if fields <= 2 * len(head) + 64:  # short enough to split: quoted delimiters do not count
        fields = len(_cells(text, delim))
        if fields <= len(head):
            return
    raise ParseError(name, f"the row has {fields} fields where the header has {len(head)}: the extra cells start at "
                     f"field {len(head) + 1}, after the last header column {head[-1].strip()!r}; a row may not be "
                     f"wider than the header", line, str(len(head) + 1))
