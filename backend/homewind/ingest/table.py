"""Read the few columns a parser needs from a CSV, fast, with errors that point at the cell.

pandas' C engine reads only ``usecols`` (selected by 0-based position, so duplicate
or oddly spaced names do not matter) straight from the bytes; undecodable bytes are
replaced (they only ever sit in text columns we do not read, such as the P4P's
0xA0 in an app tip). Blank lines are kept (``skip_blank_lines=False``) so that data
row k is line ``header_line + 1 + k`` of the file as the user sees it. (A quoted
cell spanning several lines would shift that count; no DJI exporter writes one.)

Missing-value policy (decided here, used by every parser):

* a row whose used numeric cells are all empty (blank line, trailing ``,,,,`` junk) is
  dropped and counted in a warning;
* the **last** row with any required cell missing is a cut-off file: dropped with
  a warning naming its line;
* any other missing, non-numeric or non-finite (``inf``) value in a required
  column is a :class:`ParseError` naming the first bad line and column;
* *lenient* columns (optional extras such as the attitude or DJI's wind estimate, which a
  flight can do without) never refuse the file: a cell that is not a finite number becomes NaN
  and is counted in ``Table.coerced``; they take no part in the empty-row and required-cell rules.
  *Full-text* columns are read as text on every row (``Table.full_text``, indexed like the
  file's rows, see :meth:`Table.full_text_at`), for values such as compass words;
* a cell of spaces only is an empty cell (so a last line of spaces is a blank line, dropped);
* **duplicate column names** (the same name twice, spaces and quotes aside) of a numeric column
  read: the first copy is read; when both copies hold the same values that is a warning naming
  both positions, when they differ a :class:`ParseError` naming both positions and the first line
  where they differ (which copy is right cannot be told).

Bounded parsing (:func:`check_rows`, before pandas sees the bytes; :mod:`homewind.ingest.rowscan`):

* a row with **more fields than the header** is a :class:`ParseError` naming its line and the
  1-based field where the extra cells start; the one exception is djiparsetxt's unquoted commas in
  its free-text columns (at most :data:`MAX_FREE_TEXT_EXTRA_FIELDS` extra fields, counted in a
  warning, see :func:`check_rows`);
* rows so much **shorter than a wide header** that pandas would fill in more cells than the file
  has bytes (:data:`MAX_PADDING_CELLS_PER_BYTE`, beyond :data:`PADDING_ALLOWANCE_CELLS`) are a
  :class:`ParseError` naming the first short line.

So the work and memory of a read are bounded by a small multiple of the file's size, whatever it holds.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from homewind.errors import ParseError, number
from homewind.ingest.columns import ColumnName
from homewind.ingest.rowscan import scan_rows

_PANDAS_LINE = re.compile(r"line (\d+)")
_PANDAS_ROW = re.compile(r"row (\d+)")
TEXT_ROWS = 3000  # rows of wall-clock text read (5 min at 10 Hz; the first tick comes within 1 s)
# djiparsetxt leaves commas unquoted in its free-text cells (app tips and warnings: a sentence or two);
# the team's fixture has 2 extra fields a row. More than this many extra fields is no sentence.
MAX_FREE_TEXT_EXTRA_FIELDS = 64
# pandas fills every cell a short row lacks (~9 bytes and ~10 ns each, measured with pandas 2.x): the
# cells filled may be at most this many per byte of the file, beyond an allowance (a cut-off last
# line and a few hundred blank lines under the widest header the sniffer reads, ~9 MB), so that a
# read never costs more than a small multiple of the file's size.
MAX_PADDING_CELLS_PER_BYTE = 1
PADDING_ALLOWANCE_CELLS = 1_000_000


@dataclass
class Table:
    """Numeric columns as float64 arrays, text columns as object arrays, and each row's file line."""

    numeric: dict[str, np.ndarray]
    text: dict[str, np.ndarray]  # the first TEXT_ROWS *file* rows (not filtered by keep)
    lines: np.ndarray  # int64, 1-based file line of each kept row
    warnings: list[str] = field(default_factory=list)
    coerced: dict[str, int] = field(default_factory=dict)  # lenient role -> cells that were no finite number
    full_text: dict[str, np.ndarray] = field(default_factory=dict)  # every *file* row (not filtered by keep)

    @property
    def rows(self) -> int:
        return int(self.lines.size)

    def keep(self, mask: np.ndarray) -> None:
        """Keep only the rows where ``mask`` is True (in place)."""
        self.numeric = {k: v[mask] for k, v in self.numeric.items()}
        self.lines = self.lines[mask]

    def text_rows(self, header_line: int) -> np.ndarray:
        """Positions (kept-row indices) whose file row is within the text columns read."""
        raw = self.lines - header_line - 1
        n_text = min((v.size for v in self.text.values()), default=0)
        return np.flatnonzero(raw < n_text)

    def text_at(self, role: str, header_line: int) -> tuple[np.ndarray, np.ndarray]:
        """(text values, kept-row indices) of a text column on the kept rows it covers."""
        pos = self.text_rows(header_line)
        raw = self.lines[pos] - header_line - 1
        return self.text[role][raw], pos

    def full_text_at(self, role: str, header_line: int) -> np.ndarray:
        """The full-text column ``role`` on the kept rows (object array, None for empty cells)."""
        return self.full_text[role][self.lines - header_line - 1]


