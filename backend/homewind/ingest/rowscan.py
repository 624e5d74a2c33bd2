"""Count the fields of every line of a CSV before pandas reads it, so that no input costs more than its size.

pandas' C parser sizes its work by the widest row: a row with more fields than the header makes it
build every extra column for *every* row (measured, pandas 2.x: one row with 100 000 extra cells in
a 2 626-row log takes 2.3 GB and 7 s; one with 25 M extra cells would take hundreds of GB), and rows
shorter than a wide header are padded cell by cell (a 9 000-column header over 30 000 one-field
rows: 2.4 GB). :func:`scan_rows` finds both in one pass over the bytes, in time linear in the file's
size and memory bounded by :data:`SCAN_CHUNK_BYTES` (at most ~36 bytes of numpy temporaries per byte
of a chunk, ~75 MB, whatever the file's size), so that :mod:`homewind.ingest.table` can refuse such
a file, naming the line, before pandas allocates anything.

Lines are what the user's editor shows (``\\n``, ``\\r\\n`` or a lone ``\\r`` ends one, whatever the
quotes), as everywhere in the ingest layer; a delimiter inside a double-quoted cell is not counted
(quote parity over the whole file, the CSV rule: ``""`` inside a quoted cell toggles twice).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Bytes scanned at a time. The numpy temporaries take at most ~36 bytes per byte of chunk (a chunk of
# nothing but delimiters or line ends: their positions and counts as int64), so ~75 MB for any file;
# the scan runs at ~0.6 GB/s on the 2-core dev machine (14 ms for 8 MB of Airdata CSV).
SCAN_CHUNK_BYTES = 1 << 21
_QUOTE, _LF, _CR = 34, 10, 13


@dataclass(frozen=True)
class RowScan:
    """Field counts of the lines below the header (line numbers 0-based from the first data line).

    ``rows``: lines read (a last line without terminator counts); ``first_wide``: index of the
    first line with more fields than the header (None if none), ``first_wide_fields`` its field
    count; ``wide_rows``: how many lines are wider than the header, ``max_fields`` the widest;
    ``padding``: cells missing from lines shorter than the header, summed (pandas fills each one),
    ``first_short``/``first_short_fields``: the first such line and its field count.
    """

    rows: int
    first_wide: int | None
    first_wide_fields: int
    wide_rows: int
    max_fields: int
    padding: int
    first_short: int | None = None
    first_short_fields: int = 0


def scan_rows(data: bytes, start: int, width: int, delimiter: bytes = b",", chunk_bytes: int | None = None) -> RowScan:
    """Scan ``data[start:]`` (``start`` = byte offset of the first data line) against a ``width``-field header
    (``chunk_bytes``: :data:`SCAN_CHUNK_BYTES` unless a test wants tiny chunks)."""
    step = chunk_bytes or SCAN_CHUNK_BYTES
    buf = np.frombuffer(data, dtype=np.uint8)
    delim_byte = delimiter[0]
    quoted = data.find(b'"', start) >= 0
    parity = np.uint8(0)  # inside a quoted cell at the end of the previous chunk
    carry = 0  # delimiters of the line still open at the end of the previous chunk
    open_line = False  # the previous chunk ended inside a line (bytes after its last terminator)
    tally = _Tally(width)
    n = buf.size
    for lo in range(start, n, step):
        chunk = buf[lo:lo + step]
        hi = lo + chunk.size
        delims = chunk == delim_byte
        if quoted:
            inside = np.bitwise_xor.accumulate((chunk == _QUOTE).view(np.uint8)) ^ parity
            parity = inside[-1]
            delims &= inside == 0
            del inside
        term = chunk == _LF
        if data.find(b"\r", lo, hi) >= 0:  # a lone \r ends a line (old Mac files); \r\n ends it at the \n
            next_lf = np.empty_like(term)
            next_lf[:-1] = term[1:]
            next_lf[-1] = hi < n and buf[hi] == _LF
            term |= (chunk == _CR) & ~next_lf
            del next_lf
        ends = np.flatnonzero(term)
        del term
        marks = np.flatnonzero(delims)  # positions: faster than a running count (cumsum) and as exact
        del delims
        if ends.size:
            before = np.searchsorted(marks, ends)  # delimiters before each line end, in this chunk
            fields = np.diff(before, prepend=0) + 1
            fields[0] += carry
            carry = int(marks.size - before[-1])
            open_line = bool(ends[-1] < chunk.size - 1)
            tally.add(fields)
        else:
            carry += int(marks.size)
            open_line = True
    if open_line:  # a last line without terminator is a row too
        tally.add(np.array([carry + 1], dtype=np.int64))
    return tally.result()


class _Tally:
    """Running figures of :func:`scan_rows` over the chunks."""

    def __init__(self, width: int):
        self.width = width
        self.rows = self.wide = self.padding = self.max_fields = 0
        self.first_wide: int | None = None
        self.first_short: int | None = None
        self.first_wide_fields = self.first_short_fields = 0

    def add(self, fields: np.ndarray) -> None:
        """One chunk's complete lines, as their field counts."""
        over = np.flatnonzero(fields > self.width)
        if over.size:
            if self.first_wide is None:
                self.first_wide, self.first_wide_fields = self.rows + int(over[0]), int(fields[over[0]])
            self.wide += int(over.size)
        missing = np.maximum(self.width - fields, 0)
        if self.first_short is None:
            short = np.flatnonzero(missing)
            if short.size:
                self.first_short, self.first_short_fields = self.rows + int(short[0]), int(fields[short[0]])
        self.max_fields = max(self.max_fields, int(fields.max()))
        self.padding += int(missing.sum())
        self.rows += int(fields.size)

    def result(self) -> RowScan:
        return RowScan(self.rows, self.first_wide, self.first_wide_fields, self.wide, self.max_fields, self.padding,
                       self.first_short, self.first_short_fields)