def read_table(
    data: bytes,
    name: str,
    header_line: int,
    header_offset: int,
    numeric: dict[str, ColumnName],
    text: dict[str, ColumnName] | None = None,
    required: tuple[str, ...] = (),
    lenient: tuple[str, ...] = (),
    full_text: dict[str, ColumnName] | None = None,
    *,
    columns: list[ColumnName],
    free_text_commas: bool = False,
    delimiter: str = ",",
    decimal: str = ".",
) -> Table:
    """Read ``numeric`` and ``text`` columns (role -> header column) below the header.

    ``required`` roles must be finite numbers on every kept row; ``lenient`` roles (among
    ``numeric``) never fail; ``full_text`` columns are read as text on every row (policy in
    the module docstring). ``columns`` is the whole header (its width bounds the rows, see
    :func:`check_rows`; ``free_text_commas`` for djiparsetxt); ``delimiter`` and ``decimal`` as the
    sniffer found them (``;`` and ``,`` for a spreadsheet's semicolon save). Raises :class:`ParseError` with
    1-based file line and the column name as written.
    """
    text = text or {}
    full_text = full_text or {}
    used = sorted({c.index for c in (*numeric.values(), *text.values(), *full_text.values())})
    notes = check_rows(data, name, header_line, header_offset, columns, used, free_text_commas, delimiter)
    fmt = {"sep": delimiter, "decimal": decimal}
    if delimiter != ",":
        notes.append(f"read as a spreadsheet's {'semicolon' if delimiter == ';' else repr(delimiter)}-separated save"
                     + (" with decimal commas" if decimal == "," else ""))
    copies = duplicate_columns(columns, numeric)
    read = {c.index for c in numeric.values()} | {c.index for cs in copies.values() for c in cs}
    df, position = _read(data, name, header_line, header_offset, sorted(read), fmt)
    lines = header_line + 1 + np.arange(len(df), dtype=np.int64)
    table = Table({}, {}, lines, warnings=notes)
    if text:
        # wall clocks are only needed near the start (first tick, first valid stamp): reading
        # TEXT_ROWS of them instead of every row saves most of the cost of building strings
        tdf, tpos = _read(data, name, header_line, header_offset, sorted({c.index for c in text.values()}), fmt,
                          nrows=TEXT_ROWS, as_text=True)
        for role, col in text.items():
            table.text[role] = tdf.iloc[:, tpos[col.index]].to_numpy(dtype=object, na_value=None)
    if full_text:
        fdf, fpos = _read(data, name, header_line, header_offset, sorted({c.index for c in full_text.values()}), fmt,
                          as_text=True)
        for role, col in full_text.items():
            values = fdf.iloc[:, fpos[col.index]].to_numpy(dtype=object, na_value=None)
            # both reads see the same rows; guard anyway so that indexing can never go out of range
            table.full_text[role] = values if values.size == lines.size else np.full(lines.size, None, dtype=object)
    for role, col in numeric.items():
        series = df.iloc[:, position[col.index]]
        if role in lenient:
            table.numeric[role], table.coerced[role] = _to_float_lenient(series, decimal)
        else:
            table.numeric[role] = _to_float(series, col, name, lines, decimal)
    for role, others in copies.items():
        col = numeric[role]
        mine = _to_float_lenient(df.iloc[:, position[col.index]], decimal)[0]
        for other in others:
            theirs = _to_float_lenient(df.iloc[:, position[other.index]], decimal)[0]
            table.warnings.append(_compare_copies(name, col, other, mine, theirs, lines))
    _drop_empty_rows(table, [r for r in numeric if r not in lenient])
    short = _cut_off_fields(data, len(columns), delimiter)
    last_line = max(data.count(b"\n"), data.count(b"\r")) + 1  # the cut line's number (no terminator after it)
    if short is not None and table.rows and int(table.lines[-1]) == last_line:  # not dropped as empty already
        # its last cell may be cut inside a number (12.34 of 12.3456): the row cannot be trusted
        table.warnings.append(f"line {int(table.lines[-1])} has {short} of the header's {len(columns)} fields and no "
                              "line end: the file looks cut off (an interrupted download or copy); the line is ignored")
        table.keep(np.arange(table.rows) < table.rows - 1)
    _check_required(table, name, {r: numeric[r] for r in required if r in numeric})
    return table


def _cut_off_fields(data: bytes, width: int, delimiter: str) -> int | None:
    """The field count of the file's last line when it has no line end and fewer fields than the header
    (``width``): a file cut off while it was written or copied; None otherwise. Quotes are not parsed:
    a quoted delimiter only makes the line look wider, never cut."""
    if not data or data.endswith((b"\n", b"\r")):
        return None
    last = data[max(data.rfind(b"\n"), data.rfind(b"\r")) + 1:]
    fields = last.count(delimiter.encode()) + 1
    return fields if fields < width and last.strip() else None


def _read(data: bytes, name: str, header_line: int, header_offset: int, indices: list[int], fmt: dict,
          nrows: int | None = None, as_text: bool = False) -> tuple[pd.DataFrame, dict[int, int]]:
    """pandas C-engine read of the columns at ``indices``; returns the frame and index -> position."""
    try:
        df = pd.read_csv(
            io.BytesIO(data[header_offset:] if header_offset else data),  # bytes: BytesIO shares, no copy
            header=0,
            usecols=indices,
            engine="c",
            skip_blank_lines=False,
            encoding="utf-8",
            encoding_errors="replace",
            low_memory=False,
            nrows=nrows,
            dtype=object if as_text else None,
            # never take the first column for an index when a row is longer than the header (an
            # unquoted comma in a text cell): the columns keep their header positions
            index_col=False,
            **fmt,  # sep and decimal
        )
    except (ValueError, pd.errors.ParserError, OverflowError, IndexError) as exc:
        raise _pandas_error(name, header_line, exc) from None
    return df, {idx: j for j, idx in enumerate(indices)}


def _pandas_error(name: str, header_line: int, exc: Exception) -> ParseError:
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    m = _PANDAS_LINE.search(msg)
    row = _PANDAS_ROW.search(msg)
    if m:  # pandas counts lines from the header we handed it (line 1 = header)
        line = header_line - 1 + int(m.group(1))
    elif row:  # ... and rows from 0 = header
        line = header_line + int(row.group(1))
    else:
        line = header_line
    return ParseError(name, f"the CSV is malformed ({msg})", line=line)


def duplicate_columns(columns: list[ColumnName], numeric: dict[str, ColumnName]) -> dict[str, list[ColumnName]]:
    """role -> the other header columns with the same name as its column (spaces and quotes aside)."""
    def label(c: ColumnName) -> str:
        return c.raw.strip().strip('"').strip()

    by_label: dict[str, list[ColumnName]] = {}
    for c in columns:
        by_label.setdefault(label(c), []).append(c)
    out: dict[str, list[ColumnName]] = {}
    for role, col in numeric.items():
        others = [c for c in by_label.get(label(col), []) if c.index != col.index]
        if others:
            out[role] = others
    return out


def _compare_copies(name: str, col: ColumnName, other: ColumnName, mine: np.ndarray, theirs: np.ndarray,
                    lines: np.ndarray) -> str:
    """The duplicate-column rule: two copies that hold the same values are a warning (the one read is
    named), copies that differ are a ParseError at the first line where they do."""
    label = col.raw.strip().strip('"').strip()
    where = f"columns {col.index + 1} and {other.index + 1} are both named {label!r}"
    differ = ~((mine == theirs) | (np.isnan(mine) & np.isnan(theirs)))
    if differ.any():
        k = int(np.flatnonzero(differ)[0])
        raise ParseError(name, f"{where} and hold different values (here {number(mine[k])} and {number(theirs[k])}): "
                         f"remove or rename the wrong one", line=int(lines[k]), column=col.raw)
    return f"{where} and hold the same values: column {col.index + 1} read"


def _points(series: pd.Series, decimal: str) -> pd.Series:
    """Text cells with a decimal comma written with a point (pandas' own ``decimal`` misses a column
    that mixes both, e.g. a spreadsheet's "47,5" next to an untouched "47.5")."""
    return series.astype(str).str.replace(",", ".", regex=False).where(series.notna()) if decimal == "," else series


def _present(series: pd.Series) -> np.ndarray:
    """Cells that hold something: neither empty nor spaces only (a line of spaces is a blank line)."""
    present = series.notna().to_numpy()
    if series.dtype.kind not in "fiub" and present.any():  # text (object or pandas' str dtype)
        present = present & series.astype(str).str.strip().ne("").to_numpy()
    return present


def _to_float(series: pd.Series, col: ColumnName, name: str, lines: np.ndarray, decimal: str = ".") -> np.ndarray:
    """Column -> float64; the first cell that is not a number is a ParseError."""
    if series.dtype.kind in "fiu":
        return series.to_numpy(dtype=np.float64, na_value=np.nan)
    values = pd.to_numeric(_points(series, decimal), errors="coerce")
    bad = values.isna().to_numpy() & _present(series)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        cell = str(series.iloc[k]).strip()
        if len(cell) > 40:
            cell = cell[:40] + "..."
        raise ParseError(name, f"{cell!r} is not a number", line=int(lines[k]), column=col.raw)
    return values.to_numpy(dtype=np.float64, na_value=np.nan)


def _to_float_lenient(series: pd.Series, decimal: str = ".") -> tuple[np.ndarray, int]:
    """Column -> float64 where junk and non-finite cells are NaN; also the number of such cells
    (empty cells are not counted: an optional column may well be empty)."""
    if series.dtype.kind in "fiu":
        values = series.to_numpy(dtype=np.float64, na_value=np.nan)
        junk = 0
    else:
        coerced = pd.to_numeric(_points(series, decimal), errors="coerce")
        junk = int(np.count_nonzero(coerced.isna().to_numpy() & _present(series)))
        values = coerced.to_numpy(dtype=np.float64, na_value=np.nan)
    junk += int(np.count_nonzero(np.isinf(values)))  # "1e400", "inf": numbers, but no reading
    return np.where(np.isfinite(values), values, np.nan), junk


def _drop_empty_rows(table: Table, roles: list[str]) -> None:
    if table.rows == 0 or not roles:
        return
    empty = np.ones(table.rows, dtype=bool)
    for role in roles:
        empty &= np.isnan(table.numeric[role])
    n = int(np.count_nonzero(empty))
    if n:
        table.keep(~empty)
        table.warnings.append(f"{n} empty row(s) ignored")


def _check_required(table: Table, name: str, required: dict[str, ColumnName]) -> None:
    if table.rows == 0 or not required:
        return
    finite = np.ones(table.rows, dtype=bool)
    for role in required:
        finite &= np.isfinite(table.numeric[role])
    if not finite[-1] and np.isnan([table.numeric[r][-1] for r in required]).any():
        # a last row with missing cells is a file cut off while it was written
        table.warnings.append(f"line {int(table.lines[-1])} is incomplete (file cut off?): ignored")
        finite[-1] = True
        table.keep(np.arange(table.rows) < table.rows - 1)
        finite = finite[:-1]
    if finite.all():
        return
    k = int(np.flatnonzero(~finite)[0])
    for role, col in required.items():
        value = table.numeric[role][k]
        if not np.isfinite(value):
            what = "is empty" if np.isnan(value) else f"is {number(value)}, not a finite number"
            raise ParseError(name, f"the value {what}; a number is required", line=int(table.lines[k]), column=col.raw)


# header bases of the free-text columns djiparsetxt writes without quoting (tips, warnings, place
# and aircraft names): an unquoted comma there adds a field to the row
FREE_TEXT_PREFIXES = ("app_tip.", "app_warn.", "details.", "recover.")


def _data_start(data: bytes, header_offset: int) -> int:
    """Byte offset of the first line below the header line that starts at ``header_offset``."""
    nl, cr = data.find(b"\n", header_offset), data.find(b"\r", header_offset)
    ends = [i for i in (nl, cr) if i >= 0]
    if not ends:
        return len(data)
    end = min(ends)
    return end + 2 if data[end:end + 2] == b"\r\n" else end + 1


def check_rows(data: bytes, name: str, header_line: int, header_offset: int, columns: list[ColumnName],
               used: list[int], free_text_commas: bool = False, delimiter: str = ",") -> list[str]:
    """Refuse rows wider than the header, and rows so short that pandas would pad more cells than the
    file has bytes (module docstring); returns the warnings of the rows tolerated.

    ``used`` are the 0-based indices of the columns read. With ``free_text_commas`` (djiparsetxt, whose
    free-text columns hold unquoted commas) rows up to :data:`MAX_FREE_TEXT_EXTRA_FIELDS` wider are
    read: pandas keeps each column at its header position (``index_col=False``), so a column left of
    the first free-text column reads right whatever that cell holds, and a used column right of it
    would be shifted on those rows: a :class:`ParseError` naming the line. Linear in the file's size
    (:func:`homewind.ingest.rowscan.scan_rows`).
    """
    width = len(columns)
    start = _data_start(data, header_offset)
    scan = scan_rows(data, start, width, delimiter.encode())
    notes: list[str] = []
    if scan.first_wide is not None:
        first_line = header_line + 1 + scan.first_wide
        text_cols = [c.index for c in columns if c.base.startswith(FREE_TEXT_PREFIXES)]
        if not (free_text_commas and text_cols):
            raise _wide_row(name, first_line, scan.first_wide_fields, columns, "")
        if scan.max_fields > width + MAX_FREE_TEXT_EXTRA_FIELDS:
            over = scan_rows(data, start, width + MAX_FREE_TEXT_EXTRA_FIELDS, delimiter.encode())
            raise _wide_row(name, header_line + 1 + (over.first_wide or 0), over.first_wide_fields, columns,
                            f" (more than the {MAX_FREE_TEXT_EXTRA_FIELDS} extra fields unquoted commas in a "
                            f"text cell could explain)")
        first_text = min(text_cols)
        shifted = [i for i in used if i > first_text]
        if shifted:
            col = columns[min(shifted)]
            raise ParseError(name, f"the row has {scan.first_wide_fields} fields where the header has {width}: "
                             f"an unquoted comma in a text cell left of this column shifts it; quote that cell",
                             line=first_line, column=col.raw)
        notes.append(f"{scan.wide_rows} row(s) have more fields than the {width}-column header (first on line "
                     f"{first_line}): unquoted commas in a free-text column; the extra fields are ignored (the "
                     f"columns read come before the text columns)")
    if scan.padding > MAX_PADDING_CELLS_PER_BYTE * len(data) + PADDING_ALLOWANCE_CELLS:
        raise ParseError(name, f"the row has {scan.first_short_fields} field(s) where the header has {width}, and "
                         f"so do many others: {scan.padding} cells missing in {scan.rows} rows, more than the file "
                         f"has bytes; each row must have the header's fields", line=header_line + 1 + (scan.first_short or 0))
    return notes


def _wide_row(name: str, line: int, fields: int, columns: list[ColumnName], why: str) -> ParseError:
    """The error for a row with more fields than the header; its column is the first extra field (1-based)."""
    width = len(columns)
    last = columns[-1].raw.strip().strip('"').strip() if columns else ""
    return ParseError(name, f"the row has {fields} fields where the header has {width}{why}: the extra cells "
                      f"start at field {width + 1}, after the last header column {last!r}; a row may not be wider "
                      f"than the header (quote a cell that holds the delimiter)", line=line, column=str(width + 1))
